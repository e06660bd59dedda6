// The native backend: one SAH BVH per geometry (bottom level), one over the traced
// instances' world boxes (top level), and stack-based ordered traversal of both with
// the watertight triangle test (bvh/intersect.h).
#include "bvh/aabb_ops.h"
#include "bvh/build.h"
#include "bvh/intersect.h"
#include "scene/scene_data.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>
#include <vector>

namespace gfxcore::detail {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// Every path from the root is at most kMaxDepth nodes; the stack holds at most one
// deferred sibling per level.
constexpr int kStackSize = kMaxDepth + 1;

// World box of an object box under an affine map (all eight corners, in double,
// rounded outward to float).
Aabb transform_box(const Aabb& b, const Mat4& m) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (int c = 0; c < 8; ++c) {
    const double p[3] = {(c & 1) ? b.hi.x : b.lo.x, (c & 2) ? b.hi.y : b.lo.y, (c & 4) ? b.hi.z : b.lo.z};
    for (int r = 0; r < 3; ++r) {
      const double q = m(r, 0) * p[0] + m(r, 1) * p[1] + m(r, 2) * p[2] + m(r, 3);
      lo[r] = std::min(lo[r], q);
      hi[r] = std::max(hi[r], q);
    }
  }
  Aabb out;
  for (int r = 0; r < 3; ++r) {
    get(out.lo, r) = std::nextafter(static_cast<float>(lo[r]), -kInf);
    get(out.hi, r) = std::nextafter(static_cast<float>(hi[r]), kInf);
  }
  return out;
}

struct StackEntry {
  std::uint32_t node;
  float entry;
};

class NativeBackend final : public SceneBackend {
 public:
  explicit NativeBackend(const SceneOptions& o) : m_options(o.build) {}

  void commit(const SceneData& data) override {
    m_data = &data;
    m_bottom.resize(data.geoms.size());
    tbb::parallel_for(std::size_t(0), data.geoms.size(), [&](std::size_t g) { update_bottom(g); });
    if (data.top_dirty) build_top();
  }

  void intersect(const Ray* rays, Hit* hits, std::size_t n) const override {
    for (std::size_t i = 0; i < n; ++i) trace<false>(rays[i], hits[i]);
  }
  void occluded(const Ray* rays, bool* out, std::size_t n) const override {
    for (std::size_t i = 0; i < n; ++i) {
      Hit h{kInf, 0, 0, -1, -1, -1};
      out[i] = trace<true>(rays[i], h);
    }
  }

  void stats(SceneStats& s) const override {
    s.bottom.clear();
    for (std::size_t g = 0; g < m_bottom.size(); ++g)
      s.bottom.push_back({std::int32_t(g), m_data->geoms[g]->kind == GeomKind::spheres, m_bottom[g].stats()});
    s.top = {-1, false, m_top.stats()};
  }

 private:
  void update_bottom(std::size_t g) {
    const GeometryData& geom = *m_data->geoms[g];
    if (geom.change == Change::none && !m_bottom[g].empty()) return;
    std::vector<Aabb> boxes(geom.prim_count);
    for (std::size_t p = 0; p < geom.prim_count; ++p) boxes[p] = geom.prim_bounds(p);
    if (geom.change == Change::refit && !m_bottom[g].empty())
      m_bottom[g].refit({boxes.data(), boxes.size()});
    else
      m_bottom[g] = Bvh::build({boxes.data(), boxes.size()}, m_options);
  }

  void build_top() {
    const auto& traced = m_data->traced;
    std::vector<Aabb> boxes(traced.size());
    for (std::size_t i = 0; i < traced.size(); ++i) {
      const Aabb ob = m_bottom[traced[i].geom].bounds();
      boxes[i] = traced[i].identity ? ob
                                    : transform_box(ob, m_data->insts[std::size_t(traced[i].inst_id)].to_world);
    }
    m_top = Bvh::build({boxes.data(), boxes.size()}, m_options);
  }

  // Ordered traversal of `bvh`: the nearer child first, the other deferred with its
  // entry distance and skipped when a closer hit has been found by the time it pops.
  // `leaf(first, count, tfar)` tests a leaf, shrinks tfar on a hit and returns true to
  // stop (any-hit queries).
  template <class Leaf>
  static bool traverse(const Bvh& bvh, const float o[3], const float d[3], float tnear, float& tfar, Leaf&& leaf) {
    const BoxRay br = make_box_ray(o, d);
    const BvhNode* nodes = bvh.nodes().data();
    StackEntry stack[kStackSize];
    int top = 0;
    float entry = 0;
    if (!intersect_box(br, nodes[0].bounds, tnear, tfar, entry)) return false;
    stack[top++] = {0, entry};
    while (top > 0) {
      const StackEntry e = stack[--top];
      if (e.entry > tfar) continue;
      std::uint32_t index = e.node;
      for (;;) {
        const BvhNode& node = nodes[index];
        if (node.is_leaf()) {
          if (leaf(node.first, node.count, tfar)) return true;
          break;
        }
        float t0 = 0, t1 = 0;
        const bool h0 = intersect_box(br, nodes[node.first].bounds, tnear, tfar, t0);
        const bool h1 = intersect_box(br, nodes[node.first + 1].bounds, tnear, tfar, t1);
        if (h0 && h1) {
          const bool swap = t1 < t0;
          stack[top++] = {node.first + (swap ? 0u : 1u), swap ? t0 : t1};
          index = node.first + (swap ? 1u : 0u);
        } else if (h0) {
          index = node.first;
        } else if (h1) {
          index = node.first + 1;
        } else {
          break;
        }
      }
    }
    return false;
  }

  // One geometry in object space; returns true on a hit when any_hit.
  template <bool AnyHit>
  bool trace_geometry(std::uint32_t g, const float o[3], const float d[3], float tnear, float& tfar, Hit& best,
                      std::int32_t inst_id) const {
    const GeometryData& geom = *m_data->geoms[g];
    const Bvh& bvh = m_bottom[g];
    const std::uint32_t* prims = bvh.prim_indices().data();
    bool found = false;
    if (geom.kind == GeomKind::mesh) {
      const WatertightRay wr = make_watertight_ray(o, d);
      return traverse(bvh, o, d, tnear, tfar, [&](std::uint32_t first, std::uint32_t count, float& tmax) {
        for (std::uint32_t k = 0; k < count; ++k) {
          const std::uint32_t p = prims[first + k];
          float t, u, v;
          if (!intersect_watertight(wr, geom.triangle_vertex(p, 0), geom.triangle_vertex(p, 1),
                                    geom.triangle_vertex(p, 2), tnear, tmax, t, u, v))
            continue;
          if (closer(best, t)) {
            best = {t, u, v, std::int32_t(p), std::int32_t(g), inst_id};
            tmax = t;
            found = true;
            if (AnyHit) return true;
          }
        }
        return false;
      }) || found;
    }
    return traverse(bvh, o, d, tnear, tfar, [&](std::uint32_t first, std::uint32_t count, float& tmax) {
      for (std::uint32_t k = 0; k < count; ++k) {
        const std::uint32_t p = prims[first + k];
        float t;
        if (!intersect_sphere(o, d, geom.sphere(p), tnear, tmax, t)) continue;
        if (closer(best, t)) {
          best = {t, 0, 0, std::int32_t(p), std::int32_t(g), inst_id};
          tmax = t;
          found = true;
          if (AnyHit) return true;
        }
      }
      return false;
    }) || found;
  }

  // Among hits at the same t the first one found is kept, so that the result depends
  // only on the (deterministic) traversal order.
  static bool closer(const Hit& best, float t) { return best.geom_id < 0 || t < best.t; }

  template <bool AnyHit>
  bool trace(const Ray& ray, Hit& best) const {
    float tfar = ray.tfar;
    const auto& traced = m_data->traced;
    const std::uint32_t* order = m_top.prim_indices().data();
    return traverse(m_top, ray.o, ray.d, ray.tnear, tfar, [&](std::uint32_t first, std::uint32_t count, float& tmax) {
      for (std::uint32_t k = 0; k < count; ++k) {
        const TracedInstance& ti = traced[order[first + k]];
        float o[3], d[3];
        const float *po = ray.o, *pd = ray.d;
        if (!ti.identity) {
          ti.to_object.apply_point(ray.o, o);
          ti.to_object.apply_vector(ray.d, d);
          if (d[0] == 0 && d[1] == 0 && d[2] == 0) continue;
          po = o, pd = d;
        }
        if (trace_geometry<AnyHit>(ti.geom, po, pd, ray.tnear, tmax, best, ti.inst_id) && AnyHit) return true;
      }
      return false;
    }) || best.geom_id >= 0;
  }

  BuildOptions m_options;
  const SceneData* m_data = nullptr;
  std::vector<Bvh> m_bottom;
  Bvh m_top;
};

}  // namespace

std::unique_ptr<SceneBackend> make_native_backend(const SceneOptions& options) {
  // Validate the build options now rather than at the first commit.
  Aabb one;
  one.lo = {0, 0, 0};
  one.hi = {1, 1, 1};
  (void)Bvh::build({&one, 1}, options.build);
  return std::make_unique<NativeBackend>(options);
}

}  // namespace gfxcore::detail

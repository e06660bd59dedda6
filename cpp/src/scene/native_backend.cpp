// The native backend: one SAH BVH per geometry (bottom level), one over the traced
// instances' world boxes (top level), each collapsed into an 8-wide BVH that the
// traversal kernels (trace_kernel.h, one variant per ISA) walk with the watertight
// triangle test (bvh/intersect.h).
#include <gfxcore/cpu.h>

#include "build_config.h"
#include "bvh/aabb_ops.h"
#include "bvh/wide_bvh.h"
#include "scene/scene_data.h"
#include "scene/trace.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <vector>

namespace gfxcore::detail {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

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

// GeometryData::prim_bounds of a triangle, inline for the loop over a mesh: the same
// std::min / std::max in the same order from the empty box, so the same box bit for bit.
inline Aabb triangle_box(const GeometryData& geom, std::size_t prim) {
  const float* a = geom.triangle_vertex(prim, 0);
  const float* b = geom.triangle_vertex(prim, 1);
  const float* c = geom.triangle_vertex(prim, 2);
  Aabb box;
  box.lo = {std::min(std::min(a[0], b[0]), c[0]), std::min(std::min(a[1], b[1]), c[1]), std::min(std::min(a[2], b[2]), c[2])};
  box.hi = {std::max(std::max(a[0], b[0]), c[0]), std::max(std::max(a[1], b[1]), c[1]), std::max(std::max(a[2], b[2]), c[2])};
  return box;
}

class NativeBackend final : public SceneBackend {
 public:
  explicit NativeBackend(const SceneOptions& o) : m_options(o.build) {}

  void commit(const SceneData& data) override {
    m_data = &data;
    m_bottom.resize(data.geoms.size());
    tbb::parallel_for(std::size_t(0), data.geoms.size(), [&](std::size_t g) { update_bottom(g); });
    if (data.top_dirty) build_top();
    m_trace.resize(m_bottom.size());
    for (std::size_t g = 0; g < m_bottom.size(); ++g) {
      const Bottom& b = m_bottom[g];
      m_trace[g] = {b.wide.nodes(), b.bvh.prim_indices().data(), b.triangles.empty() ? nullptr : b.triangles.data(),
                    data.geoms[g]->kind == GeomKind::spheres ? data.geoms[g]->spheres.data() : nullptr};
    }
    m_scene = {m_trace.data(), m_top_wide.nodes(), m_top.prim_indices().data(), data.traced.data(), false, false};
    if (m_top_wide.node_count() != 0) {
      const WideNode& root = m_top_wide.nodes()[0];
      bool single = root.count[0] == 1;  // then child[0] is a leaf position
      for (int c = 1; c < kWide; ++c) single = single && root.empty_slot(c);
      const TracedInstance* only = single ? &data.traced[m_top.prim_indices()[root.child[0]]] : nullptr;
      m_scene.single = only != nullptr && only->identity;
      if (m_scene.single) {
        const Bottom& b = m_bottom[only->geom];
        const std::size_t bytes = b.wide.node_count() * sizeof(WideNode) + b.triangles.size() * sizeof(float);
        m_scene.interleave = !b.triangles.empty() && bytes >= kInterleaveBytes;
      }
    }
  }

  void intersect(const Ray* rays, Hit* hits, std::size_t n) const override {
#if GFXCORE_HAVE_AVX2
    if (active_isa() >= Isa::avx2) return avx2::trace_intersect(m_scene, rays, hits, n);
#endif
    scalar::trace_intersect(m_scene, rays, hits, n);
  }
  void occluded(const Ray* rays, bool* out, std::size_t n) const override {
#if GFXCORE_HAVE_AVX2
    if (active_isa() >= Isa::avx2) return avx2::trace_occluded(m_scene, rays, out, n);
#endif
    scalar::trace_occluded(m_scene, rays, out, n);
  }

  void stats(SceneStats& s) const override {
    s.bottom.clear();
    for (std::size_t g = 0; g < m_bottom.size(); ++g)
      s.bottom.push_back({std::int32_t(g), m_data->geoms[g]->kind == GeomKind::spheres, m_bottom[g].bvh.stats(),
                          m_bottom[g].wide.node_count()});
    s.top = {-1, false, m_top.stats(), m_top_wide.node_count()};
  }

 private:
  struct alignas(Bvh::kInPlaceStride) PaddedBox {
    Aabb box;
    float room[2];
  };
  static_assert(sizeof(PaddedBox) == Bvh::kInPlaceStride, "Bvh::build_in_place's layout");

  struct Bottom {
    Bvh bvh;
    WideBvh wide;
    UninitArray<float> triangles;  // meshes: kLeafWords per leaf position (TraceGeometry)
  };

  // The binary tree is built (or refit) first; the wide tree is collapsed from it (or
  // takes its refit boxes), and the triangles are copied in the new leaf order.
  void update_bottom(std::size_t g) {
    const GeometryData& geom = *m_data->geoms[g];
    Bottom& b = m_bottom[g];
    if (geom.change == Change::none && !b.bvh.empty()) return;
    // One allocation serves the whole update: the boxes, one per 32 bytes, written in
    // parallel (never first filled with empty boxes); in place, the binned builder's
    // references (Bvh::build_in_place); then the collapse's spans; and last a mesh's leaf
    // triangles (kLeafWords floats per primitive, more than a box's 32 bytes), which the
    // geometry keeps: one fresh array per update instead of one per stage.
    static_assert(kLeafWords * sizeof(float) >= sizeof(PaddedBox), "the triangles reuse the boxes' storage");
    const std::size_t n = geom.prim_count;
    const bool mesh = geom.kind == GeomKind::mesh;
    UninitArray<float> storage((mesh ? kLeafWords : sizeof(PaddedBox) / sizeof(float)) * n);
    PaddedBox* const boxes = reinterpret_cast<PaddedBox*>(storage.data());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
      if (mesh)
        for (std::size_t p = r.begin(); p < r.end(); ++p) ::new (&boxes[p]) PaddedBox{triangle_box(geom, p), {}};
      else
        for (std::size_t p = r.begin(); p < r.end(); ++p) ::new (&boxes[p]) PaddedBox{geom.prim_bounds(p), {}};
    });
    const StridedView<Aabb> view(&boxes[0].box, n, sizeof(PaddedBox));
    if (geom.change == Change::refit && !b.bvh.empty()) {
      b.bvh.refit(view);
      b.wide.refit(b.bvh);
    } else {
      b.bvh = Bvh::build_in_place(view, m_options);
      b.wide.collapse(b.bvh, kWideLeafSize, storage.data(), n * sizeof(PaddedBox));  // the references are dead now
    }
    b.triangles.reset();
    if (!mesh) return;
    copy_leaf_triangles(geom, b, storage.data());  // the spans are dead now
    b.triangles = std::move(storage);
  }

  // Each wide leaf's triangles as runs of `count` words (TraceGeometry::triangles) into
  // `out` (kLeafWords per primitive), in parallel over the wide nodes (each leaf position
  // belongs to one slot).
  static void copy_leaf_triangles(const GeometryData& geom, const Bottom& b, float* out) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, b.wide.node_count(), 256),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t w = r.begin(); w < r.end(); ++w) copy_node_triangles(geom, b, w, out);
                      });
  }
  static void copy_node_triangles(const GeometryData& geom, const Bottom& b, std::size_t w, float* base) {
    const std::vector<std::uint32_t>& order = b.bvh.prim_indices();
    const WideNode& n = b.wide.nodes()[w];
    for (int i = 0; i < kWide; ++i) {
      if (n.count[i] == 0) continue;
      float* out = base + kLeafWords * std::size_t(n.child[i]);
      for (std::uint32_t j = 0; j < n.count[i]; ++j) {
        const std::uint32_t prim = order[n.child[i] + j];
        for (int c = 0; c < 9; ++c) out[std::size_t(c) * n.count[i] + j] = geom.triangle_vertex(prim, c / 3)[c % 3];
        std::memcpy(out + 9 * std::size_t(n.count[i]) + j, &prim, sizeof prim);
      }
    }
  }

  void build_top() {
    const auto& traced = m_data->traced;
    std::vector<Aabb> boxes(traced.size());
    for (std::size_t i = 0; i < traced.size(); ++i) {
      const Aabb ob = m_bottom[traced[i].geom].bvh.bounds();
      boxes[i] = traced[i].identity ? ob
                                    : transform_box(ob, m_data->insts[std::size_t(traced[i].inst_id)].to_world);
    }
    // One instance per leaf: the 8-wide node test then culls every instance a ray misses
    // by its world box, instead of carrying the ray into each instance of a shared leaf
    // (with 6 instances of which 5 were far away, incoherent rays ran 1.6x slower).
    BuildOptions top = m_options;
    top.max_leaf_size = 1;
    m_top = Bvh::build({boxes.data(), boxes.size()}, top);
    m_top_wide.collapse(m_top, 1);
  }

  BuildOptions m_options;
  const SceneData* m_data = nullptr;
  std::vector<Bottom> m_bottom;
  Bvh m_top;
  WideBvh m_top_wide;
  std::vector<TraceGeometry> m_trace;
  TraceScene m_scene{};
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

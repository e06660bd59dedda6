// Scene, the front shared by both backends: argument checks, the scene's own copies
// of its inputs, change tracking, ray preparation, the thread pool and the normals.
#include <gfxcore/cpu.h>
#include <gfxcore/scene.h>

#include "build_config.h"
#include "bvh/aabb_ops.h"
#include "core/shared_exclusive.h"
#include "core/thread_pool.h"
#include "scene/scene_data.h"
#include "scene/trace.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <shared_mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace gfxcore {

using detail::GeometryData;
using detail::GeomKind;

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
const detail::Hit kMiss{kInf, 0, 0, -1, -1, -1};
// Rays handed to a backend at a time: small enough to live on the stack, large enough
// for packet calls.
constexpr std::size_t kChunk = 64;
// Rays per task: bounded (simple_partitioner), so that the calling thread, the one that polls
// its CancelToken, never idles behind a worker's long range while a Ctrl-C waits.
constexpr std::size_t kTaskRays = 16 * kChunk;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// The caller's points, read once, as 3 floats each plus `pad` zeros; validated on the
// copy, so a caller rewriting them meanwhile cannot slip a value past the check.
std::vector<float> copy_finite_points(StridedView<const Point3f> p, std::size_t pad, const char* fn, const char* what) {
  std::vector<float> out(3 * p.size() + pad, 0.0f);
  for (std::size_t i = 0; i < p.size(); ++i) std::memcpy(&out[3 * i], &p[i], 3 * sizeof(float));
  for (std::size_t i = 0; i < p.size(); ++i) {
    const float* q = &out[3 * i];
    if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2]))
      throw std::invalid_argument(std::string(fn) + ": " + what + " must be finite; " + what + "[" +
                                  std::to_string(i) + "] is (" + num(q[0]) + ", " + num(q[1]) + ", " + num(q[2]) + ")");
  }
  return out;
}

// gfxcore::inverse_affine, with the scene's messages and a relative test for singularity
// (a determinant tiny against the matrix's scale would give a useless float inverse).
Mat4 checked_inverse(const Mat4& m, const char* fn) {
  for (double v : m.m)
    if (!std::isfinite(v)) throw std::invalid_argument(std::string(fn) + ": the transform has a non-finite entry");
  if (m(3, 0) != 0 || m(3, 1) != 0 || m(3, 2) != 0 || m(3, 3) != 1)
    throw std::invalid_argument(std::string(fn) + ": the transform must be affine (last row 0 0 0 1), got (" +
                                num(m(3, 0)) + ", " + num(m(3, 1)) + ", " + num(m(3, 2)) + ", " + num(m(3, 3)) + ")");
  const double det = affine_determinant(m);
  double scale = 0;
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 3; ++col) scale = std::max(scale, std::fabs(m(r, col)));
  if (!(std::fabs(det) > 1e-12 * scale * scale * scale))
    throw std::invalid_argument(std::string(fn) + ": the transform is singular (determinant " + num(det) + ")");
  return inverse_affine(m);
}


}  // namespace

// ---- small types ---------------------------------------------------------------

void Hits::resize(std::size_t n) {
  t.resize(n);
  u.resize(n);
  v.resize(n);
  prim_id.resize(n);
  geom_id.resize(n);
  inst_id.resize(n);
  normal.resize(3 * n);
}

RayBatch RayBatch::from_rows(StridedView<const Point3f> origins, StridedView<const Vector3f> directions,
                             StridedView<const float> tnear, StridedView<const float> tfar) {
  RayBatch b;
  for (int k = 0; k < 3; ++k) {
    if (!origins.empty())
      b.org[k] = StridedView<const float>(&origins[0].x + k, origins.size(), origins.stride_bytes());
    if (!directions.empty())
      b.dir[k] = StridedView<const float>(&directions[0].x + k, directions.size(), directions.stride_bytes());
  }
  b.tnear = tnear;
  b.tfar = tfar;
  return b;
}

bool have_embree() noexcept { return GFXCORE_EMBREE_MAJOR != 0; }

#if GFXCORE_EMBREE_MAJOR == 0
namespace detail {
std::unique_ptr<SceneBackend> make_embree_backend(const SceneOptions&) {
  throw std::invalid_argument("Scene: backend 'embree' is not available (gfxcore was built without Embree)");
}
}  // namespace detail
#endif

const char* backend_name(Backend b) noexcept { return b == Backend::embree ? "embree" : "native"; }

Backend parse_backend(const char* name) {
  const std::string s = name ? name : "";
  if (s == "native") return Backend::native;
  if (s == "embree") return Backend::embree;
  throw std::invalid_argument("unknown backend '" + s + "' (expected 'native' or 'embree')");
}

namespace detail {

Aabb GeometryData::prim_bounds(std::size_t prim) const {
  Aabb b;
  if (kind == GeomKind::mesh) {
    for (int k = 0; k < 3; ++k) {
      const float* v = triangle_vertex(prim, k);
      extend(b, Point3f{v[0], v[1], v[2]});
    }
  } else {
    const float* s = sphere(prim);
    // Round outward: center +- radius in float may land inside the true extent.
    for (int k = 0; k < 3; ++k) {
      get(b.lo, k) = std::nextafter(s[k] - s[3], -kInf);
      get(b.hi, k) = std::nextafter(s[k] + s[3], kInf);
    }
  }
  return b;
}


namespace {
int dominant_axis(const float d[3]) {  // as make_watertight_ray picks kz
  const float ax = std::fabs(d[0]), ay = std::fabs(d[1]), az = std::fabs(d[2]);
  return ax > ay ? (ax > az ? 0 : 2) : (ay > az ? 1 : 2);
}
}  // namespace

bool coherent_packet(const Ray* rays, std::size_t n) {
  const float* d0 = rays[0].d;
  const int axis = dominant_axis(d0);
  const float len0 = d0[0] * d0[0] + d0[1] * d0[1] + d0[2] * d0[2];
  for (std::size_t i = 1; i < n; ++i) {
    const float* d = rays[i].d;
    for (int k = 0; k < 3; ++k)
      if (std::signbit(d[k]) != std::signbit(d0[k])) return false;
    if (dominant_axis(d) != axis) return false;
    // Same signs: every term of the dot product is >= 0, so compare squares.
    const float dot = d[0] * d0[0] + d[1] * d0[1] + d[2] * d0[2];
    if (!(dot * dot >= kCoherentCos * kCoherentCos * len0 * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]))) return false;
  }
  return true;
}

bool coherent_groups(const Ray* rays, std::size_t n) {
#if GFXCORE_HAVE_AVX2
  if (active_isa() >= Isa::avx2) return avx2::coherent_groups(rays, n);
#endif
  for (std::size_t i = 0; i < n; i += 8)
    if (!coherent_packet(rays + i, std::min<std::size_t>(8, n - i))) return false;
  return true;
}

}  // namespace detail

// ---- the scene -------------------------------------------------------------------

class SceneImpl {
 public:
  explicit SceneImpl(const SceneOptions& o)
      : options(o), arena(detail::check_threads(o.threads, "Scene")) {
    backend = o.backend == Backend::embree ? detail::make_embree_backend(o) : detail::make_native_backend(o);
  }

  GeometryData& geometry(std::uint32_t id, const char* fn) {
    if (id >= data.geoms.size())
      throw std::out_of_range(std::string(fn) + ": geom_id " + std::to_string(id) + " out of range (the scene has " +
                              std::to_string(data.geoms.size()) + " geometries)");
    return *data.geoms[id];
  }
  void check_query(const RayBatch& rays, std::size_t out_size, const char* fn) const {
    if (!committed || dirty)
      throw std::invalid_argument(std::string(fn) + ": the scene has uncommitted changes; call commit() first");
    const std::size_t n = rays.size();
    auto same = [&](std::size_t m, const char* what) {
      if (m != n)
        throw std::invalid_argument(std::string(fn) + ": " + what + " has " + std::to_string(m) +
                                    " elements, origins " + std::to_string(n));
    };
    for (int k = 0; k < 3; ++k) same(rays.org[k].size(), "an origin component");
    for (int k = 0; k < 3; ++k) same(rays.dir[k].size(), "directions");
    same(rays.tnear.size(), "tnear");
    same(rays.tfar.size(), "tfar");
    same(out_size, "the output");
  }

  // Prepares rays [begin, begin + n); invalid ones are marked by valid[i] = false.
  static void prepare(const RayBatch& rays, std::size_t begin, std::size_t n, detail::Ray* out, bool* valid) {
    for (std::size_t i = 0; i < n; ++i) {
      detail::Ray& r = out[i];
      bool ok = true;
      for (int k = 0; k < 3; ++k) {
        r.o[k] = rays.org[k][begin + i];
        r.d[k] = rays.dir[k][begin + i];
        ok = ok && std::isfinite(r.o[k]) && std::isfinite(r.d[k]);
      }
      r.tnear = rays.tnear[begin + i];
      r.tfar = rays.tfar[begin + i];
      ok = ok && (r.d[0] != 0 || r.d[1] != 0 || r.d[2] != 0) && r.tnear <= r.tfar && !std::isnan(r.tfar);
      valid[i] = ok;
    }
  }

  void normal(const detail::Ray& ray, const detail::Hit& h, float* n) const {
    const GeometryData& g = *data.geoms[static_cast<std::size_t>(h.geom_id)];
    const Mat4* inv = h.inst_id >= 0 ? &data.insts[static_cast<std::size_t>(h.inst_id)].to_object : nullptr;
    double no[3];
    if (g.kind == GeomKind::mesh) {
      // The same floats from either source: vertex i's coordinate k at v[i][k * step].
      const float* v[3];
      std::size_t step = 1;
      if (h.tri != nullptr) {  // the backend's copy (Hit::tri)
        step = h.tri_stride;
        for (int i = 0; i < 3; ++i) v[i] = h.tri + 3 * i * step;
      } else {
        for (int i = 0; i < 3; ++i) v[i] = g.triangle_vertex(std::size_t(h.prim_id), i);
      }
      const double a[3] = {v[0][0], v[0][step], v[0][2 * step]};
      const double e1[3] = {double(v[1][0]) - a[0], double(v[1][step]) - a[1], double(v[1][2 * step]) - a[2]};
      const double e2[3] = {double(v[2][0]) - a[0], double(v[2][step]) - a[1], double(v[2][2 * step]) - a[2]};
      no[0] = e1[1] * e2[2] - e1[2] * e2[1];
      no[1] = e1[2] * e2[0] - e1[0] * e2[2];
      no[2] = e1[0] * e2[1] - e1[1] * e2[0];
    } else {
      double p[3];
      for (int k = 0; k < 3; ++k) p[k] = double(ray.o[k]) + double(h.t) * ray.d[k];
      if (inv) {
        double q[3];
        for (int r = 0; r < 3; ++r) q[r] = (*inv)(r, 0) * p[0] + (*inv)(r, 1) * p[1] + (*inv)(r, 2) * p[2] + (*inv)(r, 3);
        std::memcpy(p, q, sizeof p);
      }
      const float* s = g.sphere(std::size_t(h.prim_id));
      for (int k = 0; k < 3; ++k) no[k] = p[k] - s[k];
    }
    double nw[3] = {no[0], no[1], no[2]};
    if (inv)  // normals transform by the inverse transpose
      for (int c = 0; c < 3; ++c) nw[c] = (*inv)(0, c) * no[0] + (*inv)(1, c) * no[1] + (*inv)(2, c) * no[2];
    const double len = std::sqrt(nw[0] * nw[0] + nw[1] * nw[1] + nw[2] * nw[2]);
    for (int k = 0; k < 3; ++k) n[k] = len > 0 ? static_cast<float>(nw[k] / len) : 0.0f;
  }

  void rebuild_traced() {
    data.traced.clear();
    for (std::uint32_t g = 0; g < data.geoms.size(); ++g)
      if (data.geoms[g]->instances.empty()) data.traced.push_back({-1, g, true, {}, {}});
    for (std::uint32_t i = 0; i < data.insts.size(); ++i) {
      const auto& inst = data.insts[i];
      data.traced.push_back({std::int32_t(i), inst.geom, false, Affine3f::from(inst.to_object),
                             Affine3f::from(inst.to_world)});
    }
  }

  SceneOptions options;
  // Queries hold it shared, everything that changes the scene exclusive (gfxcore/scene.h).
  mutable detail::SharedExclusive lock;
  mutable detail::ThreadPool arena;  // pinned workers (core/thread_pool.h)
  detail::SceneData data;
  std::unique_ptr<detail::SceneBackend> backend;
  bool committed = false;
  bool dirty = true;
};

Scene::Scene(const SceneOptions& options) {
  m_impl = std::make_unique<SceneImpl>(options);
}
Scene::~Scene() = default;
Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;

std::uint32_t Scene::add_mesh(StridedView<const Point3f> vertices,
                              StridedView<const std::array<std::uint32_t, 3>> triangles) {
  if (vertices.empty() || triangles.empty())
    throw std::invalid_argument("add_mesh: a mesh needs at least one vertex and one triangle, got " +
                                std::to_string(vertices.size()) + " vertices and " +
                                std::to_string(triangles.size()) + " triangles");
  if (triangles.size() > 0x7fffffffu || vertices.size() > 0xffffffffu)
    throw std::invalid_argument("add_mesh: too many triangles or vertices");
  auto g = std::make_unique<GeometryData>();
  g->kind = GeomKind::mesh;
  g->vertex_count = vertices.size();
  g->prim_count = triangles.size();
  g->vertices = copy_finite_points(vertices, 1, "add_mesh", "vertices");
  g->indices.resize(3 * triangles.size());
  for (std::size_t i = 0; i < triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t idx = triangles[i][k];
      if (idx >= vertices.size())
        throw std::out_of_range("add_mesh: triangle " + std::to_string(i) + " has vertex index " +
                                std::to_string(idx) + ", but there are " + std::to_string(vertices.size()) +
                                " vertices");
      g->indices[3 * i + k] = idx;
    }
  std::unique_lock<detail::SharedExclusive> lock(m_impl->lock);
  m_impl->data.geoms.push_back(std::move(g));
  m_impl->data.top_dirty = true;
  m_impl->dirty = true;
  return static_cast<std::uint32_t>(m_impl->data.geoms.size() - 1);
}

std::uint32_t Scene::add_spheres(StridedView<const Point3f> centers, StridedView<const float> radii) {
  if (centers.empty() || centers.size() != radii.size())
    throw std::invalid_argument("add_spheres: need at least one sphere and as many radii as centers, got " +
                                std::to_string(centers.size()) + " centers and " + std::to_string(radii.size()) +
                                " radii");
  const std::vector<float> c = copy_finite_points(centers, 0, "add_spheres", "centers");
  auto g = std::make_unique<GeometryData>();
  g->kind = GeomKind::spheres;
  g->prim_count = centers.size();
  g->spheres.resize(4 * centers.size());
  for (std::size_t i = 0; i < centers.size(); ++i) {
    const float r = radii[i];
    if (!(r > 0) || !std::isfinite(r))
      throw std::invalid_argument("add_spheres: radii must be finite and > 0; radii[" + std::to_string(i) +
                                  "] is " + num(r));
    const float s[4] = {c[3 * i], c[3 * i + 1], c[3 * i + 2], r};
    std::memcpy(&g->spheres[4 * i], s, sizeof s);
  }
  std::unique_lock<detail::SharedExclusive> lock(m_impl->lock);
  m_impl->data.geoms.push_back(std::move(g));
  m_impl->data.top_dirty = true;
  m_impl->dirty = true;
  return static_cast<std::uint32_t>(m_impl->data.geoms.size() - 1);
}

std::uint32_t Scene::add_instance(std::uint32_t geom_id, const Mat4& object_to_world) {
  std::unique_lock<detail::SharedExclusive> lock(m_impl->lock);
  GeometryData& g = m_impl->geometry(geom_id, "add_instance");
  const Mat4 inv = checked_inverse(object_to_world, "add_instance");
  const auto id = static_cast<std::uint32_t>(m_impl->data.insts.size());
  m_impl->data.insts.push_back({geom_id, object_to_world, inv});
  g.instances.push_back(id);
  m_impl->data.top_dirty = true;
  m_impl->dirty = true;
  return id;
}

void Scene::set_transform(std::uint32_t inst_id, const Mat4& object_to_world) {
  std::unique_lock<detail::SharedExclusive> lock(m_impl->lock);
  auto& insts = m_impl->data.insts;
  if (inst_id >= insts.size())
    throw std::out_of_range("set_transform: inst_id " + std::to_string(inst_id) + " out of range (the scene has " +
                            std::to_string(insts.size()) + " instances)");
  insts[inst_id].to_object = checked_inverse(object_to_world, "set_transform");
  insts[inst_id].to_world = object_to_world;
  m_impl->data.top_dirty = true;
  m_impl->dirty = true;
}

void Scene::update_vertices(std::uint32_t geom_id, StridedView<const Point3f> vertices) {
  const std::vector<float> v = copy_finite_points(vertices, 0, "update_vertices", "vertices");
  std::unique_lock<detail::SharedExclusive> lock(m_impl->lock);
  GeometryData& g = m_impl->geometry(geom_id, "update_vertices");
  if (g.kind != GeomKind::mesh)
    throw std::invalid_argument("update_vertices: geometry " + std::to_string(geom_id) + " is not a mesh");
  if (vertices.size() != g.vertex_count)
    throw std::invalid_argument("update_vertices: mesh " + std::to_string(geom_id) + " has " +
                                std::to_string(g.vertex_count) + " vertices, got " + std::to_string(vertices.size()));
  // In place: the Embree backend shares this buffer.
  std::memcpy(g.vertices.data(), v.data(), v.size() * sizeof(float));
  if (g.change == detail::Change::none) g.change = detail::Change::refit;
  m_impl->data.top_dirty = true;  // the instance bounds move with the mesh
  m_impl->dirty = true;
}

void Scene::rebuild(std::uint32_t geom_id) {
  std::unique_lock<detail::SharedExclusive> lock(m_impl->lock);
  m_impl->geometry(geom_id, "rebuild").change = detail::Change::rebuild;
  m_impl->data.top_dirty = true;
  m_impl->dirty = true;
}

void Scene::commit() {
  SceneImpl& s = *m_impl;
  std::unique_lock<detail::SharedExclusive> lock(s.lock);
  if (s.data.geoms.empty()) throw std::invalid_argument("commit: the scene has no geometry");
  if (!s.dirty) return;
  if (s.data.top_dirty) s.rebuild_traced();
  s.arena.execute([&] { s.backend->commit(s.data); });
  for (auto& g : s.data.geoms) g->change = detail::Change::none;
  s.data.top_dirty = false;
  s.committed = true;
  s.dirty = false;
}

void Scene::intersect(const RayBatch& rays, Hits& hits, const CancelToken* cancel) const {
  const SceneImpl& s = *m_impl;
  std::shared_lock<detail::SharedExclusive> lock(s.lock);
  s.check_query(rays, rays.size(), "intersect");
  const std::size_t n = rays.size();
  hits.resize(n);
  auto body = [&](const tbb::blocked_range<std::size_t>& range) {
    detail::Ray ray[kChunk];
    detail::Hit hit[kChunk];
    bool valid[kChunk];
    for (std::size_t begin = range.begin(); begin < range.end(); begin += kChunk) {
      check_cancel(cancel, "intersect");
      const std::size_t m = std::min(kChunk, range.end() - begin);
      SceneImpl::prepare(rays, begin, m, ray, valid);
      std::size_t packed = 0;  // valid rays, compacted
      detail::Ray live[kChunk];
      for (std::size_t i = 0; i < m; ++i)
        if (valid[i]) live[packed++] = ray[i];
      for (std::size_t i = 0; i < packed; ++i) hit[i] = {kInf, 0, 0, -1, -1, -1};
      s.backend->intersect(live, hit, packed);
      std::size_t k = 0;
      for (std::size_t i = 0; i < m; ++i) {
        const std::size_t j = begin + i;
        const detail::Hit& h = valid[i] ? hit[k++] : kMiss;
        hits.t[j] = h.t, hits.u[j] = h.u, hits.v[j] = h.v;
        hits.prim_id[j] = h.prim_id, hits.geom_id[j] = h.geom_id, hits.inst_id[j] = h.inst_id;
        float* nrm = &hits.normal[3 * j];
        if (h.geom_id >= 0) s.normal(ray[i], h, nrm);
        else nrm[0] = nrm[1] = nrm[2] = 0.0f;
      }
    }
  };
  s.arena.execute(
      [&] { tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kTaskRays), body, tbb::simple_partitioner()); });
}

void Scene::occluded(const RayBatch& rays, StridedView<bool> out, const CancelToken* cancel) const {
  const SceneImpl& s = *m_impl;
  std::shared_lock<detail::SharedExclusive> lock(s.lock);
  s.check_query(rays, out.size(), "occluded");
  auto body = [&](const tbb::blocked_range<std::size_t>& range) {
    detail::Ray ray[kChunk], live[kChunk];
    bool valid[kChunk], hit[kChunk];
    for (std::size_t begin = range.begin(); begin < range.end(); begin += kChunk) {
      check_cancel(cancel, "occluded");
      const std::size_t m = std::min(kChunk, range.end() - begin);
      SceneImpl::prepare(rays, begin, m, ray, valid);
      std::size_t packed = 0;
      for (std::size_t i = 0; i < m; ++i)
        if (valid[i]) live[packed++] = ray[i];
      for (std::size_t i = 0; i < packed; ++i) hit[i] = false;
      s.backend->occluded(live, hit, packed);
      std::size_t k = 0;
      for (std::size_t i = 0; i < m; ++i) out[begin + i] = valid[i] ? hit[k++] : false;
    }
  };
  s.arena.execute(
      [&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rays.size(), kTaskRays), body, tbb::simple_partitioner());
      });
}

SceneStats Scene::stats() const {
  const SceneImpl& s = *m_impl;
  std::shared_lock<detail::SharedExclusive> lock(s.lock);
  SceneStats st;
  st.backend = s.options.backend;
  st.geometry_count = s.data.geoms.size();
  st.instance_count = s.data.insts.size();
  st.traced_instances = s.data.traced.size();
  s.backend->stats(st);
  return st;
}

Backend Scene::backend() const { return m_impl->options.backend; }
int Scene::threads() const { return m_impl->arena.threads(); }
bool Scene::committed() const {
  std::shared_lock<detail::SharedExclusive> lock(m_impl->lock);
  return m_impl->committed && !m_impl->dirty;
}

}  // namespace gfxcore

// What a Scene holds (its own copies of the inputs) and the interface its two
// backends implement. The Scene front (scene.cpp) validates, tracks changes, prepares
// rays, runs the thread pool and derives normals; a backend builds and traces.
#pragma once

#include <gfxcore/scene.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace gfxcore::detail {

enum class GeomKind { mesh, spheres };
enum class Change { none, refit, rebuild };

struct GeometryData {
  GeomKind kind = GeomKind::mesh;
  // Mesh: 3 floats per vertex plus one padding float (Embree reads 16 bytes at the
  // last vertex); 3 indices per triangle.
  std::vector<float> vertices;
  std::vector<std::uint32_t> indices;
  // Spheres: x, y, z, radius (Embree's FLOAT4 sphere-point layout).
  std::vector<float> spheres;
  std::size_t prim_count = 0;
  std::size_t vertex_count = 0;
  std::vector<std::uint32_t> instances;  // inst_ids placing this geometry
  Change change = Change::rebuild;       // since the last commit

  const float* vertex(std::uint32_t i) const { return vertices.data() + 3 * std::size_t(i); }
  const float* triangle_vertex(std::size_t prim, int k) const { return vertex(indices[3 * prim + k]); }
  const float* sphere(std::size_t prim) const { return spheres.data() + 4 * prim; }
  Aabb prim_bounds(std::size_t prim) const;
};

struct InstanceData {
  std::uint32_t geom = 0;
  Mat4 to_world;   // double, as given
  Mat4 to_object;  // its inverse
};

// One entry of the top level: an instance, or a geometry traced in place.
struct TracedInstance {
  std::int32_t inst_id = -1;  // -1: in place
  std::uint32_t geom = 0;
  bool identity = true;       // in place: rays are used untransformed
  Affine3f to_object{};       // float, rounded from the double inverse
  Affine3f to_world{};
};

struct SceneData {
  std::vector<std::unique_ptr<GeometryData>> geoms;
  std::vector<InstanceData> insts;
  std::vector<TracedInstance> traced;  // rebuilt by the front at commit when top_dirty
  bool top_dirty = true;
};

// A prepared ray (world space). Invalid rays (NaN, zero direction, tnear > tfar) are
// never handed to a backend: the front fills their miss itself.
struct Ray {
  float o[3], d[3];
  float tnear, tfar;
};
struct Hit {
  float t, u, v;
  std::int32_t prim_id, geom_id, inst_id;
  // Where a backend holds a copy of the hit triangle's vertices (bit for bit those of
  // the mesh), when it has one: the nine coordinates v0.x, v0.y, v0.z, v1.x, ... v2.z at
  // tri[k * tri_stride], k = 0..8 (the native backend's leaf triangles, which its
  // traversal has just read: the front derives the normal from them instead of the
  // mesh's indices and vertices, which miss in cache). Null otherwise; valid until the
  // backend's next commit.
  const float* tri = nullptr;
  std::uint32_t tri_stride = 0;
};

// Whether rays[0 .. n) (prepared, valid) are coherent enough to be traced together (the
// native packet path, Embree's coherent flag): every direction has the same sign in
// each component and the same dominant axis as the first, and lies within about 8
// degrees of it (cos >= kCoherentCos). Identical or nearby origins are not required
// (orthographic cameras); rays that leave one point in similar directions, camera and
// shadow rays towards one light, pass. O(n), a few operations per ray.
inline constexpr float kCoherentCos = 0.99f;
bool coherent_packet(const Ray* rays, std::size_t n);
// Whether every group of 8 consecutive rays of rays[0 .. n) (the last one shorter) passes
// coherent_packet; in SIMD where the CPU has it (the Embree backend's coherent flag).
bool coherent_groups(const Ray* rays, std::size_t n);

class SceneBackend {
 public:
  virtual ~SceneBackend() = default;
  // Brings the acceleration structures up to date with `data` (geometries' change
  // flags, data.top_dirty). Runs inside the scene's arena.
  virtual void commit(const SceneData& data) = 0;
  // `hits` comes in as misses; a backend writes those rays that hit.
  virtual void intersect(const Ray* rays, Hit* hits, std::size_t n) const = 0;
  virtual void occluded(const Ray* rays, bool* out, std::size_t n) const = 0;
  virtual void stats(SceneStats& s) const = 0;
};

std::unique_ptr<SceneBackend> make_native_backend(const SceneOptions& options);
// Throws std::invalid_argument in a build without Embree.
std::unique_ptr<SceneBackend> make_embree_backend(const SceneOptions& options);

}  // namespace gfxcore::detail

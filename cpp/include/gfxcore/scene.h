// gfxcore/scene.h: two-level ray tracing scenes with a native and an Embree backend.
//
// Conventions:
// - Right-handed world, units of the caller (gfxcore/math.h). Rays are o + t d with
//   t in [tnear, tfar], d of any non-zero length; t is reported in world units of |d|.
// - Geometries: triangle meshes (vertices, triangles v0 v1 v2) and spheres (center,
//   radius). Triangles are two-sided; barycentrics follow Moller-Trumbore (the hit is
//   (1 - u - v) v0 + u v1 + v v2); spheres report u = v = 0 and the nearest root in
//   [tnear, tfar] (the far root from inside).
// - Instances: a geometry placed by an affine 4x4 object-to-world matrix (row-major,
//   column vectors, last row 0 0 0 1, invertible). Rays are carried into object space
//   per instance. A geometry with no instance is traced once in place (inst_id -1);
//   once it has instances, only those are traced.
// - Hits: t (inf on a miss), u, v, prim_id, geom_id, inst_id (-1 on a miss; inst_id -1
//   for a geometry traced in place), and the unit world-space geometric normal
//   ((v1 - v0) x (v2 - v0) normalized, or (p - c) / R, carried to world space by the
//   inverse transpose; zero on a miss). A ray with a NaN component, a NaN tnear/tfar,
//   a zero direction or tnear > tfar misses.
// - The native backend traces with the watertight test of gfxcore/bvh.h on binned or
//   sweep SAH BVHs (one per geometry, one over the instances), each collapsed into an
//   8-wide BVH for the traversal (AVX2 where the CPU has it; set_max_isa caps it, with
//   identical results). The Embree backend
//   builds the same scene in Embree (robust mode); both fill the same Hits.
// - Ties: among hits at the same t the one with the least (inst_id, geom_id, prim_id)
//   is reported (inst_id -1, a geometry traced in place, first), whatever order the
//   traversal visits them in (native backend; Embree reports one of them).
// - Coherent rays: intersect and occluded look at each group of 8 consecutive valid
//   rays of a batch (invalid rays are skipped, so groups follow the order of the valid
//   ones; a tail of fewer than 8 is traced ray by ray). A group is coherent when all
//   its directions have the signs of the first ray's direction in every component
//   (-0 counts as negative), the same largest |component| axis, and lie within about
//   8 degrees of it (dot >= 0.99 |d0| |d|); origins may differ. Camera rays in pixel
//   order (pinhole or orthographic) pass except across the image's axis crossings;
//   random rays do not. The native backend traces a coherent group as one packet
//   (AVX2 only; the scalar kernel traces every ray alone), the Embree backend passes its
//   coherent flag for a chunk of 64 rays whose groups all pass. The packet path returns
//   bit-identical hits (t, u, v, ids, normal) to the single-ray path, so the rule only
//   changes speed: order camera rays so that neighbours are consecutive.
// Thread safety (gfxcore/threads.h): every method may be called from any thread. The
// queries (intersect, occluded, stats, committed) run concurrently with each other; the
// mutations (add_*, set_transform, update_vertices, rebuild, commit) wait until running
// queries have finished and run alone, and queries arriving meanwhile wait for them (a
// waiting mutation holds off new queries, so it cannot be starved). A query made between
// a mutation and its commit (say on another thread) throws std::invalid_argument
// (uncommitted changes); one thread that mutates and commits while others query should
// expect that, or order its calls. Each query runs on the scene's oneTBB arena of
// `threads` workers (0: all cores; at most kMaxThreads); results do not depend on the
// thread count.
// Lifetime: the scene copies every input it keeps (vertices, indices, spheres,
// matrices); caller memory is only read during the call that receives it.
#pragma once

#include <gfxcore/bvh.h>
#include <gfxcore/export.h>
#include <gfxcore/math.h>
#include <gfxcore/threads.h>
#include <gfxcore/view.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace gfxcore {

enum class Backend : int { native = 0, embree = 1 };

struct SceneOptions {
  Backend backend = Backend::native;
  int threads = 0;              // worker threads for builds and queries; 0: all cores
  BuildOptions build;           // native backend: how bottom and top levels are built
  std::string embree_config;    // extra rtcNewDevice configuration, e.g. "isa=avx2"
};

// A batch of rays as six component views (structure of arrays; an (N, 3) array is the
// same with a 12-byte stride, see from_rows) and per-ray tnear / tfar. A view of
// stride 0 broadcasts one value (see RayBatch::uniform_range).
struct GFXCORE_API RayBatch {
  std::array<StridedView<const float>, 3> org;
  std::array<StridedView<const float>, 3> dir;
  StridedView<const float> tnear;
  StridedView<const float> tfar;

  std::size_t size() const { return org[0].size(); }
  // Rows of (x, y, z) for origins and directions; tnear / tfar views of size() values.
  static RayBatch from_rows(StridedView<const Point3f> origins,
                            StridedView<const Vector3f> directions,
                            StridedView<const float> tnear, StridedView<const float> tfar);
  // Stride-0 views of `value` of `count` elements (value must outlive the batch).
  static StridedView<const float> uniform(const float& value, std::size_t count) {
    return StridedView<const float>(&value, count, 0);
  }
};

// Closest-hit results, one entry per ray (structure of arrays, owned).
struct GFXCORE_API Hits {
  std::vector<float> t, u, v;
  std::vector<std::int32_t> prim_id, geom_id, inst_id;
  std::vector<float> normal;  // 3 floats per ray
  std::size_t size() const { return t.size(); }
  void resize(std::size_t n);
};

struct SceneStats {
  struct Level {
    std::int32_t geom_id = -1;   // -1 for the top level
    bool spheres = false;
    BvhStats bvh;                // native backend only (zeros under Embree): the binary
                                 // SAH tree the traversal tree is collapsed from
    std::size_t wide_node_count = 0;  // native: nodes of the 8-wide tree that is traced
  };
  Backend backend = Backend::native;
  std::size_t geometry_count = 0;
  std::size_t instance_count = 0;     // explicit instances
  std::size_t traced_instances = 0;   // instances plus geometries traced in place
  std::vector<Level> bottom;          // one per geometry
  Level top;
};

class SceneImpl;

class GFXCORE_API Scene {
 public:
  // Throws std::invalid_argument for bad options (threads outside 0..kMaxThreads, bad
  // build options, the Embree backend in a build without Embree) and std::runtime_error
  // when Embree cannot create a device.
  explicit Scene(const SceneOptions& options = {});
  ~Scene();
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  // Adds a triangle mesh and returns its geom_id. At least one vertex and triangle;
  // vertices finite; every index < vertices.size() (std::out_of_range otherwise).
  // Both arrays are copied.
  std::uint32_t add_mesh(StridedView<const Point3f> vertices,
                         StridedView<const std::array<std::uint32_t, 3>> triangles);
  // Adds spheres (centers and radii, same count >= 1, finite, radii > 0); copied.
  std::uint32_t add_spheres(StridedView<const Point3f> centers, StridedView<const float> radii);
  // Places geometry `geom_id` by an affine, invertible object-to-world matrix; returns
  // the inst_id. Throws std::out_of_range / std::invalid_argument.
  std::uint32_t add_instance(std::uint32_t geom_id, const Mat4& object_to_world);
  // Moves instance `inst_id`; the next commit rebuilds only the top level.
  void set_transform(std::uint32_t inst_id, const Mat4& object_to_world);
  // Replaces the vertices of mesh `geom_id` (same count, finite); the next commit refits
  // that mesh's BVH bottom-up (O(N), topology kept). A rebuild is available through
  // rebuild(geom_id) when the motion has made the tree poor.
  void update_vertices(std::uint32_t geom_id, StridedView<const Point3f> vertices);
  // Marks a geometry for a full rebuild at the next commit.
  void rebuild(std::uint32_t geom_id);
  // Builds what changed since the last commit. Queries need a committed scene with at
  // least one geometry.
  void commit();

  // Closest hit per ray into `hits` (resized to rays.size()). Throws
  // std::invalid_argument when the scene has uncommitted changes or view sizes differ, and
  // Cancelled when `cancel` is cancelled (checked every 64 rays; `hits` is then partly
  // written).
  void intersect(const RayBatch& rays, Hits& hits, const CancelToken* cancel = nullptr) const;
  // Any hit in [tnear, tfar] per ray (early exit); out.size() == rays.size(). Cancelled
  // as intersect.
  void occluded(const RayBatch& rays, StridedView<bool> out, const CancelToken* cancel = nullptr) const;

  SceneStats stats() const;
  Backend backend() const;
  int threads() const;  // worker count actually used
  bool committed() const;

 private:
  std::unique_ptr<SceneImpl> m_impl;
};

GFXCORE_API const char* backend_name(Backend b) noexcept;  // "native", "embree"
// Inverse of backend_name; throws std::invalid_argument naming the accepted values.
GFXCORE_API Backend parse_backend(const char* name);
// Whether this build has the Embree backend.
GFXCORE_API bool have_embree() noexcept;

}  // namespace gfxcore

// The native traversal kernels' interface (trace_<isa>.cpp, written once in
// trace_kernel.h): what the native backend hands them, as plain pointers, so that the
// kernels call no inline function compiled outside their ISA namespace.
#pragma once

#include "bvh/wide_bvh.h"
#include "scene/scene_data.h"

#include <cstddef>
#include <cstdint>

namespace gfxcore::detail {

// Words per triangle in TraceGeometry::triangles: 9 coordinates and the primitive id.
inline constexpr std::size_t kLeafWords = 10;

// One geometry's bottom level.
struct TraceGeometry {
  const WideNode* nodes;
  const std::uint32_t* prims;  // the binary tree's leaf order: position -> primitive id (spheres)
  // Meshes: the vertices of each leaf's triangles, copied from the mesh in leaf order (no
  // index lookups while tracing): a leaf of `count` triangles at positions [first,
  // first + count) takes the kLeafWords * count words from kLeafWords * first on, as
  // runs of `count`: v0.x of each, v0.y of each, ..., v2.z, then the primitive ids (as
  // uint32 bits), so that W triangles load as W lanes and a hit's id is on the lines
  // just read.
  const float* triangles;
  const float* spheres;  // sphere sets: x, y, z, radius per primitive id; null for meshes
};

struct TraceScene {
  const TraceGeometry* geoms;
  const WideNode* top;
  const std::uint32_t* top_prims;  // leaf position -> index into traced
  const TracedInstance* traced;
  // The top level is a root with one slot, a leaf of one in-place (identity) instance:
  // rays go straight to its bottom level. Its box is the bottom root's, and a box inside
  // another is never entered by a ray the outer one rejects (the slab distances round
  // monotonically), so skipping the top test changes no hit.
  bool single;
  // single, a mesh, and its nodes and leaf triangles take at least kInterleaveBytes: the
  // single-ray kernel walks rays in turns (trace_kernel.h, trace_interleaved).
  bool interleave;
};

// Interleaving rays pays where their walks wait for memory: measured at 1 thread (CPU
// time, R2 / R3 of bench_bvh and benchmarks/bvh_scenes.py, this branch's RESULTS.md), it
// cut S1 (64 MB of nodes and leaf triangles) by 30% / 40%, S2 (52 MB) by 24% / 25%, the
// armadillo (19 MB) by 13% / 17%, and slowed the conference room (17 MB) by 23% / 34%.
// Below this size the rays are traced one after the other (the armadillo's gain is given
// up so that no scene measured is slower).
inline constexpr std::size_t kInterleaveBytes = std::size_t(32) << 20;

}  // namespace gfxcore::detail

namespace gfxcore {
namespace scalar {
void trace_intersect(const detail::TraceScene& s, const detail::Ray* rays, detail::Hit* hits, std::size_t n);
void trace_occluded(const detail::TraceScene& s, const detail::Ray* rays, bool* out, std::size_t n);
}  // namespace scalar
namespace avx2 {
void trace_intersect(const detail::TraceScene& s, const detail::Ray* rays, detail::Hit* hits, std::size_t n);
void trace_occluded(const detail::TraceScene& s, const detail::Ray* rays, bool* out, std::size_t n);
// detail::coherent_groups in 8 lanes.
bool coherent_groups(const detail::Ray* rays, std::size_t n);
}  // namespace avx2
}  // namespace gfxcore

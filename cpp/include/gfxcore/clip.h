// gfxcore/clip.h: Sutherland-Hodgman clipping of polygons in homogeneous coordinates.
//
// A plane is four coefficients (a, b, c, d); a point (x, y, z, w) is inside when
// a x + b y + c z + d w >= 0. Clipping happens before any perspective divide, so a
// vertex behind the eye (w <= 0) is cut away, never divided. The frustum planes of
// OpenGL clip space are -w <= x, y, z <= w.
//
// Determinism: the point where an edge crosses a plane is always computed from the
// edge's inside end toward its outside end, so two polygons sharing an edge (two
// triangles of a mesh) get bit-identical new vertices on it and no crack opens.
#pragma once

#include <gfxcore/export.h>

#include <cstddef>

namespace gfxcore {

struct Vec4d {
  double x, y, z, w;
};

struct ClipPlane {
  double a, b, c, d;
};

// The six planes of OpenGL clip space: left, right, bottom, top, near, far.
GFXCORE_API const ClipPlane* frustum_planes() noexcept;

// Most vertices a triangle can have after clipping against `plane_count` planes (a convex
// polygon gains at most one vertex per plane).
constexpr std::size_t max_clipped_vertices(std::size_t plane_count) { return 3 + plane_count; }

// Most vertices any polygon of n vertices can have after clipping against `plane_count`
// planes: one plane turns m vertices into at most floor(3 m / 2) (it keeps the inside ones
// and adds two per inside run, and there are no more runs than inside or outside
// vertices). Rounding can leave a clipped triangle very slightly non-convex, so that a
// later plane nearly through it adds more than one vertex; a caller that must not fail
// on such a triangle gives this capacity (28 for a triangle against the six frustum
// planes).
constexpr std::size_t max_clipped_vertices_any(std::size_t n, std::size_t plane_count) {
  for (std::size_t k = 0; k < plane_count; ++k) n += n / 2;
  return n;
}

// Clips the polygon in[0..n) against each plane in turn and writes the result to `out`
// (capacity `cap`, which must be >= n + plane_count). Returns the number of vertices
// written: 0 when nothing is inside, else >= 3. `original`, when not null, receives for
// each output vertex the index of the input vertex it is (or -1 for a new one). Throws
// std::invalid_argument when cap < n + plane_count, or when the result does not fit
// (only a polygon that is not convex can have more than n + plane_count vertices; see
// max_clipped_vertices_any). Allocates nothing for triangles.
GFXCORE_API std::size_t clip_polygon(const Vec4d* in, std::size_t n, const ClipPlane* planes,
                                     std::size_t plane_count, Vec4d* out, std::size_t cap,
                                     int* original = nullptr);

}  // namespace gfxcore

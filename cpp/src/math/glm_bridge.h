// The one place where gfxcore's row-major Mat4 meets GLM's column-major storage.
// glm::dmat4 is indexed [column][row]; Mat4 is (row, col). Nothing else converts.
#pragma once

#include <gfxcore/math.h>

#include <glm/glm.hpp>

namespace gfxcore::detail {

inline glm::dmat4 to_glm(const Mat4& a) {
  glm::dmat4 g;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) g[c][r] = a(r, c);
  return g;
}

inline Mat4 from_glm(const glm::dmat4& g) {
  Mat4 a;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a(r, c) = g[c][r];
  return a;
}

inline glm::dvec3 to_glm(Point3d p) { return {p.x, p.y, p.z}; }
inline glm::dvec3 to_glm(Vector3d v) { return {v.x, v.y, v.z}; }

}  // namespace gfxcore::detail

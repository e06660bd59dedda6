// Inline box operations shared by the builders, the refit and the traversal.
#pragma once

#include <gfxcore/bvh.h>

#include <algorithm>
#include <cmath>

namespace gfxcore::detail {

inline float get(const Point3f& p, int axis) { return axis == 0 ? p.x : (axis == 1 ? p.y : p.z); }
inline float& get(Point3f& p, int axis) { return axis == 0 ? p.x : (axis == 1 ? p.y : p.z); }

inline void extend(Aabb& box, const Point3f& p) {
  box.lo = {std::min(box.lo.x, p.x), std::min(box.lo.y, p.y), std::min(box.lo.z, p.z)};
  box.hi = {std::max(box.hi.x, p.x), std::max(box.hi.y, p.y), std::max(box.hi.z, p.z)};
}
// Union; an empty `other` (lo > hi) leaves `box` unchanged.
inline void extend(Aabb& box, const Aabb& other) {
  box.lo = {std::min(box.lo.x, other.lo.x), std::min(box.lo.y, other.lo.y), std::min(box.lo.z, other.lo.z)};
  box.hi = {std::max(box.hi.x, other.hi.x), std::max(box.hi.y, other.hi.y), std::max(box.hi.z, other.hi.z)};
}
inline Aabb merge(Aabb a, const Aabb& b) {
  extend(a, b);
  return a;
}
inline Point3f center(const Aabb& b) {
  return {0.5f * (b.lo.x + b.hi.x), 0.5f * (b.lo.y + b.hi.y), 0.5f * (b.lo.z + b.hi.z)};
}
inline bool is_empty(const Aabb& b) { return !(b.lo.x <= b.hi.x && b.lo.y <= b.hi.y && b.lo.z <= b.hi.z); }
inline bool is_finite(const Aabb& b) {
  return std::isfinite(b.lo.x) && std::isfinite(b.lo.y) && std::isfinite(b.lo.z) &&
         std::isfinite(b.hi.x) && std::isfinite(b.hi.y) && std::isfinite(b.hi.z);
}
inline bool contains(const Aabb& outer, const Aabb& inner) {
  return outer.lo.x <= inner.lo.x && outer.lo.y <= inner.lo.y && outer.lo.z <= inner.lo.z &&
         outer.hi.x >= inner.hi.x && outer.hi.y >= inner.hi.y && outer.hi.z >= inner.hi.z;
}
inline bool operator==(const Aabb& a, const Aabb& b) {
  return a.lo.x == b.lo.x && a.lo.y == b.lo.y && a.lo.z == b.lo.z && a.hi.x == b.hi.x &&
         a.hi.y == b.hi.y && a.hi.z == b.hi.z;
}
// Half the surface area, in double (the SAH only needs ratios).
inline double half_area(const Aabb& b) {
  if (is_empty(b)) return 0.0;
  const double dx = double(b.hi.x) - b.lo.x, dy = double(b.hi.y) - b.lo.y, dz = double(b.hi.z) - b.lo.z;
  return dx * dy + dy * dz + dz * dx;
}

}  // namespace gfxcore::detail

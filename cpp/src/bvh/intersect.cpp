// The public single-ray triangle test (gfxcore/bvh.h).
#include <gfxcore/bvh.h>

#include "bvh/intersect.h"

namespace gfxcore {

std::optional<TriangleHit> intersect_triangle(Point3f o, Vector3f d, Point3f v0, Point3f v1, Point3f v2,
                                              float tnear, float tfar) {
  const float org[3] = {o.x, o.y, o.z}, dir[3] = {d.x, d.y, d.z};
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(org[k]) || !std::isfinite(dir[k])) return std::nullopt;
  if (dir[0] == 0.0f && dir[1] == 0.0f && dir[2] == 0.0f) return std::nullopt;
  const float a[3] = {v0.x, v0.y, v0.z}, b[3] = {v1.x, v1.y, v1.z}, c[3] = {v2.x, v2.y, v2.z};
  TriangleHit h{};
  if (!detail::intersect_watertight(detail::make_watertight_ray(org, dir), a, b, c, tnear, tfar, h.t, h.u, h.v))
    return std::nullopt;
  return h;
}

}  // namespace gfxcore

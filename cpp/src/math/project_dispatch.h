// Entry points of the per-ISA projection kernels (project_<isa>.cpp).
#pragma once

#include "math/screen_transform.h"

namespace gfxcore {
namespace scalar {
void project_points(const detail::ScreenTransform& st, StridedView<const Point3f> in,
                    StridedView<ScreenPoint> out);
}
namespace avx2 {
void project_points(const detail::ScreenTransform& st, StridedView<const Point3f> in,
                    StridedView<ScreenPoint> out);
}
}  // namespace gfxcore

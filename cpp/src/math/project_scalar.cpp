#include "math/project_dispatch.h"
#include "math/project_kernel.h"

namespace gfxcore::scalar {

void project_points(const detail::ScreenTransform& st, StridedView<const Point3f> in,
                    StridedView<ScreenPoint> out) {
  project_points<1>(st, in, out);
}

}  // namespace gfxcore::scalar

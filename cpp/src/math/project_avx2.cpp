#include "math/project_dispatch.h"
#include "math/project_kernel.h"

namespace gfxcore::avx2 {

void project_points(const detail::ScreenTransform& st, StridedView<const Point3f> in,
                    StridedView<ScreenPoint> out) {
  project_points<8>(st, in, out);
}

}  // namespace gfxcore::avx2

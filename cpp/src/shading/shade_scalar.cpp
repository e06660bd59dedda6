#include "shading/shade.h"
#include "shading/shade_kernel.h"

namespace gfxcore::scalar {

void shade_rect(const shading::detail::ShadeJob& job, int x0, int y0, int x1, int y1) {
  shade_rect<1>(job, x0, y0, x1, y1);
}

}  // namespace gfxcore::scalar

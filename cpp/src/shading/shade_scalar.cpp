#include "shading/shade.h"
#include "shading/shade_kernel.h"

namespace gfxcore::scalar {

void shade_rows(const shading::detail::ShadeJob& job, int y0, int y1) { shade_rows<1>(job, y0, y1); }

}  // namespace gfxcore::scalar

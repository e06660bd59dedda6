#include "shading/brdf.h"
#include "shading/brdf_kernel.h"

namespace gfxcore::avx2 {

void cook_torrance(const shading::detail::Inputs& in, const shading::detail::TermsOut& out) {
  cook_torrance_all<8>(in, out);
}

void metal_rough(const shading::detail::Inputs& in, float* out) { metal_rough_all<8>(in, out); }

}  // namespace gfxcore::avx2

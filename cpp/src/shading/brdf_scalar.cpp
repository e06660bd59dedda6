#include "shading/brdf.h"
#include "shading/brdf_kernel.h"

namespace gfxcore::scalar {

void cook_torrance(const shading::detail::Inputs& in, const shading::detail::TermsOut& out) {
  cook_torrance_all<1>(in, out);
}

void metal_rough(const shading::detail::Inputs& in, float* out) { metal_rough_all<1>(in, out); }

}  // namespace gfxcore::scalar

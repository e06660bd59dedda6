// The BRDF kernels' interface (brdf_<isa>.cpp).
#pragma once

#include <gfxcore/shading.h>

#include <cstddef>

namespace gfxcore::shading::detail {

// alpha = roughness^2 is clamped to at least this, so that D stays finite at roughness 0.
inline constexpr float kMinAlpha = 1e-3f;

// Byte pointers and strides of the batched inputs (stride 0 repeats an element).
struct Inputs {
  std::size_t count;
  const std::byte *n, *l, *v, *roughness, *f0, *base, *metalness;
  std::size_t n_stride, l_stride, v_stride, roughness_stride, f0_stride, base_stride, metalness_stride;
  bool gather_ok;  // all strides fit the 32-bit offsets of the 8-lane gathers
};

struct TermsOut {
  float *D, *F, *G, *f_r;
};

}  // namespace gfxcore::shading::detail

namespace gfxcore {
namespace scalar {
void cook_torrance(const shading::detail::Inputs& in, const shading::detail::TermsOut& out);
void metal_rough(const shading::detail::Inputs& in, float* out);
}  // namespace scalar
namespace avx2 {
void cook_torrance(const shading::detail::Inputs& in, const shading::detail::TermsOut& out);
void metal_rough(const shading::detail::Inputs& in, float* out);
}  // namespace avx2
}  // namespace gfxcore

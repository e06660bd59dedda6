#include "shading/shade.h"
#include "shading/shade_kernel.h"

namespace gfxcore::avx512 {

// Spans of 32 pixels as two independent 16-lane zmm halves (simd/pair.h over
// simd/wide16.h), then 16, 8 and 1: the AVX2 variant's two interleaved chains, each
// twice as wide, in the same number of instructions. The output is the other variants'
// bit for bit.
void shade_rect(const shading::detail::ShadeJob& job, int x0, int y0, int x1, int y1) {
  shade_rect<32, 16, 8>(job, x0, y0, x1, y1);
}

}  // namespace gfxcore::avx512

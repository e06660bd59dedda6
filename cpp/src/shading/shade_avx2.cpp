#include "shading/shade.h"
#include "shading/shade_kernel.h"

namespace gfxcore::avx2 {

// Spans of 16 pixels as two independent 8-lane halves (simd/pair.h), then 8, then 1. An
// 8-pixel span is ~520 instructions, more than the out-of-order window, and ran at IPC
// ~2.2, bound by its dependency chains; two halves interleaved operation by operation give
// the core two chains to overlap. Same lanes, same operations: the output is the 8-lane
// pass's bit for bit. A/B at 1 thread, medians of three alternations (2026-12-13):
// BM_raster W2_ggx_one_pass 59.3 -> 55.0 ms, W2_lambert_one_pass 50.9 -> 49.4 ms,
// BM_shade_fullscreen (textured) 69.5 -> 55.9 ms.
void shade_rect(const shading::detail::ShadeJob& job, int x0, int y0, int x1, int y1) {
  shade_rect<16, 8>(job, x0, y0, x1, y1);
}

}  // namespace gfxcore::avx2

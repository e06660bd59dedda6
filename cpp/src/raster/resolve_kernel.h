// The attribute resolve, written once over the lane width W (1 or 8), lanes across a
// pixel's channels: per pixel the draw won, its triangle's three vertex rows are loaded
// W channels at a time and a = b0 a0 + b1 a1 + b2 a2 with b0 = 1 - b1 - b2, in that
// order (the reference's rounding), is stored into the pixel's row (or, in a tile no
// draw has resolved into since the clear, into a row of scratch streamed out whole).
// Vertex rows are contiguous loads, not gathers: neighbouring pixels share triangles, so
// they come from L1. The draw ids of W pixels are tested at once. Included only by
// resolve_<isa>.cpp.
#pragma once

#include "raster/resolve.h"
#include "raster/stream.h"
#include "simd/gather.h"

#include <algorithm>

namespace gfxcore::GFXCORE_ISA {

template <int W>
struct Resolve {
  using vf = simd::vfloat<W>;
  using vi = simd::vint<W>;
  using vm = simd::vmask<W>;

  // A pixel the draw won, into `out`; v is its element in the visibility view. Spill:
  // the last vector is stored whole, its lanes past the channels as +0 (into the next
  // pixels' places, which are still 0 or written after this one: a scratch row written
  // in increasing x, padded by W floats); otherwise only the channels are stored.
  template <bool Spill>
  static void pixel(const raster::ResolveJob& j, float* out, std::size_t v) {
    const std::int32_t* tri = j.triangles + std::size_t(j.pixels.triangle_id[v]) * j.triangle_stride;
    const float* a0 = j.vertex_attributes + std::size_t(tri[0]) * j.vertex_stride;
    const float* a1 = j.vertex_attributes + std::size_t(tri[1]) * j.vertex_stride;
    const float* a2 = j.vertex_attributes + std::size_t(tri[2]) * j.vertex_stride;
    const float b1s = j.pixels.barycentrics[2 * v], b2s = j.pixels.barycentrics[2 * v + 1];
    const vf b1 = vf::broadcast(b1s), b2 = vf::broadcast(b2s), b0 = vf::broadcast(1.0f - b1s - b2s);
    const int k = int(j.channels);
    for (int c = 0; c < k; c += W) {
      const vm m = simd::lanes_below<W>(c, k);
      const vf r = b0 * simd::load(a0 + c, m) + b1 * simd::load(a1 + c, m) + b2 * simd::load(a2 + c, m);
      if constexpr (Spill) simd::store(out + c, simd::select(m, r, vf::broadcast(0.0f)));
      else simd::store(out + c, r, m);
    }
  }
};

template <int W>
inline void resolve_tile(const raster::ResolveJob& j) {
  using vi = simd::vint<W>;
  const std::size_t k = j.channels, n = std::size_t(j.x1 - j.x0) * k;
  for (int y = j.y0; y < j.y1; ++y) {
    float* const dst = j.attributes + (std::size_t(y) * j.stride + std::size_t(j.x0)) * k;
    float* const out = j.row ? j.row : dst;
    if (j.row) std::fill_n(j.row, n, 0.0f);
    const std::size_t in_row = j.pixels.index(j.x0, y);
    for (int x = j.x0; x < j.x1; x += W) {
      const auto valid = simd::lanes_below<W>(x, j.x1);
      const std::size_t in = in_row + std::size_t(x - j.x0);
      const auto mine = valid & (simd::load(j.pixels.draw_id + in, valid) == vi::broadcast(j.draw));
      for (unsigned b = simd::bits(mine); b != 0; b &= b - 1) {
        const std::size_t lane = std::size_t(__builtin_ctz(b)), i = std::size_t(x - j.x0) + lane;
        if (j.row) Resolve<W>::template pixel<true>(j, out + i * k, in + lane);
        else Resolve<W>::template pixel<false>(j, out + i * k, in + lane);
      }
    }
    if (j.row) raster::stream_copy(dst, j.row, n);
  }
  if (j.row) _mm_sfence();
}

}  // namespace gfxcore::GFXCORE_ISA

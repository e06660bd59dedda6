// The attribute resolve, written once over the lane width W (1 or 8), lanes across a
// pixel's channels: per pixel the draw won, its triangle's three vertex rows are loaded
// W channels at a time and a = b0 a0 + b1 a1 + b2 a2 with b0 = 1 - b1 - b2, in that
// order (the reference's rounding), is stored straight into the pixel's row (contiguous
// loads, not gathers; plain stores of the pixel's channels, simd::store_first). The draw
// ids of W pixels are tested at once. Draws of at most W channels take resolve_narrow: one
// masked load per vertex row and the job's fields in registers (W2's six channels:
// 126 M -> 69 M instructions a frame, 69 -> 38 a pixel).
// Included only by resolve_<isa>.cpp.
#pragma once

#include "raster/resolve.h"
#include "simd/gather.h"

#include <algorithm>
#include <utility>

namespace gfxcore::GFXCORE_ISA {

template <int W>
struct Resolve {
  using vf = simd::vfloat<W>;
  using vi = simd::vint<W>;
  using vm = simd::vmask<W>;

  // Zeros into framebuffer pixel p (of a tile whose buffer held an earlier frame's values).
  static void zero(const raster::ResolveJob& j, std::size_t p) {
    float* out = j.attributes + p * j.channels;
    const int k = int(j.channels);
    for (int c = 0; c < k; c += W) simd::store_first(out + c, vf::broadcast(0.0f), std::min(W, k - c));
  }

  // Framebuffer pixel p, which the draw won; v is its element in the visibility view.
  static void pixel(const raster::ResolveJob& j, std::size_t p, std::size_t v) {
    const std::int32_t* tri = j.triangles + std::size_t(j.pixels.triangle_id[v]) * j.triangle_stride;
    const float* a0 = j.vertex_attributes + std::size_t(tri[0]) * j.vertex_stride;
    const float* a1 = j.vertex_attributes + std::size_t(tri[1]) * j.vertex_stride;
    const float* a2 = j.vertex_attributes + std::size_t(tri[2]) * j.vertex_stride;
    const float b1s = j.pixels.barycentrics[2 * v], b2s = j.pixels.barycentrics[2 * v + 1];
    const vf b1 = vf::broadcast(b1s), b2 = vf::broadcast(b2s), b0 = vf::broadcast(1.0f - b1s - b2s);
    float* out = j.attributes + p * j.channels;
    const int k = int(j.channels);
    for (int c = 0; c < k; c += W) {
      const vm m = simd::lanes_below<W>(c, k);
      const vf r = b0 * simd::load(a0 + c, m) + b1 * simd::load(a1 + c, m) + b2 * simd::load(a2 + c, m);
      simd::store_first(out + c, r, std::min(W, k - c));
    }
  }
};

// The walk both resolves share: per W-lane span of the tile's rows, `mine(p, v)` for each
// pixel the draw won (p: its element in the output, v: in the visibility view) and, when
// the job asks for it, `other(p)` for the rest.
template <int W, class Mine, class Other>
inline void for_each_pixel(const raster::ResolveJob& j, Mine mine, Other other) {
  using vi = simd::vint<W>;
  for (int y = j.y0; y < j.y1; ++y) {
    const std::size_t row = std::size_t(y - j.out_y) * j.stride - std::size_t(j.out_x), in_row = j.pixels.index(j.x0, y);
    for (int x = j.x0; x < j.x1; x += W) {
      const auto valid = simd::lanes_below<W>(x, j.x1);
      const std::size_t in = in_row + std::size_t(x - j.x0), out = row + std::size_t(x);
      const unsigned bits = simd::bits(valid & (simd::load(j.pixels.draw_id + in, valid) == vi::broadcast(j.draw)));
      if (bits == (1u << W) - 1) {  // the common case, without the lane search
#pragma GCC unroll 8
        for (std::size_t lane = 0; lane < std::size_t(W); ++lane) mine(out + lane, in + lane);
        continue;
      }
      for (unsigned b = bits; b != 0; b &= b - 1) {
        const std::size_t lane = std::size_t(__builtin_ctz(b));
        mine(out + lane, in + lane);
      }
      if (j.zero_others)
        for (unsigned b = simd::bits(valid) & ~bits; b != 0; b &= b - 1) other(out + std::size_t(__builtin_ctz(b)));
    }
  }
}

// A draw of K <= W channels (the common case): one masked vector per vertex row, the
// job's fields in registers (a copy: the stores through its pointers cannot change it),
// K a constant so that store_first's choice of stores is made at compile time.
template <int W, int K>
inline void resolve_narrow(const raster::ResolveJob& job) {
  using vf = simd::vfloat<W>;
  const raster::ResolveJob j = job;
  const auto m = simd::lanes_below<W>(0, K);
  constexpr std::size_t k = K;
  const std::int32_t* const ids = j.pixels.triangle_id;
  const float* const bary = j.pixels.barycentrics;
  for_each_pixel<W>(
      j,
      [&](std::size_t p, std::size_t v) {
        const std::int32_t* tri = j.triangles + std::size_t(ids[v]) * j.triangle_stride;
        const float b1s = bary[2 * v], b2s = bary[2 * v + 1];
        const vf b1 = vf::broadcast(b1s), b2 = vf::broadcast(b2s), b0 = vf::broadcast(1.0f - b1s - b2s);
        const vf r = b0 * simd::load(j.vertex_attributes + std::size_t(tri[0]) * j.vertex_stride, m) +
                     b1 * simd::load(j.vertex_attributes + std::size_t(tri[1]) * j.vertex_stride, m) +
                     b2 * simd::load(j.vertex_attributes + std::size_t(tri[2]) * j.vertex_stride, m);
        simd::store_first(j.attributes + p * k, r, K);
      },
      [&](std::size_t p) { simd::store_first(j.attributes + p * k, vf::broadcast(0.0f), K); });
}

// resolve_narrow for the job's channel count, one of 1..W.
template <int W, int... K>
inline void resolve_narrow_any(const raster::ResolveJob& j, std::integer_sequence<int, K...>) {
  (void)((j.channels == std::size_t(K + 1) && (resolve_narrow<W, K + 1>(j), true)) || ...);
}

template <int W>
inline void resolve_tile(const raster::ResolveJob& j) {
  if (j.channels <= std::size_t(W)) return resolve_narrow_any<W>(j, std::make_integer_sequence<int, W>{});
  for_each_pixel<W>(
      j, [&](std::size_t p, std::size_t v) { Resolve<W>::pixel(j, p, v); }, [&](std::size_t p) { Resolve<W>::zero(j, p); });
}

}  // namespace gfxcore::GFXCORE_ISA

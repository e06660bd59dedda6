// The rasterizer's vertex stage, written once over the lane width: object-space points
// (x, y, z) or homogeneous points (x, y, z, w) to homogeneous screen coordinates
// (X, Y, D, W) = rows * p (math/screen_transform.h). The stage also checks that every
// input coordinate is finite (the draw's validation of the positions, done here because
// the stage loads them anyway). Included only by vertex_<isa>.cpp.
#pragma once

#include "math/screen_transform.h"
#include "raster/setup.h"
#include "simd/vfloat.h"

#include <cstddef>
#include <limits>

namespace gfxcore::GFXCORE_ISA {

// The lanes whose float is infinite or NaN (its exponent field all ones).
template <int W>
inline simd::vmask<W> nonfinite(simd::vfloat<W> v) {
  const auto exponent = simd::vint<W>::broadcast(0x7f800000);
  return (simd::as_int(v) & exponent) == exponent;
}

// `bad` collects the lanes with a non-finite input.
template <int W, bool Homogeneous>
inline void transform_lanes(const detail::ScreenTransform& st, const std::byte* in, std::size_t stride,
                            std::byte* out, std::byte* snap_out, simd::vmask<W>& bad) {
  using vf = simd::vfloat<W>;
  vf x, y, z, w = vf::broadcast(1.0f);
  if constexpr (Homogeneous) simd::load4(in, stride, x, y, z, w);
  else simd::load3(in, stride, x, y, z);
  bad = bad | nonfinite(x) | nonfinite(y) | nonfinite(z);
  if constexpr (Homogeneous) bad = bad | nonfinite(w);
  vf r[4];
  for (int i = 0; i < 4; ++i) {
    const vf m0 = vf::broadcast(st.row[i][0]), m1 = vf::broadcast(st.row[i][1]);
    const vf m2 = vf::broadcast(st.row[i][2]), m3 = vf::broadcast(st.row[i][3]);
    // Same order as the projection kernel; for w = 1 the last term is m3 exactly.
    vf last = m3;
    if constexpr (Homogeneous) last = m3 * w;
    r[i] = simd::madd(m0, x, simd::madd(m1, y, simd::madd(m2, z, last)));
  }
  simd::store4(out, r[0], r[1], r[2], r[3]);
  // Outcode against near, far and the guard band (setup.h), then the snapped position.
  using vi = simd::vint<W>;
  const vf X = r[0], Y = r[1], D = r[2], Wc = r[3];
  const vf g = vf::broadcast(float(kGuardBandPixels)) * Wc;  // exact: a power of two
  const vf zero = vf::broadcast(0.0f);
  vi code = simd::bit_unless(D >= zero, std::int32_t(raster::kOutNear)) |
            simd::bit_unless(D <= Wc, std::int32_t(raster::kOutFar)) |
            simd::bit_unless(X >= zero - g, std::int32_t(raster::kOutLeft)) |
            simd::bit_unless(X <= g, std::int32_t(raster::kOutRight)) |
            simd::bit_unless(Y >= zero - g, std::int32_t(raster::kOutTop)) |
            simd::bit_unless(Y <= g, std::int32_t(raster::kOutBottom));
  code = code | simd::select(simd::is_zero(code), simd::bit_unless(Wc > zero, std::int32_t(raster::kBehindEye)),
                             vi::broadcast(0));
  const auto inside = simd::is_zero(code);
  const vf unit = vf::broadcast(float(1 << kSubpixelBits));
  const vf safe_w = simd::select(inside, Wc, vf::broadcast(1.0f));
  const vi sx = simd::select(inside, simd::round_to_int(X / safe_w * unit), vi::broadcast(0));
  const vi sy = simd::select(inside, simd::round_to_int(Y / safe_w * unit), vi::broadcast(0));
  // (raster::VertexSnap; the shift wraps, for the garbage of a non-finite vertex, which
  // the draw then rejects.)
  const vi x_code = simd::shift_left<8>(sx) | code;
  simd::store_pairs(reinterpret_cast<float*>(snap_out), simd::as_float(x_code), simd::as_float(sy));
}

// Returns whether every input coordinate was finite.
template <int W, bool Homogeneous>
inline bool transform_vertices(const detail::ScreenTransform& st, const void* in, std::size_t stride,
                               std::size_t n, raster::Xydw* out, raster::VertexSnap* snaps) {
  const auto* src = static_cast<const std::byte*>(in);
  auto* dst = reinterpret_cast<std::byte*>(out);
  auto* sdst = reinterpret_cast<std::byte*>(snaps);
  std::size_t i = 0;
  const std::size_t max_stride = static_cast<std::size_t>(std::numeric_limits<int>::max()) / 8;
  simd::vmask<W> bad = simd::lanes_below<W>(0, 0);  // none
  simd::vmask<1> bad1 = simd::lanes_below<1>(0, 0);
  if (W > 1 && stride <= max_stride)
    for (; i + W <= n; i += W)
      transform_lanes<W, Homogeneous>(st, src + i * stride, stride, dst + i * sizeof(raster::Xydw),
                                      sdst + i * sizeof(raster::VertexSnap), bad);
  for (; i < n; ++i)
    transform_lanes<1, Homogeneous>(st, src + i * stride, stride, dst + i * sizeof(raster::Xydw),
                                    sdst + i * sizeof(raster::VertexSnap), bad1);
  return !simd::any(bad) && !simd::any(bad1);
}

}  // namespace gfxcore::GFXCORE_ISA

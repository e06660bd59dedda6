// The projection kernel, written once over the lane width W. Included only by
// project_<isa>.cpp.
#pragma once

#include "math/screen_transform.h"
#include "simd/vfloat.h"

#include <cstdint>
#include <limits>

namespace gfxcore::GFXCORE_ISA {

template <int W>
struct ProjectRows {
  simd::vfloat<W> m[4][4];
  explicit ProjectRows(const detail::ScreenTransform& st) {
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m[r][c] = simd::vfloat<W>::broadcast(st.row[r][c]);
  }
  // row . (x, y, z, 1), in a fixed order of operations.
  simd::vfloat<W> dot(int r, simd::vfloat<W> x, simd::vfloat<W> y, simd::vfloat<W> z) const {
    return simd::madd(m[r][0], x, simd::madd(m[r][1], y, simd::madd(m[r][2], z, m[r][3])));
  }
};

template <int W>
inline void project_lanes(const ProjectRows<W>& rows, const std::byte* in, std::size_t in_stride,
                          std::byte* out, std::size_t out_stride) {
  using vf = simd::vfloat<W>;
  vf x, y, z;
  simd::load3(in, in_stride, x, y, z);
  const vf X = rows.dot(0, x, y, z);
  const vf Y = rows.dot(1, x, y, z);
  const vf D = rows.dot(2, x, y, z);
  const vf Wc = rows.dot(3, x, y, z);
  // w <= 0 or NaN: never divided; the lane becomes NaN.
  const auto front = Wc > vf::broadcast(0.0f);
  const vf nan = vf::broadcast(std::numeric_limits<float>::quiet_NaN());
  const vf inv = select(front, vf::broadcast(1.0f) / select(front, Wc, vf::broadcast(1.0f)), nan);
  simd::store3(out, out_stride, X * inv, Y * inv, D * inv);
}

// Runs W-wide blocks, then width 1 for the tail. Both widths round identically.
template <int W>
inline void project_points(const detail::ScreenTransform& st, StridedView<const Point3f> in,
                           StridedView<ScreenPoint> out) {
  const auto* src = reinterpret_cast<const std::byte*>(in.data());
  auto* dst = reinterpret_cast<std::byte*>(out.data());
  const std::size_t is = in.stride_bytes(), os = out.stride_bytes(), n = in.size();
  std::size_t i = 0;
  // Gathers take 32-bit byte offsets: wide blocks need (W - 1) * stride to fit.
  const std::size_t max_stride = static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()) / W;
  if (W > 1 && is <= max_stride && os <= max_stride) {
    const ProjectRows<W> rows(st);
    for (; i + W <= n; i += W) project_lanes<W>(rows, src + i * is, is, dst + i * os, os);
  }
  const ProjectRows<1> rows1(st);
  for (; i < n; ++i) project_lanes<1>(rows1, src + i * is, is, dst + i * os, os);
}

}  // namespace gfxcore::GFXCORE_ISA

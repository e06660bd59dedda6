// The rasterizer's vertex stage, written once over the lane width: object-space points
// (x, y, z) or homogeneous points (x, y, z, w) to homogeneous screen coordinates
// (X, Y, D, W) = rows * p (math/screen_transform.h). Included only by vertex_<isa>.cpp.
#pragma once

#include "math/screen_transform.h"
#include "raster/setup.h"
#include "simd/vfloat.h"

#include <cstddef>
#include <limits>

namespace gfxcore::GFXCORE_ISA {

template <int W, bool Homogeneous>
inline void transform_lanes(const detail::ScreenTransform& st, const std::byte* in, std::size_t stride,
                            std::byte* out) {
  using vf = simd::vfloat<W>;
  vf x, y, z, w = vf::broadcast(1.0f);
  if constexpr (Homogeneous) simd::load4(in, stride, x, y, z, w);
  else simd::load3(in, stride, x, y, z);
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
}

template <int W, bool Homogeneous>
inline void transform_vertices(const detail::ScreenTransform& st, const void* in, std::size_t stride,
                               std::size_t n, raster::Xydw* out) {
  const auto* src = static_cast<const std::byte*>(in);
  auto* dst = reinterpret_cast<std::byte*>(out);
  std::size_t i = 0;
  const std::size_t max_stride = static_cast<std::size_t>(std::numeric_limits<int>::max()) / 8;
  if (W > 1 && stride <= max_stride)
    for (; i + W <= n; i += W) transform_lanes<W, Homogeneous>(st, src + i * stride, stride, dst + i * sizeof(raster::Xydw));
  for (; i < n; ++i) transform_lanes<1, Homogeneous>(st, src + i * stride, stride, dst + i * sizeof(raster::Xydw));
}

}  // namespace gfxcore::GFXCORE_ISA

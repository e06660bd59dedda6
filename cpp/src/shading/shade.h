// The shading pass (Rasterizer::shade), run over rows of the visibility buffer.
#pragma once

#include <gfxcore/raster.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace gfxcore::shading::detail {

// Linear value to 8-bit code: tone map, then the transfer function, rounded to nearest.
struct Encoder {
  static constexpr int kBuckets = 1 << 16;
  explicit Encoder(const ShadeParams& p);
  std::uint8_t operator()(float v) const {
    v = v > 0.0f ? v : 0.0f;
    if (reinhard) v = v / (1.0f + v);
    if (!(v < 1.0f)) return 255;
    const int code = start[std::size_t(v * float(kBuckets))];
    return static_cast<std::uint8_t>(code + (threshold[code] <= v ? 1 : 0));
  }
  float threshold[256];
  bool reinhard;
  std::vector<std::uint8_t> start;
};

struct ShadeJob {
  int width, height;
  const std::int32_t* draw_id;
  const float* attributes;
  std::size_t channels;
  const ShadeParams* params;
  float* hdr;
  std::uint8_t* color;
  const Encoder* encoder;
};

// Shades rows [y0, y1).
void shade_rows(const ShadeJob& job, int y0, int y1);

}  // namespace gfxcore::shading::detail

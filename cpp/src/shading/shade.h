// The shading pass (Rasterizer::shade), run over rows of the visibility buffer.
#pragma once

#include <gfxcore/raster.h>

#include <cstddef>
#include <cstdint>

namespace gfxcore::shading::detail {

struct ShadeJob {
  int width, height;
  const std::int32_t* draw_id;
  const float* attributes;
  std::size_t channels;
  const ShadeParams* params;
  float* hdr;
  std::uint8_t* color;
};

// Shades rows [y0, y1).
void shade_rows(const ShadeJob& job, int y0, int y1);

}  // namespace gfxcore::shading::detail

// Where the tile kernel and the resolve find a tile's visibility buffer (depth, ids and
// barycentrics): the framebuffer itself, or a tile-local copy of the tile.
#pragma once

#include <cstddef>
#include <cstdint>

namespace gfxcore::raster {

// Pixel (x, y), in framebuffer coordinates, is element (y - oy) * stride + (x - ox) of
// each buffer (of barycentrics, the pair at twice that). The framebuffer itself has origin
// (0, 0) and stride = its width; a tile-local copy has the tile's corner as origin.
struct VisibilityView {
  float* depth;
  std::int32_t* triangle_id;
  std::int32_t* draw_id;
  float* barycentrics;  // 2 per pixel
  std::size_t stride;   // elements per row
  int ox, oy;

  std::size_t index(int x, int y) const { return std::size_t(y - oy) * stride + std::size_t(x - ox); }
};

}  // namespace gfxcore::raster

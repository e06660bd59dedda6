// The tile kernels' interface (tile_<isa>.cpp).
#pragma once

#include "raster/setup.h"
#include "raster/visibility.h"

#include <cstddef>
#include <cstdint>

namespace gfxcore::raster {

// One tile of the framebuffer: pixels [x0, x1) x [y0, y1), clipped to the framebuffer,
// whose visibility buffer is `pixels` (the framebuffer's or the tile's local copy).
struct TileJob {
  VisibilityView pixels;
  // Hierarchical depth: the least and greatest stored depth of each 8 x 8 block
  // (conservative bounds, exact after every write to the block).
  float* block_min;
  float* block_max;
  std::size_t block_stride;  // blocks per framebuffer row
  int x0, y0, x1, y1;
  DepthTest test;
  std::int32_t draw;
};

}  // namespace gfxcore::raster

namespace gfxcore {
namespace scalar {
std::uint64_t raster_tile(const raster::TileJob& job, const raster::RasterTriangle* tris, std::size_t count);
}
namespace avx2 {
std::uint64_t raster_tile(const raster::TileJob& job, const raster::RasterTriangle* tris, std::size_t count);
}
}  // namespace gfxcore

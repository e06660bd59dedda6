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
  // (conservative bounds), unless the block is dirty (block_dirty non-zero: small
  // triangles wrote it since), when the kernel recomputes them from the depths before
  // it reads them; tile_dirty (this tile's flag) is set while any of its blocks is.
  float* block_min;
  float* block_max;
  std::uint8_t* block_dirty;
  std::uint8_t* tile_dirty;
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

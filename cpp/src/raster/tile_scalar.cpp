#include "raster/tile.h"
#include "raster/tile_kernel.h"

namespace gfxcore::scalar {

std::uint64_t raster_tile(const raster::TileJob& job, const raster::RasterTriangle* tris, std::size_t count) {
  return raster_tile<1>(job, tris, count);
}

}  // namespace gfxcore::scalar

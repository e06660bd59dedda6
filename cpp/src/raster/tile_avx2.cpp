#include "raster/tile.h"
#include "raster/tile_kernel.h"

namespace gfxcore::avx2 {

std::uint64_t raster_tile(const raster::TileJob& job, const raster::RasterTriangle* tris, std::size_t count) {
  return raster_tile<8>(job, tris, count);
}

}  // namespace gfxcore::avx2

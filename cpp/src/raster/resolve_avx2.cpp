#include "raster/resolve.h"
#include "raster/resolve_kernel.h"

namespace gfxcore::avx2 {

void resolve_tile(const raster::ResolveJob& job) { resolve_tile<8>(job); }

}  // namespace gfxcore::avx2

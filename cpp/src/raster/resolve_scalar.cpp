#include "raster/resolve.h"
#include "raster/resolve_kernel.h"

namespace gfxcore::scalar {

void resolve_tile(const raster::ResolveJob& job) { resolve_tile<1>(job); }

}  // namespace gfxcore::scalar

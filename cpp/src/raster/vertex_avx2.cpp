#include "raster/vertex.h"
#include "raster/vertex_kernel.h"

namespace gfxcore::avx2 {

bool transform_vertices(const detail::ScreenTransform& st, const void* in, std::size_t stride, std::size_t n,
                        bool homogeneous, raster::Xydw* out, raster::VertexSnap* snaps) {
  if (homogeneous) return transform_vertices<8, true>(st, in, stride, n, out, snaps);
  return transform_vertices<8, false>(st, in, stride, n, out, snaps);
}

}  // namespace gfxcore::avx2

#include "raster/setup_kernel.h"

namespace gfxcore::scalar {

void plane_batch(const raster::Xydw* verts, raster::PieceBatch& b) { plane_batch<1>(verts, b); }

void cull_batch(const raster::VertexSnap* snaps, std::size_t vertex_count, const Triangle* tris, std::size_t n,
                const raster::SetupParams& p, raster::CullBatch& out) {
  cull_batch<1>(snaps, vertex_count, tris, n, p, out);
}

}  // namespace gfxcore::scalar

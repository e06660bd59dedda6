#include "raster/setup_kernel.h"

namespace gfxcore::avx2 {

void plane_batch(const raster::Xydw* verts, raster::PieceBatch& b) { plane_batch<4>(verts, b); }

std::size_t cull_pieces(const raster::VertexSnap* snaps, std::size_t vertex_count, const Triangle* tris,
                        std::size_t begin, std::size_t n, const raster::SetupParams& p, std::int32_t id_base,
                        raster::CullBatch& out, raster::PieceBatch& pieces, std::size_t& group_end) {
  return cull_pieces<8>(snaps, vertex_count, tris, begin, n, p, id_base, out, pieces, group_end);
}

}  // namespace gfxcore::avx2

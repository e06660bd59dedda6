// The attribute resolve's interface (resolve_<isa>.cpp): after a draw's tile pass, the
// attributes of the pixels the draw won, interpolated from its vertices with the
// barycentrics the tile kernel stored.
#pragma once

#include "raster/visibility.h"

#include <cstddef>
#include <cstdint>

namespace gfxcore::raster {

struct ResolveJob {
  VisibilityView pixels;  // read only: the ids and barycentrics the tile kernel wrote
  // Output: channels per pixel, pixel (x, y) at (y - out_y) * stride + (x - out_x): the
  // framebuffer's buffer (out_x = out_y = 0) or a tile's copy.
  float* attributes;
  std::size_t stride;  // pixels per row
  int out_x, out_y;
  std::size_t channels;
  // The draw's indices (3 per triangle, triangle_stride int32 apart) and per-vertex
  // attributes (vertex_stride floats apart). Both are addressed with int32 element
  // offsets: the caller checks that they fit (resolve_fits).
  const std::int32_t* triangles;
  std::size_t triangle_stride;
  const float* vertex_attributes;
  std::size_t vertex_stride;
  int x0, y0, x1, y1;
  std::int32_t draw;
  bool zero_others;  // write zeros to the tile's other pixels (its buffer is stale)
};

// Whether the kernels' int32 offsets reach every index and attribute of the draw.
inline bool resolve_fits(std::size_t triangles, std::size_t triangle_stride, std::size_t vertices, std::size_t vertex_stride) {
  constexpr std::size_t kLimit = std::size_t(1) << 31;
  return triangles * triangle_stride < kLimit && vertices * vertex_stride < kLimit;
}

}  // namespace gfxcore::raster

namespace gfxcore {
namespace scalar {
void resolve_tile(const raster::ResolveJob& job);
}
namespace avx2 {
void resolve_tile(const raster::ResolveJob& job);
}
}  // namespace gfxcore

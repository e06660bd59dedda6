// The vertex-stage kernels' interface (vertex_<isa>.cpp). They return whether every input
// coordinate was finite.
#pragma once

#include "math/screen_transform.h"
#include "raster/setup.h"

namespace gfxcore {
namespace scalar {
bool transform_vertices(const detail::ScreenTransform& st, const void* in, std::size_t stride, std::size_t n,
                        bool homogeneous, raster::Xydw* out, raster::VertexSnap* snaps);
}
namespace avx2 {
bool transform_vertices(const detail::ScreenTransform& st, const void* in, std::size_t stride, std::size_t n,
                        bool homogeneous, raster::Xydw* out, raster::VertexSnap* snaps);
}
}  // namespace gfxcore

// The shading pass (Rasterizer::shade): per-ISA span kernels (shade_<isa>.cpp, written once
// in shade_kernel.h) and what they read, prepared once per call (shade.cpp).
#pragma once

#include <gfxcore/raster.h>
#include <gfxcore/shading.h>
#include <gfxcore/texture.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace gfxcore::shading::detail {

// A texture as the shading kernels sample it: per level its size and the offset of its
// texels (in floats) from level 0's, which the kernels add to 32-bit lane offsets.
struct TextureLevels {
  static constexpr int kMaxLevels = 16;  // 32768 = 2^15 texels: 16 levels
  const float* texels = nullptr;
  int channels = 0, count = 0;
  Wrap wrap_u = Wrap::repeat, wrap_v = Wrap::repeat;
  float width0 = 0, height0 = 0;
  bool pow2_u = true, pow2_v = true;  // every level's width (height) a power of two
  std::int32_t width[kMaxLevels] = {}, height[kMaxLevels] = {}, offset[kMaxLevels] = {};
};

// The material's textures (ShadeParams::textures through its TextureRefs); throws
// std::invalid_argument for a texture whose pyramid has 2^31 floats or more (8 GiB; the
// kernels' offsets are 32-bit).
struct ShadeTextures {
  explicit ShadeTextures(const ShadeParams& p);
  TextureLevels base_color, metal_rough;
  bool has_base_color = false, has_metal_rough = false;
};

// The texture a TextureRef of the shading pass names, null for none (check_shade_params
// has checked the index against ShadeParams::texture_count).
inline const Texture* shade_texture(const ShadeParams& p, const TextureRef& r) {
  return r.valid() ? p.textures[r.texture] : nullptr;
}

// Where a pixel's input lies in one of the shading pass's input planes: element
// (y - y0) * stride + (x - x0), per channel block.
struct PixelPlane {
  std::size_t stride;  // pixels per row
  int x0, y0;          // the plane's first pixel
  std::size_t index(int x, int y) const { return std::size_t(y - y0) * stride + std::size_t(x - x0); }
};

// Readable floats after the last pixel of every attribute plane a ShadeJob names: the
// kernels load a pixel's normal and position as 4 floats each (simd::load3_padded).
inline constexpr std::size_t kAttributePad = 1;

// A rectangle of pixels to shade: their draw ids and attributes (each in its own plane:
// the framebuffer's, or a tile's copy, followed by kAttributePad floats), written to the
// framebuffer's hdr and color.
struct ShadeJob {
  int width, height;  // the framebuffer, which hdr and color cover
  const std::int32_t* draw_id;
  PixelPlane ids;
  const float* attributes;
  PixelPlane attrs;
  std::size_t channels;
  // Quad partners (texture derivatives) are looked up inside the aligned square of
  // `tile` x `tile` pixels that holds the pixel (a multiple of the lane width).
  int tile;
  // -1: every pixel is shaded (Rasterizer::shade). Otherwise one draw's own pass: the
  // pixels of draw `only` are lit, those no draw covered get the background, and the
  // others keep their hdr and color.
  std::int32_t only;
  const ShadeParams* params;
  float* hdr;
  std::uint8_t* color;
  const Encoder* encoder;
  const ShadeTextures* textures;
};

// Shades pixels [x0, x1) x [y0, y1) with the active ISA's kernel.
void shade_rect(const ShadeJob& job, int x0, int y0, int x1, int y1);

}  // namespace gfxcore::shading::detail

namespace gfxcore {
namespace scalar {
void shade_rect(const shading::detail::ShadeJob& job, int x0, int y0, int x1, int y1);
}
namespace avx2 {
void shade_rect(const shading::detail::ShadeJob& job, int x0, int y0, int x1, int y1);
}
namespace avx512 {
void shade_rect(const shading::detail::ShadeJob& job, int x0, int y0, int x1, int y1);
}
}  // namespace gfxcore

// gfxcore/texture.h: textures with a mip pyramid, and their filtered sampling.
//
// Conventions:
// - Texel (i, j) of a W x H level covers [i, i + 1) x [j, j + 1) in texel units; texture
//   coordinates (u, v) in [0, 1] map to texel units (u W, v H), so texel centers sit at
//   ((i + 0.5) / W, (j + 0.5) / H). Row 0 is the first row of the image (v = 0 at the top
//   of the image as stored; glTF's convention).
// - Texels are linear-light float32 with 1 to 4 channels. 8-bit images marked sRGB are
//   decoded to linear when the texture is made, before any filtering.
// - Mip pyramid: level k + 1 is level k box-filtered by 2 in each direction, with sizes
//   max(1, floor(size / 2)). For an odd size the last texel of level k + 1 averages the
//   last three texels of level k in that direction (each with weight 1/3), so every texel
//   contributes and the pyramid ends at 1 x 1. Total storage is about 4/3 of level 0.
// - Level of detail: with the screen-space derivatives of (u, v), the footprint lengths in
//   texels are |(W du/dx, H dv/dx)| and |(W du/dy, H dv/dy)|; rho is the longer and
//   lambda = log2(rho) (the seed's formula). Trilinear filtering blends the bilinear
//   samples of levels floor(lambda) and floor(lambda) + 1 by the fraction of lambda.
//   Anisotropic filtering takes N = min(ceil(long / short), max_anisotropy) trilinear
//   samples spread along the long axis of the footprint, at the level of long / N.
// - Wrap modes: repeat, clamp (to the edge texel), mirror (mirrored repeat), chosen per
//   axis (u: columns, v: rows; glTF's wrapS / wrapT). The one-mode constructors use it for
//   both axes.
// Thread safety: a Texture is immutable after construction; sampling is safe from any
// number of threads.
#pragma once

#include <gfxcore/export.h>
#include <gfxcore/view.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace gfxcore {

enum class Wrap { repeat, clamp, mirror };
enum class Filter { nearest, bilinear, trilinear, anisotropic };

struct Vec2f {
  float x, y;
};

class GFXCORE_API Texture {
 public:
  // From linear float texels, row-major (height, width, channels), 1 <= channels <= 4.
  Texture(const float* texels, int width, int height, int channels, Wrap wrap = Wrap::repeat, bool mipmaps = true);
  // The same with a wrap mode per axis: wrap_u along a row (x), wrap_v along a column (y).
  Texture(const float* texels, int width, int height, int channels, Wrap wrap_u, Wrap wrap_v, bool mipmaps = true);
  // From 8-bit texels; `srgb` decodes them with the sRGB transfer function (except a
  // fourth, alpha channel, which is always linear), otherwise they are value / 255.
  static Texture from_u8(const std::uint8_t* texels, int width, int height, int channels, bool srgb,
                         Wrap wrap = Wrap::repeat, bool mipmaps = true);
  static Texture from_u8(const std::uint8_t* texels, int width, int height, int channels, bool srgb, Wrap wrap_u,
                         Wrap wrap_v, bool mipmaps = true);

  int width() const;
  int height() const;
  int channels() const;
  Wrap wrap() const;  // = wrap_u() (the mode of both axes unless they differ)
  Wrap wrap_u() const;
  Wrap wrap_v() const;
  int levels() const;
  int level_width(int level) const;
  int level_height(int level) const;
  // Row-major (level_height, level_width, channels) linear texels; valid for the texture's life.
  const float* level_data(int level) const;

  // lambda = log2(rho) for one footprint (may be negative: magnification).
  float mip_level(Vec2f duv_dx, Vec2f duv_dy) const;

  // Samples count points: out[i * channels + c]. duv_dx / duv_dy may be empty for
  // nearest and bilinear (level 0); each view holds `count` elements or one. Multithreaded
  // over large batches (oneTBB).
  void sample(std::size_t count, StridedView<const Vec2f> uv, StridedView<const Vec2f> duv_dx,
              StridedView<const Vec2f> duv_dy, Filter filter, int max_anisotropy, float* out) const;

 private:
  struct Level {
    int width, height;
    std::size_t offset;  // in floats, into m_texels
    const float* data;   // = m_texels->data() + offset, set when the pyramid is complete
  };
  Texture() = default;
  // Lays out the levels (level 0 only without mipmaps) and allocates their storage once;
  // returns level 0's texels for the caller to fill before build().
  float* allocate(int width, int height, int channels, Wrap wrap_u, Wrap wrap_v, bool mipmaps);
  // Box-filters levels 1.. from level 0 in place and sets the level pointers.
  void build();
  friend struct TextureSampler;
  // Floats of padding after the pyramid: the shading kernels load a texel's channels as
  // 4 floats from any channel (simd::gather3_padded in cpp/src/simd/gather.h).
  static constexpr std::size_t kTexelPad = 4;
  int m_channels = 0;
  Wrap m_wrap_u = Wrap::repeat, m_wrap_v = Wrap::repeat;
  std::vector<Level> m_levels;
  std::shared_ptr<std::vector<float>> m_texels;
};

}  // namespace gfxcore

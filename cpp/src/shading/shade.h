// The shading pass (Rasterizer::shade): per-ISA span kernels (shade_<isa>.cpp, written once
// in shade_kernel.h) and the scalar helpers they call (shade.cpp).
#pragma once

#include <gfxcore/raster.h>
#include <gfxcore/texture.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace gfxcore::shading::detail {

// Linear value to 8-bit code: tone map, then the transfer function, rounded to nearest.
class Encoder {
 public:
  explicit Encoder(const ShadeParams& p);
  // color[4 i + c] for the n pixels of hdr (3 floats each), alpha 255.
  void encode(const float* hdr, int n, std::uint8_t* color) const;
  std::uint8_t operator()(float v) const;

 private:
  static constexpr int kBuckets = 1 << 16;
  float m_threshold[256];
  bool m_reinhard;
  std::vector<std::uint8_t> m_start;
};

struct ShadeJob {
  int width, height;
  const std::int32_t* draw_id;
  const float* attributes;
  std::size_t channels;
  const ShadeParams* params;
  float* hdr;
  std::uint8_t* color;
  const Encoder* encoder;
};

// The material inputs of pixel (x, y) after its textures: base color and the roughness
// and metalness factors (textures sampled trilinearly with 2 x 2 quad derivatives).
void textured_material(const ShadeJob& j, int x, int y, float base[3], float& roughness, float& metalness);

// Shades rows [y0, y1) with the active ISA's kernel.
void shade_rows(const ShadeJob& job, int y0, int y1);

}  // namespace gfxcore::shading::detail

namespace gfxcore {
namespace scalar {
void shade_rows(const shading::detail::ShadeJob& job, int y0, int y1);
}
namespace avx2 {
void shade_rows(const shading::detail::ShadeJob& job, int y0, int y1);
}
}  // namespace gfxcore

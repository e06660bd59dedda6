// The shading pass's tables (8-bit encoding, texture levels) and ISA dispatch. The
// per-pixel shading itself, texture fetches included, is shade_kernel.h.
#include "shading/shade.h"

#include <gfxcore/cpu.h>
#include <gfxcore/shading.h>

#include "build_config.h"

#include <xmmintrin.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace gfxcore::shading::detail {

namespace {

TextureLevels levels_of(const Texture& t, const char* what) {
  TextureLevels l;
  l.texels = t.level_data(0);
  l.channels = t.channels();
  l.count = t.levels();
  l.wrap_u = t.wrap_u();
  l.wrap_v = t.wrap_v();
  l.width0 = float(t.width());
  l.height0 = float(t.height());
  for (int k = 0; k < l.count; ++k) {
    const std::size_t end = std::size_t(t.level_data(k) - l.texels) +
                            std::size_t(t.level_width(k)) * std::size_t(t.level_height(k)) * std::size_t(l.channels);
    if (end >= (std::size_t(1) << 31))
      throw std::invalid_argument(std::string("shade: ") + what + " has " + std::to_string(end) +
                                  " floats in its pyramid; the shading pass samples textures of fewer than 2^31");
    l.width[k] = t.level_width(k);
    l.height[k] = t.level_height(k);
    l.pow2_u = l.pow2_u && (l.width[k] & (l.width[k] - 1)) == 0;
    l.pow2_v = l.pow2_v && (l.height[k] & (l.height[k] - 1)) == 0;
    l.offset[k] = std::int32_t(t.level_data(k) - l.texels);
  }
  return l;
}

}  // namespace

ShadeTextures::ShadeTextures(const ShadeParams& p) {
  if (const Texture* t = shade_texture(p, p.material.base_color_texture)) {
    base_color = levels_of(*t, "base_color_texture");
    has_base_color = true;
  }
  if (const Texture* t = shade_texture(p, p.material.metallic_roughness_texture)) {
    metal_rough = levels_of(*t, "metallic_roughness_texture");
    has_metal_rough = true;
  }
}

void shade_rect(const ShadeJob& job, int x0, int y0, int x1, int y1) {
  // Every W-lane span (W up to 32) lies in one tile (its lane 0's): rectangles start on a
  // tile column.
  assert(job.tile % 32 == 0 && x0 % job.tile == 0);
#if GFXCORE_HAVE_AVX2
  if (active_isa() >= Isa::avx2) {
#if GFXCORE_HAVE_AVX512
    if (active_isa() >= Isa::avx512) avx512::shade_rect(job, x0, y0, x1, y1);
    else
#endif
      avx2::shade_rect(job, x0, y0, x1, y1);
    _mm_sfence();  // the kernel's streaming stores are visible before the caller's join
    return;
  }
#endif
  scalar::shade_rect(job, x0, y0, x1, y1);
}

}  // namespace gfxcore::shading::detail

// The shading pass's scalar helpers (texture fetches, 8-bit encoding) and ISA dispatch.
// The per-pixel shading itself is shade_kernel.h.
#include "shading/shade.h"

#include <gfxcore/cpu.h>
#include <gfxcore/shading.h>

#include "build_config.h"

#include <cmath>
#include <limits>

namespace gfxcore::shading::detail {

// 8-bit encoding without a pow per value: code k is the number of thresholds t_j <= v,
// where t_j is the linear value whose encoded value is (j + 0.5) / 255 (decoded midpoints),
// which is rounding the encoded value to the nearest code. A table over 65536 buckets of
// [0, 1] gives the code at each bucket's start; the closest thresholds are 4.9e-5 apart
// (gamma 2.2 near 0) and a bucket is 1.5e-5 wide, so at most one threshold falls inside a
// bucket and a single comparison finishes the rounding.
Encoder::Encoder(const ShadeParams& p) : m_reinhard(p.tone_map == ToneMap::reinhard), m_start(kBuckets) {
  for (int j = 0; j < 255; ++j) {
    const double e = (j + 0.5) / 255.0;
    m_threshold[j] = float(p.transfer == Transfer::srgb ? srgb_decode(float(e)) : std::pow(e, 2.2));
  }
  m_threshold[255] = std::numeric_limits<float>::infinity();
  int code = 0;
  for (int b = 0; b < kBuckets; ++b) {
    const float lo = float(b) / kBuckets;
    while (code < 255 && m_threshold[code] <= lo) ++code;
    m_start[std::size_t(b)] = static_cast<std::uint8_t>(code);
  }
}

std::uint8_t Encoder::operator()(float v) const {
  v = v > 0.0f ? v : 0.0f;
  if (m_reinhard) v = v / (1.0f + v);
  if (!(v < 1.0f)) return 255;
  const int code = m_start[std::size_t(v * float(kBuckets))];
  return static_cast<std::uint8_t>(code + (m_threshold[code] <= v ? 1 : 0));
}

void Encoder::encode(const float* hdr, int n, std::uint8_t* color) const {
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) color[4 * i + c] = (*this)(hdr[3 * i + c]);
    color[4 * i + 3] = 255;
  }
}

namespace {

// The uv derivatives of pixel (x, y) from its 2 x 2 quad: the difference to the
// horizontal (vertical) neighbour in the quad, or to the one on the other side when that
// neighbour was not drawn by the same draw; 0 when neither was.
Vec2f quad_delta(const ShadeJob& j, int x, int y, int dx, int dy, int uvc) {
  auto uv = [&](int px, int py) {
    const float* a = j.attributes + (std::size_t(py) * j.width + px) * j.channels + uvc;
    return Vec2f{a[0], a[1]};
  };
  const std::int32_t d = j.draw_id[std::size_t(y) * j.width + x];
  auto same = [&](int px, int py) {
    return px >= 0 && py >= 0 && px < j.width && py < j.height && j.draw_id[std::size_t(py) * j.width + px] == d;
  };
  // The quad partner: +1 for even coordinates, -1 for odd.
  const int sx = dx ? ((x & 1) ? -1 : 1) : 0, sy = dy ? ((y & 1) ? -1 : 1) : 0;
  const Vec2f c = uv(x, y);
  for (int k : {1, -1}) {
    const int px = x + k * sx, py = y + k * sy;
    if (!same(px, py)) continue;
    const Vec2f n = uv(px, py);
    const float s = float(k * (sx + sy));  // +1 when the partner is to the right / below
    return {(n.x - c.x) * s, (n.y - c.y) * s};
  }
  return {0.0f, 0.0f};
}

}  // namespace

void textured_material(const ShadeJob& j, int x, int y, float base[3], float& roughness, float& metalness) {
  const ShadeParams& p = *j.params;
  const Material& m = p.material;
  base[0] = m.base_color.x;
  base[1] = m.base_color.y;
  base[2] = m.base_color.z;
  roughness = m.roughness;
  metalness = m.metalness;
  const float* a = j.attributes + (std::size_t(y) * j.width + x) * j.channels + p.uv_channel;
  const Vec2f uv{a[0], a[1]};
  const Vec2f ddx = quad_delta(j, x, y, 1, 0, p.uv_channel), ddy = quad_delta(j, x, y, 0, 1, p.uv_channel);
  float t[4];
  if (m.base_color_texture) {
    m.base_color_texture->sample(1, {&uv, 1}, {&ddx, 1}, {&ddy, 1}, Filter::trilinear, 1, t);
    const int c = m.base_color_texture->channels();
    for (int k = 0; k < 3; ++k) base[k] *= t[c >= 3 ? k : 0];
  }
  if (m.metal_rough_texture) {
    m.metal_rough_texture->sample(1, {&uv, 1}, {&ddx, 1}, {&ddy, 1}, Filter::trilinear, 1, t);
    if (m.metal_rough_texture->channels() >= 3) {
      roughness *= t[1];
      metalness *= t[2];
    }
  }
}

void shade_rows(const ShadeJob& job, int y0, int y1) {
#if GFXCORE_HAVE_AVX2
  if (active_isa() == Isa::avx2) return avx2::shade_rows(job, y0, y1);
#endif
  scalar::shade_rows(job, y0, y1);
}

}  // namespace gfxcore::shading::detail

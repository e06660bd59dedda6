// The shading pass: per covered pixel, the seed's shader on the interpolated attributes.
// Compiled as scalar ISA code (GFXCORE_ISA=scalar): it evaluates the BRDF terms of
// brdf_kernel.h at width 1, the same single source as the batched kernels.
#include "shading/shade.h"

#include <gfxcore/shading.h>
#include <gfxcore/texture.h>

#include "shading/brdf_kernel.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace gfxcore::shading::detail {
namespace {

using B = GFXCORE_ISA::Brdf<1>;
using vf = GFXCORE_ISA::simd::vfloat<1>;

struct V3 {
  float x, y, z;
};
V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
float dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V3 normalize(V3 a) {
  const float l = std::sqrt(dot(a, a));
  return l > 0.0f ? V3{a.x / l, a.y / l, a.z / l} : V3{0, 0, 0};
}

float term_d(float ndh, float r) { return B::distribution(vf{ndh}, vf{r}).v; }
float term_g(float ndv, float ndl, float r) { return B::masking(vf{ndv}, vf{ndl}, vf{r}).v; }
float term_f(float vdh, float f0) { return B::fresnel(vf{vdh}, vf{f0}).v; }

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

// 8-bit encoding without a pow per value: code k is the number of thresholds t_j <= v,
// where t_j is the linear value whose encoded value is (j + 0.5) / 255 (decoded midpoints),
// which is rounding the encoded value to the nearest code. A table over 65536 buckets of
// [0, 1] gives the code at each bucket's start; the closest thresholds are 4.9e-5 apart
// (gamma 2.2 near 0) and a bucket is 1.5e-5 wide, so at most one threshold falls inside a
// bucket and a single branchless comparison finishes the rounding.
Encoder::Encoder(const ShadeParams& p) : reinhard(p.tone_map == ToneMap::reinhard), start(kBuckets) {
  for (int j = 0; j < 255; ++j) {
    const double e = (j + 0.5) / 255.0;
    threshold[j] = float(p.transfer == Transfer::srgb ? srgb_decode(float(e)) : std::pow(e, 2.2));
  }
  threshold[255] = std::numeric_limits<float>::infinity();
  int code = 0;
  for (int b = 0; b < kBuckets; ++b) {
    const float lo = float(b) / kBuckets;
    while (code < 255 && threshold[code] <= lo) ++code;
    start[std::size_t(b)] = static_cast<std::uint8_t>(code);
  }
}

namespace {

}  // namespace

void shade_rows(const ShadeJob& j, int y0, int y1) {
  const ShadeParams& p = *j.params;
  const Encoder& encode = *j.encoder;
  const float bg_hdr[3] = {p.background.x * std::exp2(p.exposure), p.background.y * std::exp2(p.exposure),
                           p.background.z * std::exp2(p.exposure)};
  const std::uint8_t bg_color[4] = {encode(bg_hdr[0]), encode(bg_hdr[1]), encode(bg_hdr[2]), 0};
  const Material& m = p.material;
  const float scale = std::exp2(p.exposure);
  const V3 eye{p.eye.x, p.eye.y, p.eye.z};
  for (int y = y0; y < y1; ++y)
    for (int x = 0; x < j.width; ++x) {
      const std::size_t i = std::size_t(y) * j.width + x;
      if (j.draw_id[i] < 0) {
        for (int k = 0; k < 3; ++k) j.hdr[3 * i + k] = bg_hdr[k];
        for (int k = 0; k < 4; ++k) j.color[4 * i + k] = bg_color[k];
        continue;
      }
      float rgb[3];
      {
        const float* a = j.attributes + i * j.channels;
        const V3 n = normalize({a[p.normal_channel], a[p.normal_channel + 1], a[p.normal_channel + 2]});
        const V3 pos{a[p.position_channel], a[p.position_channel + 1], a[p.position_channel + 2]};
        const V3 v = normalize(eye - pos);
        float base[3] = {m.base_color.x, m.base_color.y, m.base_color.z};
        float rough = m.roughness, metal = m.metalness;
        if (m.base_color_texture || m.metal_rough_texture) {
          const Vec2f uv{a[p.uv_channel], a[p.uv_channel + 1]};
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
              rough *= t[1];
              metal *= t[2];
            }
          }
        }
        const float ambient[3] = {p.ambient.x, p.ambient.y, p.ambient.z};
        for (int k = 0; k < 3; ++k) rgb[k] = ambient[k] * base[k];
        // The seed's shader: n.v clamped to 1e-4, the specular denominator to 1e-4.
        const float ndv = std::fmax(dot(n, v), 1e-4f);
        for (std::size_t li = 0; li < p.light_count; ++li) {
          const Light& L = p.lights[li];
          const V3 lv{L.vector.x, L.vector.y, L.vector.z};
          const V3 l = L.type == Light::Type::point ? normalize(lv - pos) : normalize({-lv.x, -lv.y, -lv.z});
          const float ndl = std::fmax(dot(n, l), 0.0f);
          if (!(ndl > 0.0f)) continue;
          const float radiance[3] = {L.color.x, L.color.y, L.color.z};
          if (m.model == Material::Model::lambert) {
            for (int k = 0; k < 3; ++k) rgb[k] += base[k] / kPi * radiance[k] * ndl;
            continue;
          }
          const V3 h = normalize({l.x + v.x, l.y + v.y, l.z + v.z});
          const float ndh = std::fmax(dot(n, h), 0.0f), vdh = std::fmax(dot(v, h), 0.0f);
          const float D = term_d(ndh, rough), G = term_g(ndv, ndl, rough);
          const float denom = std::fmax(4.0f * ndv * ndl, 1e-4f);
          for (int k = 0; k < 3; ++k) {
            const float f0 = 0.04f + metal * (base[k] - 0.04f);
            const float F = term_f(vdh, f0);
            const float spec = D * G * F / denom;
            const float diffuse = (1.0f - F) * (1.0f - metal) * base[k] / kPi;
            rgb[k] += (diffuse + spec) * radiance[k] * ndl;
          }
        }
      }
      float* hdr = j.hdr + 3 * i;
      std::uint8_t* col = j.color + 4 * i;
      for (int k = 0; k < 3; ++k) {
        hdr[k] = rgb[k] * scale;
        col[k] = encode(hdr[k]);
      }
      col[3] = 255;
    }
}

}  // namespace gfxcore::shading::detail

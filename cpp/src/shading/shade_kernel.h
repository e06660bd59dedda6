// The shading pass over W pixels of a row at a time (W = 1 or 8), written once. Per
// covered pixel: the seed's shader (n.v clamped to 1e-4, the specular denominator to
// 1e-4) or Lambert, summed over the lights, plus ambient times the base color. Textures are
// fetched per pixel by scalar helpers; everything else is lanes. Included only by
// shade_<isa>.cpp.
#pragma once

#include "shading/brdf_kernel.h"
#include "shading/shade.h"

#include <cmath>
#include <cstring>

namespace gfxcore::GFXCORE_ISA {

template <int W>
struct ShadeSpan {
  using vf = simd::vfloat<W>;
  using vi = simd::vint<W>;
  using vm = simd::vmask<W>;
  using B = Brdf<W>;

  static vf dot(const vf a[3], const vf b[3]) { return simd::madd(a[0], b[0], simd::madd(a[1], b[1], a[2] * b[2])); }
  static void normalize(vf a[3]) {
    const vf zero = vf::broadcast(0.0f), len2 = dot(a, a);
    const vm ok = len2 > zero;
    const vf inv = simd::select(ok, vf::broadcast(1.0f) / simd::sqrt(simd::select(ok, len2, vf::broadcast(1.0f))), zero);
    for (int k = 0; k < 3; ++k) a[k] = a[k] * inv;
  }

  // Pixels [x, x + W) of row y.
  static void run(const shading::detail::ShadeJob& j, int x, int y) {
    const ShadeParams& p = *j.params;
    const Material& m = p.material;
    const std::size_t i0 = std::size_t(y) * j.width + std::size_t(x);
    const vm covered = simd::nonnegative(vi::load(j.draw_id + i0));
    const vf bg[3] = {vf::broadcast(p.background.x), vf::broadcast(p.background.y), vf::broadcast(p.background.z)};
    const float scale = std::exp2(p.exposure);
    vf rgb[3] = {bg[0], bg[1], bg[2]};
    if (simd::any(covered)) {
      const std::size_t stride = j.channels * sizeof(float);
      const auto* a = reinterpret_cast<const std::byte*>(j.attributes + i0 * j.channels);
      vf n[3], pos[3];
      simd::load3(a + std::size_t(p.normal_channel) * sizeof(float), stride, n[0], n[1], n[2]);
      simd::load3(a + std::size_t(p.position_channel) * sizeof(float), stride, pos[0], pos[1], pos[2]);
      normalize(n);
      vf v[3] = {vf::broadcast(p.eye.x) - pos[0], vf::broadcast(p.eye.y) - pos[1], vf::broadcast(p.eye.z) - pos[2]};
      normalize(v);
      vf base[3] = {vf::broadcast(m.base_color.x), vf::broadcast(m.base_color.y), vf::broadcast(m.base_color.z)};
      vf rough = vf::broadcast(m.roughness), metal = vf::broadcast(m.metalness);
      if (m.base_color_texture || m.metal_rough_texture) {
        float b[3][W], r[W], mt[W];
        for (int k = 0; k < W; ++k) {
          float bk[3] = {0, 0, 0}, rk = 0, mk = 0;
          if (j.draw_id[i0 + k] >= 0) shading::detail::textured_material(j, x + k, y, bk, rk, mk);
          b[0][k] = bk[0];
          b[1][k] = bk[1];
          b[2][k] = bk[2];
          r[k] = rk;
          mt[k] = mk;
        }
        for (int c = 0; c < 3; ++c) base[c] = vf::load(b[c]);
        rough = vf::load(r);
        metal = vf::load(mt);
      }
      const float ambient[3] = {p.ambient.x, p.ambient.y, p.ambient.z};
      for (int c = 0; c < 3; ++c) rgb[c] = vf::broadcast(ambient[c]) * base[c];
      const vf zero = vf::broadcast(0.0f), one = vf::broadcast(1.0f), pi = vf::broadcast(shading::kPi);
      const vf ndv = simd::max(dot(n, v), vf::broadcast(1e-4f));
      for (std::size_t li = 0; li < p.light_count; ++li) {
        const Light& L = p.lights[li];
        vf l[3];
        if (L.type == Light::Type::point) {
          l[0] = vf::broadcast(L.vector.x) - pos[0];
          l[1] = vf::broadcast(L.vector.y) - pos[1];
          l[2] = vf::broadcast(L.vector.z) - pos[2];
        } else {
          l[0] = zero - vf::broadcast(L.vector.x);
          l[1] = zero - vf::broadcast(L.vector.y);
          l[2] = zero - vf::broadcast(L.vector.z);
        }
        normalize(l);
        const vf ndl = simd::max(dot(n, l), zero);
        const vf radiance[3] = {vf::broadcast(L.color.x), vf::broadcast(L.color.y), vf::broadcast(L.color.z)};
        if (m.model == Material::Model::lambert) {
          for (int c = 0; c < 3; ++c) rgb[c] = rgb[c] + base[c] / pi * radiance[c] * ndl;
          continue;
        }
        vf h[3] = {l[0] + v[0], l[1] + v[1], l[2] + v[2]};
        normalize(h);
        const vf ndh = simd::max(dot(n, h), zero), vdh = simd::max(dot(v, h), zero);
        const vf D = B::distribution(ndh, rough), G = B::masking(ndv, ndl, rough);
        const vf denom = simd::max(vf::broadcast(4.0f) * ndv * ndl, vf::broadcast(1e-4f));
        for (int c = 0; c < 3; ++c) {
          const vf f0 = simd::madd(metal, base[c] - vf::broadcast(0.04f), vf::broadcast(0.04f));
          const vf F = B::fresnel(vdh, f0);
          const vf spec = D * G * F / denom;
          const vf diffuse = (one - F) * (one - metal) * base[c] / pi;
          rgb[c] = rgb[c] + (diffuse + spec) * radiance[c] * ndl;
        }
      }
      for (int c = 0; c < 3; ++c) rgb[c] = simd::select(covered, rgb[c], bg[c]);
    }
    const vf s = vf::broadcast(scale);
    float* hdr = j.hdr + 3 * i0;
    simd::store3(reinterpret_cast<std::byte*>(hdr), 3 * sizeof(float), rgb[0] * s, rgb[1] * s, rgb[2] * s);
    j.encoder->encode(hdr, W, j.color + 4 * i0);
    for (int k = 0; k < W; ++k)
      if (j.draw_id[i0 + k] < 0) j.color[4 * (i0 + k) + 3] = 0;
  }
};

template <int W>
inline void shade_rows(const shading::detail::ShadeJob& j, int y0, int y1) {
  for (int y = y0; y < y1; ++y) {
    int x = 0;
    for (; x + W <= j.width; x += W) ShadeSpan<W>::run(j, x, y);
    for (; x < j.width; ++x) ShadeSpan<1>::run(j, x, y);
  }
}

}  // namespace gfxcore::GFXCORE_ISA

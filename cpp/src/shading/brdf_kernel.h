// The Cook-Torrance and metal-rough BRDFs over arrays, written once over the lane width.
// Included only by brdf_<isa>.cpp. Term by term as in gfxcore/shading.h.
#pragma once

#include "shading/brdf.h"
#include "simd/vfloat.h"

#include <limits>

namespace gfxcore::GFXCORE_ISA {

template <int W>
struct Brdf {
  using vf = simd::vfloat<W>;
  using vm = simd::vmask<W>;

  static vf dot(vf ax, vf ay, vf az, vf bx, vf by, vf bz) { return simd::madd(ax, bx, simd::madd(ay, by, az * bz)); }

  // Cosines of the half vector h = normalize(l + v) and of l and v with n, clamped at 0.
  struct Cosines {
    vf ndh, ndv, ndl, vdh;
    vm lit;  // l and v above the horizon
  };
  static Cosines cosines(const vf n[3], const vf l[3], const vf v[3]) {
    const vf zero = vf::broadcast(0.0f);
    vf h[3] = {l[0] + v[0], l[1] + v[1], l[2] + v[2]};
    const vf len2 = dot(h[0], h[1], h[2], h[0], h[1], h[2]);
    const vf inv = simd::select(len2 > zero, vf::broadcast(1.0f) / simd::sqrt(simd::select(len2 > zero, len2, vf::broadcast(1.0f))), zero);
    for (vf& c : h) c = c * inv;
    Cosines c;
    c.ndv = dot(n[0], n[1], n[2], v[0], v[1], v[2]);
    c.ndl = dot(n[0], n[1], n[2], l[0], l[1], l[2]);
    c.lit = (c.ndv > zero) & (c.ndl > zero);
    c.ndv = simd::max(c.ndv, zero);
    c.ndl = simd::max(c.ndl, zero);
    c.ndh = simd::max(dot(n[0], n[1], n[2], h[0], h[1], h[2]), zero);
    c.vdh = simd::max(dot(v[0], v[1], v[2], h[0], h[1], h[2]), zero);
    return c;
  }

  // GGX distribution with alpha = roughness^2 (alpha at least kMinAlpha).
  static vf distribution(vf ndh, vf roughness) {
    const vf a = simd::max(roughness * roughness, vf::broadcast(shading::detail::kMinAlpha));
    const vf a2 = a * a;
    const vf d = simd::madd(ndh * ndh, a2 - vf::broadcast(1.0f), vf::broadcast(1.0f));
    return a2 / (vf::broadcast(shading::kPi) * d * d);
  }
  // Smith with Schlick-GGX, k = (roughness + 1)^2 / 8.
  static vf masking(vf ndv, vf ndl, vf roughness) {
    const vf r1 = roughness + vf::broadcast(1.0f);
    const vf k = r1 * r1 * vf::broadcast(0.125f), one_k = vf::broadcast(1.0f) - k;
    const vf gv = ndv / simd::madd(ndv, one_k, k), gl = ndl / simd::madd(ndl, one_k, k);
    return gv * gl;
  }
  // The roughness's terms of distribution_masking_over_half (alpha = roughness^2, at
  // least kMinAlpha; k = (roughness + 1)^2 / 8).
  struct Roughness {
    vf a2, a2_minus_1, k, one_minus_k;
  };
  static Roughness roughness_terms(vf roughness) {
    const vf one = vf::broadcast(1.0f);
    const vf a = simd::max(roughness * roughness, vf::broadcast(shading::detail::kMinAlpha));
    const vf a2 = a * a, r1 = roughness + one, k = r1 * r1 * vf::broadcast(0.125f);
    return {a2, a2 - one, k, one - k};
  }
  // D G / max(4 n.v n.l, 1e-4) (the seed shader's specular term without F) with one
  // division, from the unnormalized half vector l + v of unit l and v: nh =
  // max(n . (l + v), 0) and hh = |l + v|^2, so that n.h^2 = nh^2 / hh and D = a2 / (pi d^2)
  // with d hh = nh^2 (a2 - 1) + hh, which needs no square root or division of its own;
  // with G = (n.v / g_v) (n.l / g_l) as above, the value is
  // a2 n.v n.l hh^2 / (pi (d hh)^2 g_v g_l max(4 n.v n.l, 1e-4)). hh at least 1e-8 (l
  // within 1e-4 of -v: n.h is then any value in [0, 1]) keeps d hh >= 1e-14 (a2 >=
  // 1e-6), and with g_v, g_l at least min(1, k) >= 1/8 and the max at least 1e-4 the
  // denominator stays a normal float (above 3e-34) for roughness >= 0.
  static vf distribution_masking_over_half(vf nh, vf hh, vf ndv, vf ndl, const Roughness& r) {
    const vf dh = simd::madd(nh * nh, r.a2_minus_1, hh);
    const vf g = simd::madd(ndv, r.one_minus_k, r.k) * simd::madd(ndl, r.one_minus_k, r.k);
    const vf cosines = ndv * ndl, denom = simd::max(vf::broadcast(4.0f) * cosines, vf::broadcast(1e-4f));
    return r.a2 * cosines * (hh * hh) / (vf::broadcast(shading::kPi) * dh * dh * g * denom);
  }
  // Fresnel-Schlick.
  static vf fresnel(vf vdh, vf f0) {
    const vf x = vf::broadcast(1.0f) - vdh, x2 = x * x;
    return simd::madd(vf::broadcast(1.0f) - f0, x2 * x2 * x, f0);
  }
  // D F G / (4 n.v n.l), 0 where unlit.
  static vf specular(vf D, vf F, vf G, const Cosines& c) {
    const vf denom = vf::broadcast(4.0f) * c.ndv * c.ndl;
    return simd::select(c.lit, D * F * G / simd::select(c.lit, denom, vf::broadcast(1.0f)), vf::broadcast(0.0f));
  }
};

template <int W>
inline void load_dirs(const shading::detail::Inputs& in, std::size_t i, simd::vfloat<W> n[3], simd::vfloat<W> l[3],
                      simd::vfloat<W> v[3]) {
  simd::load3(in.n + i * in.n_stride, in.n_stride, n[0], n[1], n[2]);
  simd::load3(in.l + i * in.l_stride, in.l_stride, l[0], l[1], l[2]);
  simd::load3(in.v + i * in.v_stride, in.v_stride, v[0], v[1], v[2]);
}

template <int W>
inline void cook_torrance_lanes(const shading::detail::Inputs& in, std::size_t i, const shading::detail::TermsOut& out) {
  using B = Brdf<W>;
  using vf = simd::vfloat<W>;
  vf n[3], l[3], v[3];
  load_dirs<W>(in, i, n, l, v);
  const vf r = simd::load1<W>(in.roughness + i * in.roughness_stride, in.roughness_stride);
  const vf f0 = simd::load1<W>(in.f0 + i * in.f0_stride, in.f0_stride);
  const typename B::Cosines c = B::cosines(n, l, v);
  const vf D = B::distribution(c.ndh, r), F = B::fresnel(c.vdh, f0), G = B::masking(c.ndv, c.ndl, r);
  const vf fr = B::specular(D, F, G, c);
  if (out.D) simd::store(out.D + i, D);
  if (out.F) simd::store(out.F + i, F);
  if (out.G) simd::store(out.G + i, G);
  if (out.f_r) simd::store(out.f_r + i, fr);
}

template <int W>
inline void metal_rough_lanes(const shading::detail::Inputs& in, std::size_t i, float* out) {
  using B = Brdf<W>;
  using vf = simd::vfloat<W>;
  vf n[3], l[3], v[3], base[3];
  load_dirs<W>(in, i, n, l, v);
  simd::load3(in.base + i * in.base_stride, in.base_stride, base[0], base[1], base[2]);
  const vf r = simd::load1<W>(in.roughness + i * in.roughness_stride, in.roughness_stride);
  const vf m = simd::load1<W>(in.metalness + i * in.metalness_stride, in.metalness_stride);
  const typename B::Cosines c = B::cosines(n, l, v);
  const vf D = B::distribution(c.ndh, r), G = B::masking(c.ndv, c.ndl, r);
  const vf dielectric = vf::broadcast(0.04f), one = vf::broadcast(1.0f);
  vf f[3];
  for (int ch = 0; ch < 3; ++ch) {
    const vf f0 = simd::madd(m, base[ch] - dielectric, dielectric);  // mix(0.04, base, metalness)
    const vf F = B::fresnel(c.vdh, f0);
    const vf kd = (one - F) * (one - m);
    const vf diffuse = simd::select(c.lit, kd * base[ch] / vf::broadcast(shading::kPi), vf::broadcast(0.0f));
    f[ch] = diffuse + B::specular(D, F, G, c);
  }
  simd::store3(reinterpret_cast<std::byte*>(out + 3 * i), 3 * sizeof(float), f[0], f[1], f[2]);
}

// W-wide blocks, then width 1 for the tail (which rounds identically).
template <int W>
inline void cook_torrance_all(const shading::detail::Inputs& in, const shading::detail::TermsOut& out) {
  std::size_t i = 0;
  if (in.gather_ok)
    for (; i + W <= in.count; i += W) cook_torrance_lanes<W>(in, i, out);
  for (; i < in.count; ++i) cook_torrance_lanes<1>(in, i, out);
}

template <int W>
inline void metal_rough_all(const shading::detail::Inputs& in, float* out) {
  std::size_t i = 0;
  if (in.gather_ok)
    for (; i + W <= in.count; i += W) metal_rough_lanes<W>(in, i, out);
  for (; i < in.count; ++i) metal_rough_lanes<1>(in, i, out);
}

}  // namespace gfxcore::GFXCORE_ISA

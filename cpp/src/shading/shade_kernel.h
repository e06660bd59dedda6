// The shading pass over W pixels of a row at a time (W = 1, 8, 16 or 32), written once,
// every stage in lanes: the attributes, the uv derivatives of the 2 x 2 quads, trilinear
// texture fetches (per-lane levels, wrap and texel offsets, gathered taps), the seed's
// shader (n.v clamped to 1e-4, the specular denominator to 1e-4) or Lambert summed over
// the lights plus ambient times the base color, and the 8-bit encoding (table gathers).
// Texture filtering does what Texture::sample does (texture.cpp), operation for
// operation, except the level of detail's log2, which is the polynomial below. Included
// only by shade_<isa>.cpp.
#pragma once

// The wide lane types first (16 lanes in AVX2 code, 16 and 32 in AVX-512 code): the
// kernels' qualified simd:: calls see only the overloads declared before them
// (brdf_kernel.h's included).
#if defined(__AVX2__)
#include "simd/pair.h"
#endif
#include "shading/brdf_kernel.h"
#include "shading/shade.h"
#include "simd/gather.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <tuple>
#include <type_traits>

namespace gfxcore::GFXCORE_ISA {

// Trilinear sampling of W lanes, as TextureSampler::trilinear in texture.cpp.
template <int W>
struct TextureLanes {
  using vf = simd::vfloat<W>;
  using vi = simd::vint<W>;
  using vm = simd::vmask<W>;

  // floor(x) for |x| < 2^31 (x already clamped or bounded).
  static vi floor_int(vf x) {
    const vi t = simd::truncate(x);
    return simd::select(x < simd::to_float(t), t - vi::broadcast(1), t);
  }
  static vf clamp_coordinate(vf x) {
    return simd::min(simd::max(x, vf::broadcast(-1073741824.0f)), vf::broadcast(1073741824.0f));
  }
  // i mod n in [0, n) for |i| <= 2^30 + 1 and 1 <= n <= 2^16, exactly: the first quotient
  // is within 129 of floor(i / n) (float i and the division each err by 2^-24 relative),
  // so the remainder r is at most 130 n < 2^24 in magnitude, exact in float, and r / n
  // (below 256 in magnitude, at least 1/n from any integer it is not) rounds to the right
  // side of every integer, so the second floor is exact.
  static vi floor_mod(vi i, vi n) {
    const vf fn = simd::to_float(n);
    const vi r = i - floor_int(simd::to_float(i) / fn) * n;
    return r - floor_int(simd::to_float(r) / fn) * n;
  }
  // wrap_index of texture.cpp for the taps i and i + 1 (pow2: every level's size on this
  // axis is a power of two, so a period's floor-mod is a mask).
  static void wrap_pair(vi i, vi n, Wrap w, bool pow2, vi& i0, vi& i1) {
    const vi one = vi::broadcast(1), i_next = i + one;
    const vm inside = (i > vi::broadcast(-1)) & (n > i_next);
    if (simd::bits(inside) == simd::bits(vm::all())) {
      i0 = i;
      i1 = i_next;
      return;
    }
    if (w == Wrap::clamp) {
      const vi zero = vi::broadcast(0), last = n - one;
      i0 = simd::min(simd::max(i, zero), last);
      i1 = simd::min(simd::max(i_next, zero), last);
      return;
    }
    const vi period = w == Wrap::mirror ? n + n : n;
    const vi m0 = pow2 ? i & (period - one) : floor_mod(i, period), m1_raw = m0 + one;
    const vi m1 = simd::select(m1_raw == period, vi::broadcast(0), m1_raw);
    if (w == Wrap::repeat) {
      i0 = m0;
      i1 = m1;
      return;
    }
    const vi top = period - one;  // mirror: m < n ? m : 2n - 1 - m
    i0 = simd::select(m0 < n, m0, top - m0);
    i1 = simd::select(m1 < n, m1, top - m1);
  }

  // Bilinear taps of level l (per lane) for `nc` channels `ch`, into out.
  static void bilinear(const shading::detail::TextureLevels& t, vi l, vf u, vf v, const int* ch, int nc, vf* out) {
    static_assert(shading::detail::TextureLevels::kMaxLevels == 16);
    const vi w = simd::lookup16(t.width, l), h = simd::lookup16(t.height, l), base = simd::lookup16(t.offset, l);
    const vf half = vf::broadcast(0.5f);
    const vf x = u * simd::to_float(w) - half, y = v * simd::to_float(h) - half;
    const vf xc = clamp_coordinate(x), yc = clamp_coordinate(y);
    const vi x0 = floor_int(xc), y0 = floor_int(yc);
    // The weights from the clamped coordinates, so that they stay in [0, 1].
    const vf ax = xc - simd::to_float(x0), ay = yc - simd::to_float(y0);
    vi i0, i1, j0, j1;
    wrap_pair(x0, w, t.wrap_u, t.pow2_u, i0, i1);
    wrap_pair(y0, h, t.wrap_v, t.pow2_v, j0, j1);
    const vi c = vi::broadcast(t.channels);
    const vi r0 = j0 * w, r1 = j1 * w;
    const vi o00 = base + (r0 + i0) * c, o10 = base + (r0 + i1) * c, o01 = base + (r1 + i0) * c, o11 = base + (r1 + i1) * c;
    if (nc >= 2 && ch[nc - 1] == ch[0] + nc - 1) {
      // Consecutive channels (RGB, or metal-rough's G and B): each tap's three floats at
      // once (the pyramid ends with Texture::kTexelPad floats of padding).
      const float* p = t.texels + ch[0];
      vf t00[3], t10[3], t01[3], t11[3];
      simd::gather3_padded(p, o00, t00);
      simd::gather3_padded(p, o10, t10);
      simd::gather3_padded(p, o01, t01);
      simd::gather3_padded(p, o11, t11);
      for (int k = 0; k < nc; ++k) {
        const vf top = t00[k] + ax * (t10[k] - t00[k]), bottom = t01[k] + ax * (t11[k] - t01[k]);
        out[k] = top + ay * (bottom - top);
      }
      return;
    }
    for (int k = 0; k < nc; ++k) {
      const float* p = t.texels + ch[k];
      const vf t00 = simd::gather(p, o00), t10 = simd::gather(p, o10);
      const vf t01 = simd::gather(p, o01), t11 = simd::gather(p, o11);
      const vf top = t00 + ax * (t10 - t00), bottom = t01 + ax * (t11 - t01);
      out[k] = top + ay * (bottom - top);
    }
  }

  // log2 of x >= 0 (inf and NaN give themselves): x = 2^e m with m in
  // [0.75, 1.5), log2 m = 2 atanh(s) / ln 2 with s = (m - 1) / (m + 1), |s| <= 0.2, by its
  // series to s^9 (truncation below 2e-9). Exact at powers of two, so lambda = 0 and
  // the level boundaries fall where std::log2 puts them; elsewhere within a few ulps.
  static vf log2(vf x) {
    const vi bits = simd::as_int(x);
    vi e = simd::shift_right<23>(bits) - vi::broadcast(127);
    vf m = simd::as_float((bits & vi::broadcast(0x007fffff)) | vi::broadcast(0x3f800000));
    const vm big = m >= vf::broadcast(1.5f);
    m = simd::select(big, m * vf::broadcast(0.5f), m);
    e = simd::select(big, e + vi::broadcast(1), e);
    const vf one = vf::broadcast(1.0f), s = (m - one) / (m + one), s2 = s * s;
    vf p = vf::broadcast(1.0f / 9);
    for (float c : {1.0f / 7, 1.0f / 5, 1.0f / 3, 1.0f}) p = simd::madd(p, s2, vf::broadcast(c));
    const vf r = simd::madd(s * p, vf::broadcast(float(2.0 / 0.69314718055994530942)), simd::to_float(e));
    // Below the smallest normal float (0 and denormals) -inf: such lambdas select level 0.
    const vf inf = vf::broadcast(std::numeric_limits<float>::infinity());
    return simd::select(x < vf::broadcast(std::numeric_limits<float>::min()), vf::broadcast(0.0f) - inf,
                        simd::select(x < inf, r, x));
  }

  static vf length(vf x, vf y) { return simd::sqrt(simd::madd(x, x, y * y)); }

  // Trilinear samples of channels ch at uv with derivatives d[0] = d/dx, d[1] = d/dy (each u, v).
  static void trilinear(const shading::detail::TextureLevels& t, const vf uv[2], const vf d[2][2], const int* ch, int nc,
                        vf* out) {
    const vf zero = vf::broadcast(0.0f), w0 = vf::broadcast(t.width0), h0 = vf::broadcast(t.height0);
    // Non-finite uv samples as NaN (as Texture::sample); its lanes sample (0, 0) meanwhile.
    const vm finite = ((uv[0] - uv[0]) == zero) & ((uv[1] - uv[1]) == zero);
    const vf u = simd::select(finite, uv[0], zero), v = simd::select(finite, uv[1], zero);
    const vf lambda = log2(simd::max(length(w0 * d[0][0], h0 * d[0][1]), length(w0 * d[1][0], h0 * d[1][1])));
    const int last = t.count - 1;
    const vf flast = vf::broadcast(float(last));
    // Below level 0 (or NaN), beyond the last level, or between l0 and l0 + 1.
    const vm lo = !(lambda > zero), hi = (!lo) & (lambda >= flast);
    const vm mid = (!lo) & (!hi);
    const vi l0 = simd::select(hi, vi::broadcast(last), simd::select(mid, simd::truncate(simd::select(mid, lambda, zero)), vi::broadcast(0)));
    bilinear(t, l0, u, v, ch, nc, out);
    if (last > 0 && simd::any(mid)) {
      const vf frac = lambda - simd::to_float(l0);
      vf b[4];
      bilinear(t, simd::min(l0 + vi::broadcast(1), vi::broadcast(last)), u, v, ch, nc, b);
      for (int k = 0; k < nc; ++k) out[k] = simd::select(mid, out[k] + frac * (b[k] - out[k]), out[k]);
    }
    const vf nan = vf::broadcast(std::numeric_limits<float>::quiet_NaN());
    for (int k = 0; k < nc; ++k) out[k] = simd::select(finite, out[k], nan);
  }
};

template <int W>
struct ShadeSpan {
  using vf = simd::vfloat<W>;
  using vi = simd::vint<W>;
  using vm = simd::vmask<W>;
  using B = Brdf<W>;
  using Tex = TextureLanes<W>;

  static vf dot(const vf a[3], const vf b[3]) { return simd::madd(a[0], b[0], simd::madd(a[1], b[1], a[2] * b[2])); }
  static void normalize(vf a[3]) {
    const vf zero = vf::broadcast(0.0f), len2 = dot(a, a);
    const vm ok = len2 > zero;
    const vf inv = simd::select(ok, vf::broadcast(1.0f) / simd::sqrt(simd::select(ok, len2, vf::broadcast(1.0f))), zero);
    for (int k = 0; k < 3; ++k) a[k] = a[k] * inv;
  }

  // One float per pixel, `channels` floats apart.
  static vf load_channel(const float* p, std::size_t channels) {
    return simd::load1<W>(reinterpret_cast<const std::byte*>(p), channels * sizeof(float));
  }

  // The uv derivatives of pixels [x, x + W) of row y from their 2 x 2 quads: the
  // difference to the horizontal (vertical) neighbour in the quad, or to the one on the
  // other side when that neighbour was not drawn by the same draw; 0 when neither was.
  // Neighbours are looked up inside the pixel's tile (ShadeJob::tile) only, so that a
  // draw's own pass over one tile finds what the pass over the frame finds.
  // d[0] is d/dx, d[1] d/dy, each (u, v).
  static void quad_derivatives(const shading::detail::ShadeJob& j, int x, int y, const vi& draw, const vf uv[2], vf d[2][2]) {
    const std::size_t uvc = std::size_t(j.params->uv_channel), k = j.channels;
    const int tx0 = x - x % j.tile, ty0 = y - y % j.tile;
    const int tx1 = std::min(tx0 + j.tile, j.width), ty1 = std::min(ty0 + j.tile, j.height);
    const std::size_t id_row = j.ids.index(j.ids.x0, y), attr_row = j.attrs.index(j.attrs.x0, y);
    const vf zero = vf::broadcast(0.0f), one = vf::broadcast(1.0f);
    // Horizontal: the partner is x + 1 for even x, x - 1 for odd x; the other side second.
    const vi xs = vi::broadcast(x) + vi::lanes();
    const vm odd = !simd::is_zero(xs & vi::broadcast(1));
    const vi step = simd::select(odd, vi::broadcast(-1), vi::broadcast(1));
    const vf sign = simd::select(odd, vf::broadcast(-1.0f), one);
    vf dx[2] = {zero, zero};
    vm done = !vm::all();
    for (int side : {1, -1}) {
      const vi px = side > 0 ? xs + step : xs - step;
      const vm inside = (px > vi::broadcast(tx0 - 1)) & (vi::broadcast(tx1) > px);
      const vi pc = simd::select(inside, px, xs);
      const vm same = inside & (simd::gather(j.draw_id + id_row, pc - vi::broadcast(j.ids.x0)) == draw) & !done;
      const vi o = (pc - vi::broadcast(j.attrs.x0)) * vi::broadcast(std::int32_t(k));
      const vf s = side > 0 ? sign : zero - sign;
      for (int c = 0; c < 2; ++c) {
        const vf n = simd::gather(j.attributes + attr_row * k + uvc + std::size_t(c), o);
        dx[c] = simd::select(same, (n - uv[c]) * s, dx[c]);
      }
      done = done | same;
    }
    // Vertical: the partner row is y + 1 for even y, y - 1 for odd y.
    const int sy = (y & 1) ? -1 : 1;
    vf dy[2] = {zero, zero};
    done = !vm::all();
    for (int side : {1, -1}) {
      const int py = y + side * sy;
      if (py < ty0 || py >= ty1) continue;
      const vm same = (vi::load(j.draw_id + j.ids.index(x, py)) == draw) & !done;
      const vf s = vf::broadcast(float(side * sy));
      const float* a = j.attributes + j.attrs.index(x, py) * k + uvc;
      for (int c = 0; c < 2; ++c) {
        const vf n = load_channel(a + std::size_t(c), k);
        dy[c] = simd::select(same, (n - uv[c]) * s, dy[c]);
      }
      done = done | same;
    }
    d[0][0] = dx[0];
    d[0][1] = dx[1];
    d[1][0] = dy[0];
    d[1][1] = dy[1];
  }

  // The material's textures at pixels [x, x + W) of row y: base color, roughness and
  // metalness multiplied by their samples.
  static void textured(const shading::detail::ShadeJob& j, int x, int y, const vi& draw, vf base[3], vf& rough, vf& metal) {
    const shading::detail::ShadeTextures& tx = *j.textures;
    const float* a = j.attributes + j.attrs.index(x, y) * j.channels + std::size_t(j.params->uv_channel);
    const vf uv[2] = {load_channel(a, j.channels), load_channel(a + 1, j.channels)};
    vf d[2][2];
    quad_derivatives(j, x, y, draw, uv, d);
    if (tx.has_base_color) {
      const bool rgb = tx.base_color.channels >= 3;
      static constexpr int kRgb[3] = {0, 1, 2}, kFirst[1] = {0};
      vf t[3];
      Tex::trilinear(tx.base_color, uv, d, rgb ? kRgb : kFirst, rgb ? 3 : 1, t);
      for (int c = 0; c < 3; ++c) base[c] = base[c] * t[rgb ? c : 0];
    }
    if (tx.has_metal_rough && tx.metal_rough.channels >= 3) {
      static constexpr int kGb[2] = {1, 2};
      vf t[2];
      Tex::trilinear(tx.metal_rough, uv, d, kGb, 2, t);
      rough = rough * t[0];
      metal = metal * t[1];
    }
  }

  // 8-bit codes of linear values (Encoder::operator() per lane).
  static vi encode(const Encoder& e, vf v) {
    const vi bits = simd::as_int(simd::select(v > vf::broadcast(0.0f), v, vf::broadcast(0.0f)));
    const vi bucket = simd::shift_right<16>(bits) - vi::broadcast(Encoder::kBucketBase);
    const vi entry = simd::gather(e.table(), simd::min(simd::max(bucket, vi::broadcast(0)), vi::broadcast(e.last())));
    const vm up = (bits & vi::broadcast(0xffff)) > simd::shift_right<8>(entry);
    return simd::select(up, entry + vi::broadcast(1), entry) & vi::broadcast(255);
  }

  // What the material gives each lane, for the lights: ambient (the ambient radiance times
  // the base color), diffuse (the lights' common factor of the diffuse term: base / pi for
  // Lambert, (1 - metalness) base / pi for metal-rough, times 1 - F per light), Fresnel-
  // Schlick's F from (1 - v.h)^5 with F0 = mix(0.04, base, metalness), and the roughness's
  // terms. A material's constants give one Surface, computed once per rectangle; a textured
  // one computes F0 and the roughness's terms where they are used (kept as they are, they
  // are more values live across the lights than the registers hold). Both round the same.
  struct Surface {
    vf ambient[3], diffuse[3];
    vf f0[3], one_minus_f0[3];
    typename B::Roughness rough;
    vf fresnel(int c, vf x5) const { return simd::madd(one_minus_f0[c], x5, f0[c]); }
    const typename B::Roughness& roughness() const { return rough; }
  };
  // mix(0.04, base, metalness)
  static vf f0_of(vf metal, vf base) {
    const vf dielectric = vf::broadcast(0.04f);
    return simd::madd(metal, base - dielectric, dielectric);
  }
  struct TexturedSurface {
    vf ambient[3], diffuse[3];
    vf base[3], metal, rough;
    vf fresnel(int c, vf x5) const {
      const vf f0 = f0_of(metal, base[c]);
      return simd::madd(vf::broadcast(1.0f) - f0, x5, f0);
    }
    typename B::Roughness roughness() const { return B::roughness_terms(rough); }
  };
  template <ShadingModel kModel, class S>
  static void diffuse_terms(const ShadeParams& p, const vf base[3], vf metal, S& s) {
    const vf inv_pi = vf::broadcast(1.0f / shading::kPi);
    const float ambient[3] = {p.ambient.x, p.ambient.y, p.ambient.z};
    const vf kd = kModel == ShadingModel::lambert ? inv_pi : (vf::broadcast(1.0f) - metal) * inv_pi;
    for (int c = 0; c < 3; ++c) {
      s.ambient[c] = vf::broadcast(ambient[c]) * base[c];
      s.diffuse[c] = kd * base[c];
    }
  }

  // The material's constants in every lane.
  static void material_lanes(const Material& m, vf base[3], vf& rough, vf& metal) {
    base[0] = vf::broadcast(m.base_color[0]);
    base[1] = vf::broadcast(m.base_color[1]);
    base[2] = vf::broadcast(m.base_color[2]);
    rough = vf::broadcast(m.roughness);
    metal = vf::broadcast(m.metallic);
  }

  // What every span of a rectangle shares: the exposure's scale and, for a material
  // without textures, its Surface (the same in every lane).
  struct Frame {
    static constexpr int kWidth = W;
    float scale;
    bool textured;
    Surface uniform;
    Frame(const shading::detail::ShadeJob& j, float s)
        : scale(s), textured(j.textures->has_base_color || j.textures->has_metal_rough) {
      vf base[3], rough, metal;
      material_lanes(j.params->material, base, rough, metal);
      if (j.params->model == ShadingModel::lambert) diffuse_terms<ShadingModel::lambert>(*j.params, base, metal, uniform);
      else diffuse_terms<ShadingModel::metal_rough>(*j.params, base, metal, uniform);
      for (int c = 0; c < 3; ++c) {
        uniform.f0[c] = f0_of(metal, base[c]);
        uniform.one_minus_f0[c] = vf::broadcast(1.0f) - uniform.f0[c];
      }
      uniform.rough = B::roughness_terms(rough);
    }
  };

  // The lit color of the covered lanes (others hold garbage), compiled per material model
  // and for textured or constant materials (lit() picks one).
  template <ShadingModel kModel, bool kTextured>
  static void lit_as(const shading::detail::ShadeJob& j, const Frame& f, int x, int y, const vi& draw, vf rgb[3]) {
    const ShadeParams& p = *j.params;
    const std::size_t stride = j.channels * sizeof(float);
    const auto* a = reinterpret_cast<const std::byte*>(j.attributes + j.attrs.index(x, y) * j.channels);
    vf n[3], pos[3];
    simd::load3_padded(a + std::size_t(p.normal_channel) * sizeof(float), stride, n[0], n[1], n[2]);
    simd::load3_padded(a + std::size_t(p.position_channel) * sizeof(float), stride, pos[0], pos[1], pos[2]);
    normalize(n);
    vf v[3] = {vf::broadcast(p.eye.x) - pos[0], vf::broadcast(p.eye.y) - pos[1], vf::broadcast(p.eye.z) - pos[2]};
    normalize(v);
    if constexpr (kTextured) {
      TexturedSurface s;
      material_lanes(p.material, s.base, s.rough, s.metal);
      textured(j, x, y, draw, s.base, s.rough, s.metal);
      diffuse_terms<kModel>(p, s.base, s.metal, s);
      add_lights<kModel>(p, n, pos, v, s, rgb);
    } else {
      add_lights<kModel>(p, n, pos, v, f.uniform, rgb);
    }
  }

  // rgb = the ambient term plus every light's.
  template <ShadingModel kModel, class S>
  static void add_lights(const ShadeParams& p, const vf n[3], const vf pos[3], const vf v[3], const S& s, vf rgb[3]) {
    for (int c = 0; c < 3; ++c) rgb[c] = s.ambient[c];
    const vf zero = vf::broadcast(0.0f), one = vf::broadcast(1.0f);
    const vf ndv = simd::max(dot(n, v), vf::broadcast(1e-4f));
    for (std::size_t li = 0; li < p.light_count; ++li) {
      const Light& L = p.lights[li];
      vf l[3];
      if (L.type == Light::Type::point) {  // check_shade_params: unattenuated point or directional
        l[0] = vf::broadcast(L.position.x) - pos[0];
        l[1] = vf::broadcast(L.position.y) - pos[1];
        l[2] = vf::broadcast(L.position.z) - pos[2];
      } else {
        l[0] = zero - vf::broadcast(L.direction.x);
        l[1] = zero - vf::broadcast(L.direction.y);
        l[2] = zero - vf::broadcast(L.direction.z);
      }
      normalize(l);
      const vf ndl = simd::max(dot(n, l), zero);
      const vf radiance[3] = {vf::broadcast(L.color[0] * L.intensity), vf::broadcast(L.color[1] * L.intensity),
                              vf::broadcast(L.color[2] * L.intensity)};
      if constexpr (kModel == ShadingModel::lambert) {
        for (int c = 0; c < 3; ++c) rgb[c] = rgb[c] + s.diffuse[c] * radiance[c] * ndl;
        continue;
      }
      // The half vector h = (l + v) / |l + v| without normalizing it: v.h = |l + v| / 2
      // for unit l and v, and D takes n.h^2 as (n . (l + v))^2 / |l + v|^2.
      const vf hu[3] = {l[0] + v[0], l[1] + v[1], l[2] + v[2]};
      const vf hh = dot(hu, hu);
      const vf vdh = simd::min(vf::broadcast(0.5f) * simd::sqrt(hh), one);
      const vf nh = simd::max(dot(n, hu), zero);
      // D G / (4 n.v n.l)
      const vf dg = B::distribution_masking_over_half(nh, simd::max(hh, vf::broadcast(1e-8f)), ndv, ndl, s.roughness());
      const vf x1 = one - vdh, x2 = x1 * x1, x5 = x2 * x2 * x1;  // Fresnel-Schlick's (1 - v.h)^5
      for (int c = 0; c < 3; ++c) {
        const vf F = s.fresnel(c, x5);
        rgb[c] = rgb[c] + simd::madd(one - F, s.diffuse[c], dg * F) * radiance[c] * ndl;
      }
    }
  }

  static void lit(const shading::detail::ShadeJob& j, const Frame& f, int x, int y, const vi& draw, vf rgb[3]) {
    constexpr auto lambert = ShadingModel::lambert, metal_rough = ShadingModel::metal_rough;
    if (j.params->model == lambert)
      return f.textured ? lit_as<lambert, true>(j, f, x, y, draw, rgb) : lit_as<lambert, false>(j, f, x, y, draw, rgb);
    return f.textured ? lit_as<metal_rough, true>(j, f, x, y, draw, rgb) : lit_as<metal_rough, false>(j, f, x, y, draw, rgb);
  }

  // Pixels [x, x + W) of row y.
  static void run(const shading::detail::ShadeJob& j, const Frame& f, int x, int y) {
    const ShadeParams& p = *j.params;
    const std::size_t o = std::size_t(y) * std::size_t(j.width) + std::size_t(x);
    const vi draw = vi::load(j.draw_id + j.ids.index(x, y));
    const vm covered = simd::nonnegative(draw);
    vm lanes = covered;  // those lit
    unsigned keep = 0;   // those left as they are (a draw's own pass: other draws' pixels)
    if (j.only >= 0) {
      lanes = draw == vi::broadcast(j.only);
      keep = simd::bits(covered) & ~simd::bits(lanes);
      if (keep == simd::bits(vm::all())) return;
    }
    const float bg[3] = {p.background.x, p.background.y, p.background.z};
    vf rgb[3];
    if (simd::any(lanes)) {
      lit(j, f, x, y, draw, rgb);
      for (int c = 0; c < 3; ++c) rgb[c] = simd::select(lanes, rgb[c], vf::broadcast(bg[c]));
    } else {
      for (int c = 0; c < 3; ++c) rgb[c] = vf::broadcast(bg[c]);
    }
    const vf s = vf::broadcast(f.scale);
    for (vf& c : rgb) c = c * s;
    float kept_hdr[3 * W];
    std::uint8_t kept_color[4 * W];
    if (keep) {
      std::memcpy(kept_hdr, j.hdr + 3 * o, sizeof kept_hdr);
      std::memcpy(kept_color, j.color + 4 * o, sizeof kept_color);
    }
    const Encoder& e = *j.encoder;
    const vi alpha = simd::select(covered, vi::broadcast(255), vi::broadcast(0));
    const vi r8 = encode(e, rgb[0]), g8 = encode(e, rgb[1]), b8 = encode(e, rgb[2]);
    // Whole aligned spans bypass the cache: hdr and color are written, never read here
    // (shade_rect fences).
    const auto address = [](const void* q) { return reinterpret_cast<std::uintptr_t>(q); };
    if (keep == 0 && ((address(j.hdr + 3 * o) | address(j.color + 4 * o)) & 31) == 0) {
      simd::stream3(j.hdr + 3 * o, rgb[0], rgb[1], rgb[2]);
      simd::stream_rgba8(j.color + 4 * o, r8, g8, b8, alpha);
      return;
    }
    simd::store3(reinterpret_cast<std::byte*>(j.hdr + 3 * o), 3 * sizeof(float), rgb[0], rgb[1], rgb[2]);
    simd::store_rgba8(j.color + 4 * o, r8, g8, b8, alpha);
    for (unsigned b = keep; b != 0; b &= b - 1) {
      const std::size_t lane = std::size_t(__builtin_ctz(b));
      std::memcpy(j.hdr + 3 * (o + lane), kept_hdr + 3 * lane, 3 * sizeof(float));
      std::memcpy(j.color + 4 * (o + lane), kept_color + 4 * lane, 4);
    }
  }
};

// Each row in spans of the widths kWidths, widest first, as many of each as fit, then
// width 1 for the tail.
template <int... kWidths>
inline void shade_rect(const shading::detail::ShadeJob& j, int x0, int y0, int x1, int y1) {
  const float scale = std::exp2(j.params->exposure);
  const std::tuple<typename ShadeSpan<kWidths>::Frame..., typename ShadeSpan<1>::Frame> frames{
      typename ShadeSpan<kWidths>::Frame(j, scale)..., typename ShadeSpan<1>::Frame(j, scale)};
  for (int y = y0; y < y1; ++y) {
    int x = x0;
    const auto spans = [&](const auto& frame) {
      constexpr int w = std::decay_t<decltype(frame)>::kWidth;
      for (; x + w <= x1; x += w) ShadeSpan<w>::run(j, frame, x, y);
    };
    std::apply([&](const auto&... frame) { (spans(frame), ...); }, frames);
  }
}

}  // namespace gfxcore::GFXCORE_ISA

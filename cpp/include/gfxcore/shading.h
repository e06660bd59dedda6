// gfxcore/shading.h: BRDFs (Lambert, Blinn-Phong, Cook-Torrance GGX), tone mapping and the
// exact 8-bit encoder every image path uses.
//
// Conventions: n is the unit surface normal, l the unit direction toward the light and v
// toward the viewer, all pointing away from the surface; h = normalize(l + v). Cosines
// below the horizon count as 0, and a BRDF is 0 when l or v is below the horizon.
// Roughness is perceptual, in [0, 1] (alpha = roughness^2); f0 is the reflectance at
// normal incidence. Values are per steradian (multiply by radiance and n.l for the
// reflected radiance). Linear light everywhere; sRGB only in the tone-mapping functions.
// Thread safety: pure functions; an Encoder is immutable after construction.
#pragma once

#include <gfxcore/export.h>
#include <gfxcore/math.h>
#include <gfxcore/view.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace gfxcore {

// Output encoding of linear values: tone map (Reinhard: v / (1 + v)), then the transfer
// function (the exact sRGB curve, or the seed's plain gamma 2.2), then rounding to the
// nearest 8-bit code.
enum class ToneMap { none, reinhard };
enum class Transfer { srgb, gamma22 };
// One spelling each: "none", "reinhard"; "srgb", "gamma2.2". The parsers throw
// std::invalid_argument naming the accepted values and the bad one.
GFXCORE_API const char* tone_map_name(ToneMap t) noexcept;
GFXCORE_API ToneMap parse_tone_map(const char* name);
GFXCORE_API const char* transfer_name(Transfer t) noexcept;
GFXCORE_API Transfer parse_transfer(const char* name);

// Linear value to 8-bit code: tone map, transfer, rounded to nearest, all as in exact
// arithmetic (a table of the linear values where the code changes, computed in double and
// rounded to float once; one lookup and one comparison per value). Values at or below 0
// and NaNs give 0. Cost: building it is a few microseconds of table; operator() is O(1).
class GFXCORE_API Encoder {
 public:
  // Buckets of v by the float's bits: (bits >> 16) - kBucketBase, clamped to [0, last()].
  // The buckets run from 2^-30 (everything below is bucket 0) up to 1 (up to 256 with
  // Reinhard); the entry last() is every value beyond, code 255.
  static constexpr std::int32_t kBucketBase = 0x3080;  // 2^-30 >> 16
  Encoder(ToneMap tone_map, Transfer transfer);
  std::uint8_t operator()(float v) const;

  // The table, for the SIMD kernels (which do the same per lane): entry e of a bucket
  // holds the code at the bucket's start in bits 0-7 and, above, the low 16 bits of the
  // one threshold inside the bucket less one (0xffff if none): the code of v is (e & 255)
  // plus one where (bits(v) & 0xffff) > e >> 8 (in one bucket, v and the threshold share
  // their high 16 bits, so comparing the low ones compares the floats). Values at or
  // below 0, and NaNs, are to be made 0 first.
  const std::int32_t* table() const { return m_table.data(); }
  std::int32_t last() const { return std::int32_t(m_table.size()) - 1; }

 private:
  std::vector<std::int32_t> m_table;
};

}  // namespace gfxcore

namespace gfxcore::shading {

inline constexpr float kPi = static_cast<float>(gfxcore::kPi);  // the float nearest pi

// Lambertian diffuse BRDF: albedo / pi. Integrates (times cos) to exactly `albedo`.
inline float lambert(float albedo) { return albedo / kPi; }

// Blinn-Phong specular: k_s * max(0, n.h)^shininess (no energy normalization, as in the seed).
GFXCORE_API float blinn_phong(Vector3f n, Vector3f l, Vector3f v, float k_s, float shininess);

// The Cook-Torrance microfacet terms and the specular BRDF they make:
//   D  GGX (Trowbridge-Reitz) distribution, alpha = roughness^2
//   F  Fresnel-Schlick, F = f0 + (1 - f0) (1 - v.h)^5
//   G  Smith masking-shadowing with Schlick-GGX, k = (roughness + 1)^2 / 8 (direct light)
//   f_r = D F G / (4 (n.v)(n.l))
struct CookTorrance {
  float D, F, G, f_r;
};
GFXCORE_API CookTorrance cook_torrance(Vector3f n, Vector3f l, Vector3f v, float roughness, float f0);

// Reflectance at normal incidence of a dielectric with index of refraction eta (in air):
// ((eta - 1) / (eta + 1))^2; 0.04 for eta = 1.5.
inline float f0_from_ior(float eta) {
  const float r = (eta - 1.0f) / (eta + 1.0f);
  return r * r;
}

// The metal-rough material of the seed's shader, one color channel: F0 = mix(0.04,
// base, metalness); specular D F G / (4 n.v n.l); diffuse (1 - F)(1 - metalness) base / pi.
// Returns diffuse + specular (per steradian).
GFXCORE_API float metal_rough(Vector3f n, Vector3f l, Vector3f v, float base, float metalness, float roughness);

// Batched versions. Every view has either `count` elements or one (a view with stride 0
// repeats its element), so a single light, view or material can apply to many samples.
// Outputs hold `count` floats each (any may be null). Runs the active ISA's kernel
// (identical results for every ISA). Throws std::invalid_argument on mismatched sizes.
GFXCORE_API void cook_torrance(std::size_t count, StridedView<const Vector3f> n, StridedView<const Vector3f> l,
                               StridedView<const Vector3f> v, StridedView<const float> roughness,
                               StridedView<const float> f0, float* D, float* F, float* G, float* f_r);
// Per color channel c of `channels`: out[i * channels + c] = metal_rough(..., base[i][c], ...).
GFXCORE_API void metal_rough(std::size_t count, StridedView<const Vector3f> n, StridedView<const Vector3f> l,
                             StridedView<const Vector3f> v, StridedView<const Vector3f> base,
                             StridedView<const float> metalness, StridedView<const float> roughness, float* out);

// Tone mapping, per value.
inline float exposure(float linear, float ev) { return linear * std::exp2(ev); }
inline float reinhard(float linear) { return linear / (1.0f + linear); }
// The exact sRGB transfer functions (IEC 61966-2-1), for values in [0, 1].
GFXCORE_API float srgb_encode(float linear);
GFXCORE_API float srgb_decode(float encoded);
// Plain power-law gamma (the seed's shader uses 2.2): linear^(1 / gamma).
GFXCORE_API float gamma_encode(float linear, float gamma = 2.2f);

}  // namespace gfxcore::shading

// gfxcore/shading.h: BRDFs (Lambert, Blinn-Phong, Cook-Torrance GGX) and tone mapping.
//
// Conventions: n is the unit surface normal, l the unit direction toward the light and v
// toward the viewer, all pointing away from the surface; h = normalize(l + v). Cosines
// below the horizon count as 0, and a BRDF is 0 when l or v is below the horizon.
// Roughness is perceptual, in [0, 1] (alpha = roughness^2); f0 is the reflectance at
// normal incidence. Values are per steradian (multiply by radiance and n.l for the
// reflected radiance). Linear light everywhere; sRGB only in the tone-mapping functions.
// Thread safety: pure functions.
#pragma once

#include <gfxcore/export.h>
#include <gfxcore/math.h>
#include <gfxcore/view.h>

#include <cmath>
#include <cstddef>

namespace gfxcore::shading {

inline constexpr float kPi = 3.14159265358979323846f;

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

// Ray-primitive tests, inline, shared by the public intersect_triangle and the native
// traversal kernels. Rays are plain floats: o[3], d[3]. In a per-ISA kernel file
// (GFXCORE_ISA defined) everything here lives in namespace gfxcore::<isa>, so that no
// copy of these inline functions compiled for AVX2 can be merged into baseline code;
// elsewhere it is gfxcore::detail. Only compiler builtins are called (no std:: functions), for
// the same reason.
#pragma once

#include <gfxcore/bvh.h>

#include <cmath>
#include <cstdint>
#include <limits>

#if defined(GFXCORE_ISA)
#include "simd/isa_namespace.h"
#define GFXCORE_INTERSECT_NAMESPACE gfxcore::GFXCORE_ISA
#else
#define GFXCORE_INTERSECT_NAMESPACE gfxcore::detail
#endif

namespace GFXCORE_INTERSECT_NAMESPACE {

// The ray of Woop, Benthin and Wald (JCGT 2013), section 3: kz is the dimension
// where |d| is largest, kx and ky the other two (swapped when d[kz] < 0 to keep the
// winding), and S the shear that maps d to (0, 0, 1) after the permutation.
struct WatertightRay {
  float o[3];
  int kx, ky, kz;
  float sx, sy, sz;
};

// Precondition: d is finite and non-zero.
inline WatertightRay make_watertight_ray(const float o[3], const float d[3]) {
  WatertightRay r{{o[0], o[1], o[2]}, 0, 0, 0, 0, 0, 0};
  const float ax = __builtin_fabsf(d[0]), ay = __builtin_fabsf(d[1]), az = __builtin_fabsf(d[2]);
  r.kz = ax > ay ? (ax > az ? 0 : 2) : (ay > az ? 1 : 2);
  r.kx = r.kz + 1 == 3 ? 0 : r.kz + 1;
  r.ky = r.kx + 1 == 3 ? 0 : r.kx + 1;
  if (d[r.kz] < 0.0f) {
    const int k = r.kx;
    r.kx = r.ky;
    r.ky = k;
  }
  r.sx = d[r.kx] / d[r.kz];
  r.sy = d[r.ky] / d[r.kz];
  r.sz = 1.0f / d[r.kz];
  return r;
}

// Section 3 of the paper (two-sided, no backface culling). Returns true with t, u
// (weight of v1) and v (weight of v2) when the ray hits and tnear <= t <= tfar.
inline bool intersect_watertight(const WatertightRay& r, const float* v0, const float* v1, const float* v2,
                                 float tnear, float tfar, float& t_out, float& u_out, float& v_out) {
  const float A[3] = {v0[0] - r.o[0], v0[1] - r.o[1], v0[2] - r.o[2]};
  const float B[3] = {v1[0] - r.o[0], v1[1] - r.o[1], v1[2] - r.o[2]};
  const float C[3] = {v2[0] - r.o[0], v2[1] - r.o[1], v2[2] - r.o[2]};
  const float Ax = A[r.kx] - r.sx * A[r.kz], Ay = A[r.ky] - r.sy * A[r.kz];
  const float Bx = B[r.kx] - r.sx * B[r.kz], By = B[r.ky] - r.sy * B[r.kz];
  const float Cx = C[r.kx] - r.sx * C[r.kz], Cy = C[r.ky] - r.sy * C[r.kz];
  float U = Cx * By - Cy * Bx;
  float V = Ax * Cy - Ay * Cx;
  float W = Bx * Ay - By * Ax;
  // An edge function of exactly 0 may be a rounding artefact: the products are exact
  // in double, so recomputing there decides the sign correctly (the paper's fallback).
  if (U == 0.0f || V == 0.0f || W == 0.0f) {
    U = static_cast<float>(double(Cx) * double(By) - double(Cy) * double(Bx));
    V = static_cast<float>(double(Ax) * double(Cy) - double(Ay) * double(Cx));
    W = static_cast<float>(double(Bx) * double(Ay) - double(By) * double(Ax));
  }
  if ((U < 0.0f || V < 0.0f || W < 0.0f) && (U > 0.0f || V > 0.0f || W > 0.0f)) return false;
  const float det = U + V + W;
  if (det == 0.0f) return false;
  const float Az = r.sz * A[r.kz], Bz = r.sz * B[r.kz], Cz = r.sz * C[r.kz];
  const float T = U * Az + V * Bz + W * Cz;
  const float rcp = 1.0f / det;
  const float t = T * rcp;
  if (!(t >= tnear && t <= tfar)) return false;
  t_out = t;
  u_out = V * rcp;
  v_out = W * rcp;
  return true;
}

// Ray-sphere in double: m = o - c, roots of |d|^2 t^2 + 2 (m.d) t + |m|^2 - R^2; the
// nearest root in [tnear, tfar] (the far one when the near one is out of range).
inline bool intersect_sphere(const float o[3], const float d[3], const float* s, float tnear, float tfar,
                             float& t_out) {
  const double mx = double(o[0]) - s[0], my = double(o[1]) - s[1], mz = double(o[2]) - s[2];
  const double a = double(d[0]) * d[0] + double(d[1]) * d[1] + double(d[2]) * d[2];
  const double b = mx * d[0] + my * d[1] + mz * d[2];
  const double c = mx * mx + my * my + mz * mz - double(s[3]) * s[3];
  const double disc = b * b - a * c;
  if (!(disc >= 0.0)) return false;
  const double sq = __builtin_sqrt(disc);
  const float t0 = static_cast<float>((-b - sq) / a), t1 = static_cast<float>((-b + sq) / a);
  if (t0 >= tnear && t0 <= tfar) {
    t_out = t0;
    return true;
  }
  if (t1 >= tnear && t1 <= tfar) {
    t_out = t1;
    return true;
  }
  return false;
}

// Slab test of Ize ("Robust BVH Ray Traversal", JCGT 2013): the far distances are
// scaled by 1 + 2 gamma(3) so that rounding never rejects a box the ray touches. A zero
// direction component gives an infinite reciprocal; the NaN of 0 * inf (origin on a
// slab plane) is ignored by the comparisons below, which counts the plane as inside.
struct BoxRay {
  float o[3];
  float inv[3];
  int near_is_hi[3];  // 1 when inv < 0: the entry plane is the box's hi side
};

inline BoxRay make_box_ray(const float o[3], const float d[3]) {
  BoxRay r{};
  for (int k = 0; k < 3; ++k) {
    r.o[k] = o[k];
    r.inv[k] = 1.0f / d[k];
    r.near_is_hi[k] = __builtin_signbit(r.inv[k]) ? 1 : 0;
  }
  return r;
}

inline constexpr float kGamma3 = 3.0f * 0x1p-24f / (1.0f - 3.0f * 0x1p-24f);
inline constexpr float kFarScale = 1.0f + 2.0f * kGamma3;

// Entry distance in `entry`, or false when the box is missed within [tnear, tfar].
inline bool intersect_box(const BoxRay& r, const Aabb& b, float tnear, float tfar, float& entry) {
  const float lo[3] = {b.lo.x, b.lo.y, b.lo.z}, hi[3] = {b.hi.x, b.hi.y, b.hi.z};
  float t0 = tnear, t1 = tfar;
  for (int k = 0; k < 3; ++k) {
    const float tn = ((r.near_is_hi[k] ? hi[k] : lo[k]) - r.o[k]) * r.inv[k];
    const float tf = ((r.near_is_hi[k] ? lo[k] : hi[k]) - r.o[k]) * r.inv[k] * kFarScale;
    t0 = tn > t0 ? tn : t0;  // NaN never wins
    t1 = tf < t1 ? tf : t1;
  }
  entry = t0;
  return t0 <= t1;
}

}  // namespace GFXCORE_INTERSECT_NAMESPACE

#undef GFXCORE_INTERSECT_NAMESPACE

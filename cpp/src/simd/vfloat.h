// Lane types: vfloat<W> holds W floats, vmask<W> W booleans. W = 1 is plain scalar
// code; W = 8 is AVX2 and exists only in files compiled with -mavx2 -mfma. Kernels are
// templates over W and use only the operations below, so each kernel is written once.
//
// Rounding contract: every operation rounds exactly as IEEE-754 single precision does,
// in every width, so all widths give bit-identical results, NaN for NaN (a NaN's sign
// and payload depend on the instruction that made it). madd(a, b, c) is a * b + c
// rounded twice, never fused: a fused scalar variant would need libm's fmaf on CPUs
// without FMA, a function call per operation (measured 35x slower than AVX2 on the
// vertex stage). The build disables implicit FMA contraction, so the compiler does not
// fuse either.
#pragma once

#include "simd/isa_namespace.h"

#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

namespace gfxcore::GFXCORE_ISA::simd {

template <int W>
struct vfloat;
template <int W>
struct vmask;

// ---- width 1 -------------------------------------------------------------------

template <>
struct vmask<1> {
  bool v;
};

template <>
struct vfloat<1> {
  static constexpr int width = 1;
  float v;

  static vfloat broadcast(float x) { return {x}; }
  friend vfloat operator+(vfloat a, vfloat b) { return {a.v + b.v}; }
  friend vfloat operator-(vfloat a, vfloat b) { return {a.v - b.v}; }
  friend vfloat operator*(vfloat a, vfloat b) { return {a.v * b.v}; }
  friend vfloat operator/(vfloat a, vfloat b) { return {a.v / b.v}; }
  friend vmask<1> operator>(vfloat a, vfloat b) { return {a.v > b.v}; }
};

inline vfloat<1> madd(vfloat<1> a, vfloat<1> b, vfloat<1> c) { return a * b + c; }
inline vfloat<1> select(vmask<1> m, vfloat<1> a, vfloat<1> b) { return m.v ? a : b; }

// Three consecutive floats at `p`, for `count` = 1 element.
inline void load3(const std::byte* p, std::size_t /*stride*/, vfloat<1>& x, vfloat<1>& y,
                  vfloat<1>& z) {
  float f[3];
  std::memcpy(f, p, sizeof f);
  x.v = f[0];
  y.v = f[1];
  z.v = f[2];
}
inline void store3(std::byte* p, std::size_t /*stride*/, vfloat<1> x, vfloat<1> y, vfloat<1> z) {
  const float f[3] = {x.v, y.v, z.v};
  std::memcpy(p, f, sizeof f);
}

// ---- width 8 (AVX2) --------------------------------------------------------------

#if defined(__AVX2__)

template <>
struct vmask<8> {
  __m256 v;
};

template <>
struct vfloat<8> {
  static constexpr int width = 8;
  __m256 v;

  static vfloat broadcast(float x) { return {_mm256_set1_ps(x)}; }
  friend vfloat operator+(vfloat a, vfloat b) { return {_mm256_add_ps(a.v, b.v)}; }
  friend vfloat operator-(vfloat a, vfloat b) { return {_mm256_sub_ps(a.v, b.v)}; }
  friend vfloat operator*(vfloat a, vfloat b) { return {_mm256_mul_ps(a.v, b.v)}; }
  friend vfloat operator/(vfloat a, vfloat b) { return {_mm256_div_ps(a.v, b.v)}; }
  // Ordered compare: false where either side is NaN, as for scalar '>'.
  friend vmask<8> operator>(vfloat a, vfloat b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GT_OQ)}; }
};

inline vfloat<8> madd(vfloat<8> a, vfloat<8> b, vfloat<8> c) { return a * b + c; }
inline vfloat<8> select(vmask<8> m, vfloat<8> a, vfloat<8> b) {
  return {_mm256_blendv_ps(b.v, a.v, m.v)};
}

// Eight 3-float elements `stride` bytes apart, transposed to x, y, z lanes.
// Packed elements (stride 12) are loaded as six 128-bit rows and shuffled into place
// (lane i = element i); other strides use gathers.
inline void load3(const std::byte* p, std::size_t stride, vfloat<8>& x, vfloat<8>& y,
                  vfloat<8>& z) {
  if (stride == 3 * sizeof(float)) {
    const float* f = reinterpret_cast<const float*>(p);
    // m03 = x0 y0 z0 x1 | x4 y4 z4 x5,  m14 = y1 z1 x2 y2 | y5 z5 x6 y6,
    // m25 = z2 x3 y3 z3 | z6 x7 y7 z7
    const __m256 m03 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(f + 0)), _mm_loadu_ps(f + 12), 1);
    const __m256 m14 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(f + 4)), _mm_loadu_ps(f + 16), 1);
    const __m256 m25 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(f + 8)), _mm_loadu_ps(f + 20), 1);
    const __m256 xy = _mm256_shuffle_ps(m14, m25, _MM_SHUFFLE(2, 1, 3, 2));  // x2 y2 x3 y3
    const __m256 yz = _mm256_shuffle_ps(m03, m14, _MM_SHUFFLE(1, 0, 2, 1));  // y0 z0 y1 z1
    x.v = _mm256_shuffle_ps(m03, xy, _MM_SHUFFLE(2, 0, 3, 0));              // x0 x1 x2 x3
    y.v = _mm256_shuffle_ps(yz, xy, _MM_SHUFFLE(3, 1, 2, 0));               // y0 y1 y2 y3
    z.v = _mm256_shuffle_ps(yz, m25, _MM_SHUFFLE(3, 0, 3, 1));              // z0 z1 z2 z3
    return;
  }
  const int s = static_cast<int>(stride);
  const __m256i offsets = _mm256_mullo_epi32(_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7), _mm256_set1_epi32(s));
  const float* f = reinterpret_cast<const float*>(p);
  x.v = _mm256_i32gather_ps(f + 0, offsets, 1);
  y.v = _mm256_i32gather_ps(f + 1, offsets, 1);
  z.v = _mm256_i32gather_ps(f + 2, offsets, 1);
}

// Inverse of load3.
inline void store3(std::byte* p, std::size_t stride, vfloat<8> x, vfloat<8> y, vfloat<8> z) {
  if (stride == 3 * sizeof(float)) {
    float* f = reinterpret_cast<float*>(p);
    const __m256 rxy = _mm256_shuffle_ps(x.v, y.v, _MM_SHUFFLE(2, 0, 2, 0));  // x0 x2 y0 y2
    const __m256 ryz = _mm256_shuffle_ps(y.v, z.v, _MM_SHUFFLE(3, 1, 3, 1));  // y1 y3 z1 z3
    const __m256 rzx = _mm256_shuffle_ps(z.v, x.v, _MM_SHUFFLE(3, 1, 2, 0));  // z0 z2 x1 x3
    const __m256 r03 = _mm256_shuffle_ps(rxy, rzx, _MM_SHUFFLE(2, 0, 2, 0));  // x0 y0 z0 x1
    const __m256 r14 = _mm256_shuffle_ps(ryz, rxy, _MM_SHUFFLE(3, 1, 2, 0));  // y1 z1 x2 y2
    const __m256 r25 = _mm256_shuffle_ps(rzx, ryz, _MM_SHUFFLE(3, 1, 3, 1));  // z2 x3 y3 z3
    _mm_storeu_ps(f + 0, _mm256_castps256_ps128(r03));
    _mm_storeu_ps(f + 4, _mm256_castps256_ps128(r14));
    _mm_storeu_ps(f + 8, _mm256_castps256_ps128(r25));
    _mm_storeu_ps(f + 12, _mm256_extractf128_ps(r03, 1));
    _mm_storeu_ps(f + 16, _mm256_extractf128_ps(r14, 1));
    _mm_storeu_ps(f + 20, _mm256_extractf128_ps(r25, 1));
    return;
  }
  alignas(32) float lx[8], ly[8], lz[8];
  _mm256_store_ps(lx, x.v);
  _mm256_store_ps(ly, y.v);
  _mm256_store_ps(lz, z.v);
  for (int i = 0; i < 8; ++i) {
    const float f[3] = {lx[i], ly[i], lz[i]};
    std::memcpy(p + static_cast<std::size_t>(i) * stride, f, sizeof f);
  }
}

#endif  // __AVX2__

}  // namespace gfxcore::GFXCORE_ISA::simd

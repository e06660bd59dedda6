// Integer lane operations and gathers, for kernels that index memory per lane (the
// attribute resolve, texture fetches and 8-bit encoding in the shading pass). Same
// contract as vfloat.h: every width gives bit-identical results. Indices are int32
// element offsets (callers keep their arrays below 2^31 elements); masked gathers read
// nothing in the lanes outside the mask and give 0 there.
#pragma once

#include "simd/vfloat.h"

#include <cstdint>
#include <cstring>

namespace gfxcore::GFXCORE_ISA::simd {

// ---- width 1 -------------------------------------------------------------------

inline vint<1> operator-(vint<1> a, vint<1> b) { return {a.v - b.v}; }
inline vint<1> operator&(vint<1> a, vint<1> b) { return {a.v & b.v}; }
inline vmask<1> operator==(vint<1> a, vint<1> b) { return {a.v == b.v}; }
inline vmask<1> operator<(vint<1> a, vint<1> b) { return {a.v < b.v}; }
inline vmask<1> operator>(vint<1> a, vint<1> b) { return {a.v > b.v}; }
inline vint<1> min(vint<1> a, vint<1> b) { return {b.v < a.v ? b.v : a.v}; }
inline vint<1> max(vint<1> a, vint<1> b) { return {b.v > a.v ? b.v : a.v}; }
template <int S>
inline vint<1> shift_left(vint<1> a) { return {static_cast<std::int32_t>(static_cast<std::uint32_t>(a.v) << S)}; }
// Arithmetic shift (floor division by 2^S).
template <int S>
inline vint<1> shift_right(vint<1> a) { return {a.v >> S}; }
// Nearest float (ties to even), exact below 2^24 in magnitude.
inline vfloat<1> to_float(vint<1> a) { return {static_cast<float>(a.v)}; }
// Toward zero; requires |a| < 2^31.
inline vint<1> truncate(vfloat<1> a) { return {static_cast<std::int32_t>(a.v)}; }
inline vint<1> as_int(vfloat<1> a) {
  std::int32_t i;
  std::memcpy(&i, &a.v, sizeof i);
  return {i};
}
inline vfloat<1> gather(const float* base, vint<1> i) { return {base[i.v]}; }
inline vint<1> gather(const std::int32_t* base, vint<1> i) { return {base[i.v]}; }
inline vfloat<1> gather(const float* base, vint<1> i, vmask<1> m) { return {m.v ? base[i.v] : 0.0f}; }
inline vint<1> gather(const std::int32_t* base, vint<1> i, vmask<1> m) { return {m.v ? base[i.v] : 0}; }
// base[i] of a byte table; the table must have 3 readable bytes after its last entry.
inline vint<1> gather_u8(const std::uint8_t* base, vint<1> i) { return {base[i.v]}; }
// Pixels r | g << 8 | b << 16 | a << 24 (each 0..255): RGBA bytes in memory order.
inline void store_rgba8(std::uint8_t* p, vint<1> r, vint<1> g, vint<1> b, vint<1> a) {
  const std::uint8_t px[4] = {std::uint8_t(r.v), std::uint8_t(g.v), std::uint8_t(b.v), std::uint8_t(a.v)};
  std::memcpy(p, px, sizeof px);
}
// Element-major store: p[c] = cols[c] for c < k (k <= 8), if m.
inline void store_transposed(float* p, std::size_t /*stride*/, const vfloat<1>* cols, int k, vmask<1> m) {
  if (!m.v) return;
  for (int c = 0; c < k; ++c) p[c] = cols[c].v;
}

// ---- width 8 (AVX2) --------------------------------------------------------------

#if defined(__AVX2__)

inline vint<8> operator-(vint<8> a, vint<8> b) { return {_mm256_sub_epi32(a.v, b.v)}; }
inline vint<8> operator&(vint<8> a, vint<8> b) { return {_mm256_and_si256(a.v, b.v)}; }
inline vmask<8> operator==(vint<8> a, vint<8> b) { return {_mm256_castsi256_ps(_mm256_cmpeq_epi32(a.v, b.v))}; }
inline vmask<8> operator<(vint<8> a, vint<8> b) { return {_mm256_castsi256_ps(_mm256_cmpgt_epi32(b.v, a.v))}; }
inline vmask<8> operator>(vint<8> a, vint<8> b) { return {_mm256_castsi256_ps(_mm256_cmpgt_epi32(a.v, b.v))}; }
inline vint<8> min(vint<8> a, vint<8> b) { return {_mm256_min_epi32(a.v, b.v)}; }
inline vint<8> max(vint<8> a, vint<8> b) { return {_mm256_max_epi32(a.v, b.v)}; }
template <int S>
inline vint<8> shift_left(vint<8> a) { return {_mm256_slli_epi32(a.v, S)}; }
template <int S>
inline vint<8> shift_right(vint<8> a) { return {_mm256_srai_epi32(a.v, S)}; }
inline vfloat<8> to_float(vint<8> a) { return {_mm256_cvtepi32_ps(a.v)}; }
inline vint<8> truncate(vfloat<8> a) { return {_mm256_cvttps_epi32(a.v)}; }
inline vint<8> as_int(vfloat<8> a) { return {_mm256_castps_si256(a.v)}; }
inline vfloat<8> gather(const float* base, vint<8> i) { return {_mm256_i32gather_ps(base, i.v, 4)}; }
inline vint<8> gather(const std::int32_t* base, vint<8> i) {
  return {_mm256_i32gather_epi32(reinterpret_cast<const int*>(base), i.v, 4)};
}
inline vfloat<8> gather(const float* base, vint<8> i, vmask<8> m) {
  return {_mm256_mask_i32gather_ps(_mm256_setzero_ps(), base, i.v, m.v, 4)};
}
inline vint<8> gather(const std::int32_t* base, vint<8> i, vmask<8> m) {
  return {_mm256_mask_i32gather_epi32(_mm256_setzero_si256(), reinterpret_cast<const int*>(base), i.v,
                                      _mm256_castps_si256(m.v), 4)};
}
inline vint<8> gather_u8(const std::uint8_t* base, vint<8> i) {
  const __m256i w = _mm256_i32gather_epi32(reinterpret_cast<const int*>(base), i.v, 1);
  return {_mm256_and_si256(w, _mm256_set1_epi32(0xff))};
}
inline void store_rgba8(std::uint8_t* p, vint<8> r, vint<8> g, vint<8> b, vint<8> a) {
  const __m256i px = _mm256_or_si256(_mm256_or_si256(r.v, _mm256_slli_epi32(g.v, 8)),
                                     _mm256_or_si256(_mm256_slli_epi32(b.v, 16), _mm256_slli_epi32(a.v, 24)));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), px);
}
// Element-major store of k <= 8 channel vectors: lane i's k floats go to p + i * stride
// (stride in floats), for the lanes in m; other memory is untouched. An 8 x 8 transpose,
// then one masked store per lane.
inline void store_transposed(float* p, std::size_t stride, const vfloat<8>* cols, int k, vmask<8> m) {
  __m256 c[8];
  for (int i = 0; i < 8; ++i) c[i] = i < k ? cols[i].v : _mm256_setzero_ps();
  const __m256 t0 = _mm256_unpacklo_ps(c[0], c[1]), t1 = _mm256_unpackhi_ps(c[0], c[1]);
  const __m256 t2 = _mm256_unpacklo_ps(c[2], c[3]), t3 = _mm256_unpackhi_ps(c[2], c[3]);
  const __m256 t4 = _mm256_unpacklo_ps(c[4], c[5]), t5 = _mm256_unpackhi_ps(c[4], c[5]);
  const __m256 t6 = _mm256_unpacklo_ps(c[6], c[7]), t7 = _mm256_unpackhi_ps(c[6], c[7]);
  const __m256 u0 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0)), u1 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 u2 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0)), u3 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 u4 = _mm256_shuffle_ps(t4, t6, _MM_SHUFFLE(1, 0, 1, 0)), u5 = _mm256_shuffle_ps(t4, t6, _MM_SHUFFLE(3, 2, 3, 2));
  const __m256 u6 = _mm256_shuffle_ps(t5, t7, _MM_SHUFFLE(1, 0, 1, 0)), u7 = _mm256_shuffle_ps(t5, t7, _MM_SHUFFLE(3, 2, 3, 2));
  // Row i holds lane i's channels 0..7.
  const __m256 row[8] = {_mm256_permute2f128_ps(u0, u4, 0x20), _mm256_permute2f128_ps(u1, u5, 0x20),
                         _mm256_permute2f128_ps(u2, u6, 0x20), _mm256_permute2f128_ps(u3, u7, 0x20),
                         _mm256_permute2f128_ps(u0, u4, 0x31), _mm256_permute2f128_ps(u1, u5, 0x31),
                         _mm256_permute2f128_ps(u2, u6, 0x31), _mm256_permute2f128_ps(u3, u7, 0x31)};
  const __m256i kmask = _mm256_cmpgt_epi32(_mm256_set1_epi32(k), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  for (unsigned b = bits(m); b != 0; b &= b - 1) {
    const int i = __builtin_ctz(b);
    _mm256_maskstore_ps(p + std::size_t(i) * stride, kmask, row[i]);
  }
}

#endif  // __AVX2__

}  // namespace gfxcore::GFXCORE_ISA::simd

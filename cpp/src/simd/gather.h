// Integer lane operations and gathers beyond vfloat.h's (which has +, -, *, &, |, ==, >,
// min, max, shift_right and as_int), for kernels that index memory per lane (texture
// fetches and the 8-bit encoding in the shading pass; draw-id compares in the resolve).
// Same contract as vfloat.h: every width gives bit-identical results. Indices are int32
// element offsets (callers keep their arrays below 2^31 elements).
#pragma once

#include "simd/vfloat.h"

#include <cstdint>
#include <cstring>

namespace gfxcore::GFXCORE_ISA::simd {

// ---- width 1 -------------------------------------------------------------------

inline vmask<1> operator<(vint<1> a, vint<1> b) { return {a.v < b.v}; }
// Nearest float (ties to even), exact below 2^24 in magnitude.
inline vfloat<1> to_float(vint<1> a) { return {static_cast<float>(a.v)}; }
// Toward zero; requires |a| < 2^31.
inline vint<1> truncate(vfloat<1> a) { return {static_cast<std::int32_t>(a.v)}; }
inline vfloat<1> gather(const float* base, vint<1> i) { return {base[i.v]}; }
inline vint<1> gather(const std::int32_t* base, vint<1> i) { return {base[i.v]}; }
// table[i] for i in [0, 16), a table of 16 int32 (in registers where the width can).
inline vint<1> lookup16(const std::int32_t* table, vint<1> i) { return {table[i.v]}; }
// base[i + c] for c = 0, 1, 2 per lane, into out[c]; base[i + 3] must be readable too.
inline void gather3_padded(const float* base, vint<1> i, vfloat<1> out[3]) {
  for (int c = 0; c < 3; ++c) out[c].v = base[i.v + c];
}
// Pixels r | g << 8 | b << 16 | a << 24 (each 0..255): RGBA bytes in memory order.
inline void store_rgba8(std::uint8_t* p, vint<1> r, vint<1> g, vint<1> b, vint<1> a) {
  const std::uint8_t px[4] = {std::uint8_t(r.v), std::uint8_t(g.v), std::uint8_t(b.v), std::uint8_t(a.v)};
  std::memcpy(p, px, sizeof px);
}
// store_rgba8 with a non-temporal store where the width has one (p 32-byte aligned).
inline void stream_rgba8(std::uint8_t* p, vint<1> r, vint<1> g, vint<1> b, vint<1> a) { store_rgba8(p, r, g, b, a); }
// ---- width 8 (AVX2) --------------------------------------------------------------

#if defined(__AVX2__)

inline vmask<8> operator<(vint<8> a, vint<8> b) { return {_mm256_castsi256_ps(_mm256_cmpgt_epi32(b.v, a.v))}; }
inline vfloat<8> to_float(vint<8> a) { return {_mm256_cvtepi32_ps(a.v)}; }
inline vint<8> truncate(vfloat<8> a) { return {_mm256_cvttps_epi32(a.v)}; }
inline vfloat<8> gather(const float* base, vint<8> i) { return {_mm256_i32gather_ps(base, i.v, 4)}; }
inline vint<8> gather(const std::int32_t* base, vint<8> i) {
  return {_mm256_i32gather_epi32(reinterpret_cast<const int*>(base), i.v, 4)};
}
// Two in-register permutes and a blend.
inline vint<8> lookup16(const std::int32_t* table, vint<8> i) {
  const __m256i lo = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(table));
  const __m256i hi = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(table + 8));
  return {_mm256_blendv_epi8(_mm256_permutevar8x32_epi32(lo, i.v), _mm256_permutevar8x32_epi32(hi, i.v),
                             _mm256_cmpgt_epi32(i.v, _mm256_set1_epi32(7)))};
}
// One 128-bit load per lane (its offset read back from memory) and a 4 x 4 transpose in
// each half, instead of three gathers (BM_shade_fullscreen on a Zen 3, 1 thread: 87.5 ->
// 80.6 ms, min of 4).
inline void gather3_padded(const float* base, vint<8> i, vfloat<8> out[3]) {
  alignas(32) std::int32_t at[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(at), i.v);
  __m256 e[4];
  for (int k = 0; k < 4; ++k)
    e[k] = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(base + at[k])), _mm_loadu_ps(base + at[k + 4]), 1);
  transpose3_of_4(e, out[0], out[1], out[2]);
}
inline void store_rgba8(std::uint8_t* p, vint<8> r, vint<8> g, vint<8> b, vint<8> a) {
  const __m256i px = _mm256_or_si256(_mm256_or_si256(r.v, _mm256_slli_epi32(g.v, 8)),
                                     _mm256_or_si256(_mm256_slli_epi32(b.v, 16), _mm256_slli_epi32(a.v, 24)));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), px);
}
inline void stream_rgba8(std::uint8_t* p, vint<8> r, vint<8> g, vint<8> b, vint<8> a) {
  const __m256i px = _mm256_or_si256(_mm256_or_si256(r.v, _mm256_slli_epi32(g.v, 8)),
                                     _mm256_or_si256(_mm256_slli_epi32(b.v, 16), _mm256_slli_epi32(a.v, 24)));
  _mm256_stream_si256(reinterpret_cast<__m256i*>(p), px);
}
#endif  // __AVX2__

}  // namespace gfxcore::GFXCORE_ISA::simd

// Width 16 in AVX-512 code: one zmm register per lane type and one instruction per
// operation, with width 8's predicates, operand orders and rounding (vfloat.h), so every
// lane is bit-identical to width 8's. Triples of floats load and store through two
// 8-lane halves. Only the operations the shading pass (shade_kernel.h) uses, directly
// and through simd/pair.h. Included only by the AVX-512 variant files (GFXCORE_ISA_AVX512
// and GFXCORE_AVX512_FLAGS, cmake/GfxcoreIsa.cmake).
#pragma once

#include "simd/gather.h"

#if defined(GFXCORE_ISA_AVX512)
#if !defined(__AVX512F__) || !defined(__AVX512VL__) || !defined(__AVX512DQ__) || !defined(__AVX512BW__)
#error "simd/wide16.h needs the AVX-512 flags (GFXCORE_AVX512_FLAGS)"
#endif

namespace gfxcore::GFXCORE_ISA::simd {

template <>
struct vmask<16> {
  __mmask16 v;
  friend vmask operator&(vmask a, vmask b) { return {__mmask16(a.v & b.v)}; }
  friend vmask operator|(vmask a, vmask b) { return {__mmask16(a.v | b.v)}; }
  friend vmask operator!(vmask a) { return {__mmask16(~a.v)}; }
  static vmask all() { return {__mmask16(0xffff)}; }
};
inline bool any(vmask<16> m) { return m.v != 0; }
inline int count(vmask<16> m) { return __builtin_popcount(unsigned(m.v)); }
inline unsigned bits(vmask<16> m) { return unsigned(m.v); }

template <>
struct vint<16> {
  __m512i v;
  static vint broadcast(std::int32_t x) { return {_mm512_set1_epi32(x)}; }
  static vint load(const std::int32_t* p) { return {_mm512_loadu_si512(p)}; }
  static vint lanes() { return {_mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15)}; }
  friend vint operator+(vint a, vint b) { return {_mm512_add_epi32(a.v, b.v)}; }
  friend vint operator*(vint a, vint b) { return {_mm512_mullo_epi32(a.v, b.v)}; }
  friend vint operator|(vint a, vint b) { return {_mm512_or_si512(a.v, b.v)}; }
  friend vint operator-(vint a, vint b) { return {_mm512_sub_epi32(a.v, b.v)}; }
  friend vint operator&(vint a, vint b) { return {_mm512_and_si512(a.v, b.v)}; }
  friend vmask<16> operator>(vint a, vint b) { return {_mm512_cmpgt_epi32_mask(a.v, b.v)}; }
  friend vmask<16> operator==(vint a, vint b) { return {_mm512_cmpeq_epi32_mask(a.v, b.v)}; }
  friend vmask<16> operator<(vint a, vint b) { return {_mm512_cmplt_epi32_mask(a.v, b.v)}; }
};
inline vint<16> min(vint<16> a, vint<16> b) { return {_mm512_min_epi32(a.v, b.v)}; }
inline vint<16> max(vint<16> a, vint<16> b) { return {_mm512_max_epi32(a.v, b.v)}; }
template <int k>
inline vint<16> shift_right(vint<16> a) { return {_mm512_srai_epi32(a.v, k)}; }
template <int k>
inline vint<16> shift_left(vint<16> a) { return {_mm512_slli_epi32(a.v, k)}; }
inline vmask<16> is_zero(vint<16> a) { return {_mm512_testn_epi32_mask(a.v, a.v)}; }
inline vmask<16> nonnegative(vint<16> a) { return {_mm512_cmpge_epi32_mask(a.v, _mm512_setzero_si512())}; }
template <>
inline vmask<16> lanes_below<16>(std::int32_t first, std::int32_t limit) {
  return {_mm512_cmpgt_epi32_mask(_mm512_set1_epi32(limit), _mm512_add_epi32(_mm512_set1_epi32(first), vint<16>::lanes().v))};
}
inline vint<16> select(vmask<16> m, vint<16> a, vint<16> b) { return {_mm512_mask_blend_epi32(m.v, b.v, a.v)}; }

template <>
struct vfloat<16> {
  static constexpr int width = 16;
  __m512 v;
  static vfloat broadcast(float x) { return {_mm512_set1_ps(x)}; }
  static vfloat load(const float* p) { return {_mm512_loadu_ps(p)}; }
  friend vfloat operator+(vfloat a, vfloat b) { return {_mm512_add_ps(a.v, b.v)}; }
  friend vfloat operator-(vfloat a, vfloat b) { return {_mm512_sub_ps(a.v, b.v)}; }
  friend vfloat operator*(vfloat a, vfloat b) { return {_mm512_mul_ps(a.v, b.v)}; }
  friend vfloat operator/(vfloat a, vfloat b) { return {_mm512_div_ps(a.v, b.v)}; }
  friend vmask<16> operator>(vfloat a, vfloat b) { return {_mm512_cmp_ps_mask(a.v, b.v, _CMP_GT_OQ)}; }
  friend vmask<16> operator<(vfloat a, vfloat b) { return {_mm512_cmp_ps_mask(a.v, b.v, _CMP_LT_OQ)}; }
  friend vmask<16> operator>=(vfloat a, vfloat b) { return {_mm512_cmp_ps_mask(a.v, b.v, _CMP_GE_OQ)}; }
  friend vmask<16> operator<=(vfloat a, vfloat b) { return {_mm512_cmp_ps_mask(a.v, b.v, _CMP_LE_OQ)}; }
  friend vmask<16> operator==(vfloat a, vfloat b) { return {_mm512_cmp_ps_mask(a.v, b.v, _CMP_EQ_OQ)}; }
  friend vmask<16> operator!=(vfloat a, vfloat b) { return {_mm512_cmp_ps_mask(a.v, b.v, _CMP_NEQ_UQ)}; }
};
// Width 8's operand order, so its NaN handling: min(a, b) = b < a ? b : a.
inline vfloat<16> min(vfloat<16> a, vfloat<16> b) { return {_mm512_min_ps(b.v, a.v)}; }
inline vfloat<16> max(vfloat<16> a, vfloat<16> b) { return {_mm512_max_ps(b.v, a.v)}; }
inline vfloat<16> sqrt(vfloat<16> a) { return {_mm512_sqrt_ps(a.v)}; }
// Rounded twice, never fused (vfloat.h).
inline vfloat<16> madd(vfloat<16> a, vfloat<16> b, vfloat<16> c) { return a * b + c; }
inline vfloat<16> select(vmask<16> m, vfloat<16> a, vfloat<16> b) { return {_mm512_mask_blend_ps(m.v, b.v, a.v)}; }
inline vfloat<16> as_float(vint<16> a) { return {_mm512_castsi512_ps(a.v)}; }
inline vint<16> as_int(vfloat<16> a) { return {_mm512_castps_si512(a.v)}; }
inline vfloat<16> to_float(vint<16> a) { return {_mm512_cvtepi32_ps(a.v)}; }
inline vint<16> truncate(vfloat<16> a) { return {_mm512_cvttps_epi32(a.v)}; }
inline vfloat<16> gather(const float* base, vint<16> i) { return {_mm512_i32gather_ps(i.v, base, 4)}; }
inline vint<16> gather(const std::int32_t* base, vint<16> i) { return {_mm512_i32gather_epi32(i.v, base, 4)}; }
inline vint<16> lookup16(const std::int32_t* table, vint<16> i) { return gather(table, i); }
// (AVX-512 keeps the gathers: the loads-and-transpose form was measured on AVX2 only.)
inline void gather3_padded(const float* base, vint<16> i, vfloat<16> out[3]) {
  for (int c = 0; c < 3; ++c) out[c] = gather(base + c, i);
}
inline void store(float* p, vfloat<16> a) { _mm512_storeu_ps(p, a.v); }
inline void store(std::int32_t* p, vint<16> a) { _mm512_storeu_si512(p, a.v); }
template <>
inline vfloat<16> load1<16>(const std::byte* p, std::size_t stride) {
  if (stride == sizeof(float)) return {_mm512_loadu_ps(p)};
  const __m512i offsets = _mm512_mullo_epi32(vint<16>::lanes().v, _mm512_set1_epi32(int(stride)));
  return {_mm512_i32gather_ps(offsets, p, 1)};
}
namespace wide16 {
inline vfloat<8> lo(vfloat<16> a) { return {_mm512_castps512_ps256(a.v)}; }
inline vfloat<8> hi(vfloat<16> a) { return {_mm512_extractf32x8_ps(a.v, 1)}; }
inline vfloat<16> join(vfloat<8> l, vfloat<8> h) { return {_mm512_insertf32x8(_mm512_castps256_ps512(l.v), h.v, 1)}; }
}  // namespace wide16
inline void load3(const std::byte* p, std::size_t stride, vfloat<16>& x, vfloat<16>& y, vfloat<16>& z) {
  if (stride == 3 * sizeof(float)) {
    vfloat<8> x0, y0, z0, x1, y1, z1;
    load3(p, stride, x0, y0, z0);
    load3(p + 8 * stride, stride, x1, y1, z1);
    x = wide16::join(x0, x1);
    y = wide16::join(y0, y1);
    z = wide16::join(z0, z1);
    return;
  }
  const __m512i offsets = _mm512_mullo_epi32(vint<16>::lanes().v, _mm512_set1_epi32(int(stride)));
  const float* f = reinterpret_cast<const float*>(p);
  x.v = _mm512_i32gather_ps(offsets, f + 0, 1);
  y.v = _mm512_i32gather_ps(offsets, f + 1, 1);
  z.v = _mm512_i32gather_ps(offsets, f + 2, 1);
}
// (AVX-512 keeps load3's gathers here: the 128-bit-load transpose was measured on AVX2
// only.)
inline void load3_padded(const std::byte* p, std::size_t stride, vfloat<16>& x, vfloat<16>& y, vfloat<16>& z) {
  load3(p, stride, x, y, z);
}
inline void store3(std::byte* p, std::size_t stride, vfloat<16> x, vfloat<16> y, vfloat<16> z) {
  using namespace wide16;
  store3(p, stride, lo(x), lo(y), lo(z));
  store3(p + 8 * stride, stride, hi(x), hi(y), hi(z));
}
// p 32-byte aligned: the hi half starts 96 bytes further, aligned too.
inline void stream3(float* p, vfloat<16> x, vfloat<16> y, vfloat<16> z) {
  using namespace wide16;
  stream3(p, lo(x), lo(y), lo(z));
  stream3(p + 24, hi(x), hi(y), hi(z));
}
inline __m512i rgba8(vint<16> r, vint<16> g, vint<16> b, vint<16> a) {
  return _mm512_or_si512(_mm512_or_si512(r.v, _mm512_slli_epi32(g.v, 8)),
                         _mm512_or_si512(_mm512_slli_epi32(b.v, 16), _mm512_slli_epi32(a.v, 24)));
}
inline void store_rgba8(std::uint8_t* p, vint<16> r, vint<16> g, vint<16> b, vint<16> a) { _mm512_storeu_si512(p, rgba8(r, g, b, a)); }
// p 32-byte aligned (not necessarily 64): two 32-byte streaming stores.
inline void stream_rgba8(std::uint8_t* p, vint<16> r, vint<16> g, vint<16> b, vint<16> a) {
  const __m512i px = rgba8(r, g, b, a);
  _mm256_stream_si256(reinterpret_cast<__m256i*>(p), _mm512_castsi512_si256(px));
  _mm256_stream_si256(reinterpret_cast<__m256i*>(p + 32), _mm512_extracti32x8_epi32(px, 1));
}
}  // namespace gfxcore::GFXCORE_ISA::simd

#endif  // GFXCORE_ISA_AVX512

// Width 2 H from two independent H-lane halves: H = 8 (ymm) in AVX2 code, so width 16;
// H = 16 (zmm, simd/wide16.h) in AVX-512 code, so width 32. Each lane type holds lo
// (lanes 0 to H - 1) and hi (lanes H to 2 H - 1), and every operation is the H-lane one
// applied to lo, then to hi. Nothing crosses between the halves, so a 2 H-lane kernel is
// two H-lane chains interleaved operation by operation (the out-of-order core overlaps
// them), and every lane rounds exactly as in width 8 (the contract of vfloat.h). Memory
// operations do lanes 0 to H - 1 at p and the rest H elements further. Only the
// operations the shading pass (shade_kernel.h) uses. Included only by files compiled
// with -mavx2 -mfma (and, for H = 16, the AVX-512 variant files: GFXCORE_ISA_AVX512, set
// by cmake/GfxcoreIsa.cmake, not the compiler's __AVX512F__, so that a build for a CPU
// with AVX-512 still gets an AVX2 variant that runs on CPUs without it).
#pragma once

#if defined(GFXCORE_ISA_AVX512)
#include "simd/wide16.h"
#endif
#include "simd/gather.h"

#if defined(__AVX2__)

namespace gfxcore::GFXCORE_ISA::simd {

#if defined(GFXCORE_ISA_AVX512)
inline constexpr int kHalf = 16;  // zmm registers (wide16.h)
#else
inline constexpr int kHalf = 8;  // ymm registers
#endif
inline constexpr int kPair = 2 * kHalf;

template <>
struct vmask<kPair> {
  vmask<kHalf> lo, hi;
  friend vmask operator&(vmask a, vmask b) { return {a.lo & b.lo, a.hi & b.hi}; }
  friend vmask operator|(vmask a, vmask b) { return {a.lo | b.lo, a.hi | b.hi}; }
  friend vmask operator!(vmask a) { return {!a.lo, !a.hi}; }
  static vmask all() { return {vmask<kHalf>::all(), vmask<kHalf>::all()}; }
};
inline bool any(vmask<kPair> m) { return any(m.lo | m.hi); }
inline int count(vmask<kPair> m) { return count(m.lo) + count(m.hi); }
inline unsigned bits(vmask<kPair> m) { return bits(m.lo) | bits(m.hi) << kHalf; }

template <>
struct vint<kPair> {
  vint<kHalf> lo, hi;
  static vint broadcast(std::int32_t x) { return {vint<kHalf>::broadcast(x), vint<kHalf>::broadcast(x)}; }
  static vint load(const std::int32_t* p) { return {vint<kHalf>::load(p), vint<kHalf>::load(p + kHalf)}; }
  static vint lanes() { return {vint<kHalf>::lanes(), vint<kHalf>::lanes() + vint<kHalf>::broadcast(kHalf)}; }
  friend vint operator+(vint a, vint b) { return {a.lo + b.lo, a.hi + b.hi}; }
  friend vint operator*(vint a, vint b) { return {a.lo * b.lo, a.hi * b.hi}; }
  friend vint operator|(vint a, vint b) { return {a.lo | b.lo, a.hi | b.hi}; }
  friend vint operator-(vint a, vint b) { return {a.lo - b.lo, a.hi - b.hi}; }
  friend vint operator&(vint a, vint b) { return {a.lo & b.lo, a.hi & b.hi}; }
  friend vmask<kPair> operator>(vint a, vint b) { return {a.lo > b.lo, a.hi > b.hi}; }
  friend vmask<kPair> operator==(vint a, vint b) { return {a.lo == b.lo, a.hi == b.hi}; }
  friend vmask<kPair> operator<(vint a, vint b) { return {a.lo < b.lo, a.hi < b.hi}; }
};
inline vint<kPair> min(vint<kPair> a, vint<kPair> b) { return {min(a.lo, b.lo), min(a.hi, b.hi)}; }
inline vint<kPair> max(vint<kPair> a, vint<kPair> b) { return {max(a.lo, b.lo), max(a.hi, b.hi)}; }
template <int k>
inline vint<kPair> shift_right(vint<kPair> a) { return {shift_right<k>(a.lo), shift_right<k>(a.hi)}; }
template <int k>
inline vint<kPair> shift_left(vint<kPair> a) { return {shift_left<k>(a.lo), shift_left<k>(a.hi)}; }
inline vmask<kPair> is_zero(vint<kPair> a) { return {is_zero(a.lo), is_zero(a.hi)}; }
inline vmask<kPair> nonnegative(vint<kPair> a) { return {nonnegative(a.lo), nonnegative(a.hi)}; }
template <>
inline vmask<kPair> lanes_below<kPair>(std::int32_t first, std::int32_t limit) {
  return {lanes_below<kHalf>(first, limit), lanes_below<kHalf>(first + kHalf, limit)};
}
inline vint<kPair> select(vmask<kPair> m, vint<kPair> a, vint<kPair> b) {
  return {select(m.lo, a.lo, b.lo), select(m.hi, a.hi, b.hi)};
}

template <>
struct vfloat<kPair> {
  static constexpr int width = kPair;
  vfloat<kHalf> lo, hi;

  static vfloat broadcast(float x) { return {vfloat<kHalf>::broadcast(x), vfloat<kHalf>::broadcast(x)}; }
  static vfloat load(const float* p) { return {vfloat<kHalf>::load(p), vfloat<kHalf>::load(p + kHalf)}; }
  friend vfloat operator+(vfloat a, vfloat b) { return {a.lo + b.lo, a.hi + b.hi}; }
  friend vfloat operator-(vfloat a, vfloat b) { return {a.lo - b.lo, a.hi - b.hi}; }
  friend vfloat operator*(vfloat a, vfloat b) { return {a.lo * b.lo, a.hi * b.hi}; }
  friend vfloat operator/(vfloat a, vfloat b) { return {a.lo / b.lo, a.hi / b.hi}; }
  friend vmask<kPair> operator>(vfloat a, vfloat b) { return {a.lo > b.lo, a.hi > b.hi}; }
  friend vmask<kPair> operator<(vfloat a, vfloat b) { return {a.lo < b.lo, a.hi < b.hi}; }
  friend vmask<kPair> operator>=(vfloat a, vfloat b) { return {a.lo >= b.lo, a.hi >= b.hi}; }
  friend vmask<kPair> operator<=(vfloat a, vfloat b) { return {a.lo <= b.lo, a.hi <= b.hi}; }
  friend vmask<kPair> operator==(vfloat a, vfloat b) { return {a.lo == b.lo, a.hi == b.hi}; }
  friend vmask<kPair> operator!=(vfloat a, vfloat b) { return {a.lo != b.lo, a.hi != b.hi}; }
};

inline vfloat<kPair> min(vfloat<kPair> a, vfloat<kPair> b) { return {min(a.lo, b.lo), min(a.hi, b.hi)}; }
inline vfloat<kPair> max(vfloat<kPair> a, vfloat<kPair> b) { return {max(a.lo, b.lo), max(a.hi, b.hi)}; }
inline vfloat<kPair> sqrt(vfloat<kPair> a) { return {sqrt(a.lo), sqrt(a.hi)}; }
inline vfloat<kPair> madd(vfloat<kPair> a, vfloat<kPair> b, vfloat<kPair> c) {
  return {madd(a.lo, b.lo, c.lo), madd(a.hi, b.hi, c.hi)};
}
inline vfloat<kPair> select(vmask<kPair> m, vfloat<kPair> a, vfloat<kPair> b) {
  return {select(m.lo, a.lo, b.lo), select(m.hi, a.hi, b.hi)};
}
inline vfloat<kPair> as_float(vint<kPair> a) { return {as_float(a.lo), as_float(a.hi)}; }
inline vint<kPair> as_int(vfloat<kPair> a) { return {as_int(a.lo), as_int(a.hi)}; }
inline vfloat<kPair> to_float(vint<kPair> a) { return {to_float(a.lo), to_float(a.hi)}; }
inline vint<kPair> truncate(vfloat<kPair> a) { return {truncate(a.lo), truncate(a.hi)}; }
inline vfloat<kPair> gather(const float* base, vint<kPair> i) { return {gather(base, i.lo), gather(base, i.hi)}; }
inline vint<kPair> gather(const std::int32_t* base, vint<kPair> i) { return {gather(base, i.lo), gather(base, i.hi)}; }
inline vint<kPair> lookup16(const std::int32_t* table, vint<kPair> i) {
  return {lookup16(table, i.lo), lookup16(table, i.hi)};
}
inline void gather3_padded(const float* base, vint<kPair> i, vfloat<kPair> out[3]) {
  vfloat<kHalf> lo[3], hi[3];
  gather3_padded(base, i.lo, lo);
  gather3_padded(base, i.hi, hi);
  for (int c = 0; c < 3; ++c) out[c] = {lo[c], hi[c]};
}

inline void store(float* p, vfloat<kPair> a) {
  store(p, a.lo);
  store(p + kHalf, a.hi);
}
inline void store(std::int32_t* p, vint<kPair> a) {
  store(p, a.lo);
  store(p + kHalf, a.hi);
}
template <>
inline vfloat<kPair> load1<kPair>(const std::byte* p, std::size_t stride) {
  return {load1<kHalf>(p, stride), load1<kHalf>(p + kHalf * stride, stride)};
}
inline void load3(const std::byte* p, std::size_t stride, vfloat<kPair>& x, vfloat<kPair>& y, vfloat<kPair>& z) {
  load3(p, stride, x.lo, y.lo, z.lo);
  load3(p + kHalf * stride, stride, x.hi, y.hi, z.hi);
}
inline void load3_padded(const std::byte* p, std::size_t stride, vfloat<kPair>& x, vfloat<kPair>& y, vfloat<kPair>& z) {
  load3_padded(p, stride, x.lo, y.lo, z.lo);
  load3_padded(p + kHalf * stride, stride, x.hi, y.hi, z.hi);
}
inline void store3(std::byte* p, std::size_t stride, vfloat<kPair> x, vfloat<kPair> y, vfloat<kPair> z) {
  store3(p, stride, x.lo, y.lo, z.lo);
  store3(p + kHalf * stride, stride, x.hi, y.hi, z.hi);
}
// p 32-byte aligned: the hi half starts 12 kHalf bytes further, aligned too.
inline void stream3(float* p, vfloat<kPair> x, vfloat<kPair> y, vfloat<kPair> z) {
  stream3(p, x.lo, y.lo, z.lo);
  stream3(p + 3 * kHalf, x.hi, y.hi, z.hi);
}
inline void store_rgba8(std::uint8_t* p, vint<kPair> r, vint<kPair> g, vint<kPair> b, vint<kPair> a) {
  store_rgba8(p, r.lo, g.lo, b.lo, a.lo);
  store_rgba8(p + 4 * kHalf, r.hi, g.hi, b.hi, a.hi);
}
inline void stream_rgba8(std::uint8_t* p, vint<kPair> r, vint<kPair> g, vint<kPair> b, vint<kPair> a) {
  stream_rgba8(p, r.lo, g.lo, b.lo, a.lo);
  stream_rgba8(p + 4 * kHalf, r.hi, g.hi, b.hi, a.hi);
}

}  // namespace gfxcore::GFXCORE_ISA::simd

#endif  // __AVX2__

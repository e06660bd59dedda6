// Width 16 in AVX2 code: each lane type holds two independent 8-lane halves, lo (lanes
// 0-7) and hi (lanes 8-15), and every operation is the 8-lane one applied to lo, then
// to hi. Nothing crosses between the halves, so a 16-lane kernel is two 8-lane chains
// interleaved operation by operation (the out-of-order core overlaps them), and every
// lane rounds exactly as in width 8 (the contract of vfloat.h). Memory operations do
// lanes 0-7 at p and lanes 8-15 eight elements further. Only the operations the shading
// pass (shade_kernel.h) uses. Included only by files compiled with -mavx2 -mfma.
#pragma once

#include "simd/gather.h"

#if defined(__AVX2__)

namespace gfxcore::GFXCORE_ISA::simd {

template <>
struct vmask<16> {
  vmask<8> lo, hi;
  friend vmask operator&(vmask a, vmask b) { return {a.lo & b.lo, a.hi & b.hi}; }
  friend vmask operator|(vmask a, vmask b) { return {a.lo | b.lo, a.hi | b.hi}; }
  friend vmask operator!(vmask a) { return {!a.lo, !a.hi}; }
  static vmask all() { return {vmask<8>::all(), vmask<8>::all()}; }
};
inline bool any(vmask<16> m) { return any(m.lo | m.hi); }
inline int count(vmask<16> m) { return count(m.lo) + count(m.hi); }
inline unsigned bits(vmask<16> m) { return bits(m.lo) | bits(m.hi) << 8; }

template <>
struct vint<16> {
  vint<8> lo, hi;
  static vint broadcast(std::int32_t x) { return {vint<8>::broadcast(x), vint<8>::broadcast(x)}; }
  static vint load(const std::int32_t* p) { return {vint<8>::load(p), vint<8>::load(p + 8)}; }
  static vint lanes() { return {vint<8>::lanes(), vint<8>::lanes() + vint<8>::broadcast(8)}; }
  friend vint operator+(vint a, vint b) { return {a.lo + b.lo, a.hi + b.hi}; }
  friend vint operator*(vint a, vint b) { return {a.lo * b.lo, a.hi * b.hi}; }
  friend vint operator|(vint a, vint b) { return {a.lo | b.lo, a.hi | b.hi}; }
  friend vint operator-(vint a, vint b) { return {a.lo - b.lo, a.hi - b.hi}; }
  friend vint operator&(vint a, vint b) { return {a.lo & b.lo, a.hi & b.hi}; }
  friend vmask<16> operator>(vint a, vint b) { return {a.lo > b.lo, a.hi > b.hi}; }
  friend vmask<16> operator==(vint a, vint b) { return {a.lo == b.lo, a.hi == b.hi}; }
  friend vmask<16> operator<(vint a, vint b) { return {a.lo < b.lo, a.hi < b.hi}; }
};
inline vint<16> min(vint<16> a, vint<16> b) { return {min(a.lo, b.lo), min(a.hi, b.hi)}; }
inline vint<16> max(vint<16> a, vint<16> b) { return {max(a.lo, b.lo), max(a.hi, b.hi)}; }
template <int k>
inline vint<16> shift_right(vint<16> a) { return {shift_right<k>(a.lo), shift_right<k>(a.hi)}; }
template <int k>
inline vint<16> shift_left(vint<16> a) { return {shift_left<k>(a.lo), shift_left<k>(a.hi)}; }
inline vmask<16> is_zero(vint<16> a) { return {is_zero(a.lo), is_zero(a.hi)}; }
inline vmask<16> nonnegative(vint<16> a) { return {nonnegative(a.lo), nonnegative(a.hi)}; }
template <>
inline vmask<16> lanes_below<16>(std::int32_t first, std::int32_t limit) {
  return {lanes_below<8>(first, limit), lanes_below<8>(first + 8, limit)};
}
inline vint<16> select(vmask<16> m, vint<16> a, vint<16> b) {
  return {select(m.lo, a.lo, b.lo), select(m.hi, a.hi, b.hi)};
}

template <>
struct vfloat<16> {
  static constexpr int width = 16;
  vfloat<8> lo, hi;

  static vfloat broadcast(float x) { return {vfloat<8>::broadcast(x), vfloat<8>::broadcast(x)}; }
  static vfloat load(const float* p) { return {vfloat<8>::load(p), vfloat<8>::load(p + 8)}; }
  friend vfloat operator+(vfloat a, vfloat b) { return {a.lo + b.lo, a.hi + b.hi}; }
  friend vfloat operator-(vfloat a, vfloat b) { return {a.lo - b.lo, a.hi - b.hi}; }
  friend vfloat operator*(vfloat a, vfloat b) { return {a.lo * b.lo, a.hi * b.hi}; }
  friend vfloat operator/(vfloat a, vfloat b) { return {a.lo / b.lo, a.hi / b.hi}; }
  friend vmask<16> operator>(vfloat a, vfloat b) { return {a.lo > b.lo, a.hi > b.hi}; }
  friend vmask<16> operator<(vfloat a, vfloat b) { return {a.lo < b.lo, a.hi < b.hi}; }
  friend vmask<16> operator>=(vfloat a, vfloat b) { return {a.lo >= b.lo, a.hi >= b.hi}; }
  friend vmask<16> operator<=(vfloat a, vfloat b) { return {a.lo <= b.lo, a.hi <= b.hi}; }
  friend vmask<16> operator==(vfloat a, vfloat b) { return {a.lo == b.lo, a.hi == b.hi}; }
  friend vmask<16> operator!=(vfloat a, vfloat b) { return {a.lo != b.lo, a.hi != b.hi}; }
};

inline vfloat<16> min(vfloat<16> a, vfloat<16> b) { return {min(a.lo, b.lo), min(a.hi, b.hi)}; }
inline vfloat<16> max(vfloat<16> a, vfloat<16> b) { return {max(a.lo, b.lo), max(a.hi, b.hi)}; }
inline vfloat<16> sqrt(vfloat<16> a) { return {sqrt(a.lo), sqrt(a.hi)}; }
inline vfloat<16> madd(vfloat<16> a, vfloat<16> b, vfloat<16> c) {
  return {madd(a.lo, b.lo, c.lo), madd(a.hi, b.hi, c.hi)};
}
inline vfloat<16> select(vmask<16> m, vfloat<16> a, vfloat<16> b) {
  return {select(m.lo, a.lo, b.lo), select(m.hi, a.hi, b.hi)};
}
inline vfloat<16> as_float(vint<16> a) { return {as_float(a.lo), as_float(a.hi)}; }
inline vint<16> as_int(vfloat<16> a) { return {as_int(a.lo), as_int(a.hi)}; }
inline vfloat<16> to_float(vint<16> a) { return {to_float(a.lo), to_float(a.hi)}; }
inline vint<16> truncate(vfloat<16> a) { return {truncate(a.lo), truncate(a.hi)}; }
inline vfloat<16> gather(const float* base, vint<16> i) { return {gather(base, i.lo), gather(base, i.hi)}; }
inline vint<16> gather(const std::int32_t* base, vint<16> i) { return {gather(base, i.lo), gather(base, i.hi)}; }

inline void store(float* p, vfloat<16> a) {
  store(p, a.lo);
  store(p + 8, a.hi);
}
inline void store(std::int32_t* p, vint<16> a) {
  store(p, a.lo);
  store(p + 8, a.hi);
}
template <>
inline vfloat<16> load1<16>(const std::byte* p, std::size_t stride) {
  return {load1<8>(p, stride), load1<8>(p + 8 * stride, stride)};
}
inline void load3(const std::byte* p, std::size_t stride, vfloat<16>& x, vfloat<16>& y, vfloat<16>& z) {
  load3(p, stride, x.lo, y.lo, z.lo);
  load3(p + 8 * stride, stride, x.hi, y.hi, z.hi);
}
inline void store3(std::byte* p, std::size_t stride, vfloat<16> x, vfloat<16> y, vfloat<16> z) {
  store3(p, stride, x.lo, y.lo, z.lo);
  store3(p + 8 * stride, stride, x.hi, y.hi, z.hi);
}
// p 32-byte aligned: the hi half starts 96 bytes further, aligned too.
inline void stream3(float* p, vfloat<16> x, vfloat<16> y, vfloat<16> z) {
  stream3(p, x.lo, y.lo, z.lo);
  stream3(p + 24, x.hi, y.hi, z.hi);
}
inline void store_rgba8(std::uint8_t* p, vint<16> r, vint<16> g, vint<16> b, vint<16> a) {
  store_rgba8(p, r.lo, g.lo, b.lo, a.lo);
  store_rgba8(p + 32, r.hi, g.hi, b.hi, a.hi);
}
inline void stream_rgba8(std::uint8_t* p, vint<16> r, vint<16> g, vint<16> b, vint<16> a) {
  stream_rgba8(p, r.lo, g.lo, b.lo, a.lo);
  stream_rgba8(p + 32, r.hi, g.hi, b.hi, a.hi);
}

}  // namespace gfxcore::GFXCORE_ISA::simd

#endif  // __AVX2__

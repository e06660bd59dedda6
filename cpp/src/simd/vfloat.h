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
#include <cstdint>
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
  friend vmask operator&(vmask a, vmask b) { return {a.v && b.v}; }
  friend vmask operator|(vmask a, vmask b) { return {a.v || b.v}; }
  friend vmask operator!(vmask a) { return {!a.v}; }
  static vmask all() { return {true}; }
};
inline bool any(vmask<1> m) { return m.v; }
inline int count(vmask<1> m) { return m.v ? 1 : 0; }
// Bit i set for lane i.
inline unsigned bits(vmask<1> m) { return m.v ? 1u : 0u; }

template <int W>
struct vint;

// 32-bit signed integer lanes (wrap-around arithmetic is never relied on).
template <>
struct vint<1> {
  std::int32_t v;
  static vint broadcast(std::int32_t x) { return {x}; }
  static vint load(const std::int32_t* p) { return {*p}; }
  // Lane indices 0, 1, ..., width - 1.
  static vint lanes() { return {0}; }
  friend vint operator+(vint a, vint b) { return {a.v + b.v}; }
  friend vint operator*(vint a, vint b) { return {a.v * b.v}; }
  friend vint operator|(vint a, vint b) { return {a.v | b.v}; }
  friend vint operator-(vint a, vint b) { return {a.v - b.v}; }
  friend vint operator&(vint a, vint b) { return {a.v & b.v}; }
  friend vmask<1> operator>(vint a, vint b) { return {a.v > b.v}; }
  friend vmask<1> operator==(vint a, vint b) { return {a.v == b.v}; }
};
// Lanes whose value is >= 0, and lanes whose value is 0.
inline vmask<1> nonnegative(vint<1> a) { return {a.v >= 0}; }
inline vint<1> min(vint<1> a, vint<1> b) { return {a.v < b.v ? a.v : b.v}; }
inline vint<1> max(vint<1> a, vint<1> b) { return {a.v > b.v ? a.v : b.v}; }
// Arithmetic shift right: floor division by 2^k.
template <int k>
inline vint<1> shift_right(vint<1> a) { return {a.v >> k}; }
// Shift left, bits shifted out dropped (two's complement wrap, as the vector lanes do).
template <int k>
inline vint<1> shift_left(vint<1> a) {
  return {static_cast<std::int32_t>(static_cast<std::uint32_t>(a.v) << k)};
}
// The word pair (base[2 idx], base[2 idx + 1]) per lane into first and second, for idx
// in [0, 2^31) (the AVX2 gather's indices are signed 32-bit).
inline void gather_pairs(const std::int32_t* base, vint<1> idx, vint<1>& first, vint<1>& second) {
  const std::size_t at = 2 * std::size_t(static_cast<std::uint32_t>(idx.v));
  first.v = base[at];
  second.v = base[at + 1];
}
// The exact sign of a b - c d for |a|, |b|, |c|, |d| < 2^26: lanes where it is > 0 and < 0.
inline void cross_sign(vint<1> a, vint<1> b, vint<1> c, vint<1> d, vmask<1>& positive, vmask<1>& negative) {
  const std::int64_t r = std::int64_t(a.v) * b.v - std::int64_t(c.v) * d.v;
  positive = {r > 0};
  negative = {r < 0};
}
inline vmask<1> is_zero(vint<1> a) { return {a.v == 0}; }
// Lanes i with first + i < limit.
template <int W>
vmask<W> lanes_below(std::int32_t first, std::int32_t limit);
template <>
inline vmask<1> lanes_below<1>(std::int32_t first, std::int32_t limit) { return {first < limit}; }
inline vint<1> select(vmask<1> m, vint<1> a, vint<1> b) { return m.v ? a : b; }

// Stream compaction: the lanes of a mask, in order, stored contiguously. store(p, a)
// writes the selected lanes of a to p[0, count()), and may write up to W words (the
// destination must have room for W).
template <int W>
struct Compress;
template <>
struct Compress<1> {
  bool on;
  explicit Compress(vmask<1> m) : on(m.v) {}
  int count() const { return on ? 1 : 0; }
  void store(std::int32_t* p, vint<1> a) const { *p = a.v; }
};

template <>
struct vfloat<1> {
  static constexpr int width = 1;
  float v;

  static vfloat broadcast(float x) { return {x}; }
  static vfloat load(const float* p) { return {*p}; }
  friend vfloat operator+(vfloat a, vfloat b) { return {a.v + b.v}; }
  friend vfloat operator-(vfloat a, vfloat b) { return {a.v - b.v}; }
  friend vfloat operator*(vfloat a, vfloat b) { return {a.v * b.v}; }
  friend vfloat operator/(vfloat a, vfloat b) { return {a.v / b.v}; }
  friend vmask<1> operator>(vfloat a, vfloat b) { return {a.v > b.v}; }
  friend vmask<1> operator<(vfloat a, vfloat b) { return {a.v < b.v}; }
  friend vmask<1> operator>=(vfloat a, vfloat b) { return {a.v >= b.v}; }
  friend vmask<1> operator<=(vfloat a, vfloat b) { return {a.v <= b.v}; }
  friend vmask<1> operator==(vfloat a, vfloat b) { return {a.v == b.v}; }
  friend vmask<1> operator!=(vfloat a, vfloat b) { return {a.v != b.v}; }
  static vfloat lanes() { return {0.0f}; }
};

// Nearest integer, ties to even (the default rounding mode); outside the int32 range
// (and for NaN) the result is INT32_MIN in every width, as cvtps2dq gives.
inline vint<1> round_to_int(vfloat<1> a) {
  if (!(std::fabs(a.v) < 2147483520.0f)) return {std::numeric_limits<std::int32_t>::min()};
  return {static_cast<std::int32_t>(std::nearbyint(a.v))};
}
// `bit` in the lanes where m is false, else 0.
inline vint<1> bit_unless(vmask<1> m, std::int32_t bit) { return {m.v ? 0 : bit}; }
inline vfloat<1> min(vfloat<1> a, vfloat<1> b) { return {b.v < a.v ? b.v : a.v}; }
inline vfloat<1> max(vfloat<1> a, vfloat<1> b) { return {b.v > a.v ? b.v : a.v}; }
inline vfloat<1> sqrt(vfloat<1> a) { return {std::sqrt(a.v)}; }
inline float reduce_min(vfloat<1> a) { return a.v; }
// The mask whose lane i is bit i of `b`.
template <int W>
vmask<W> from_bits(unsigned b);
template <>
inline vmask<1> from_bits<1>(unsigned b) { return {(b & 1u) != 0}; }
// Bit i set when lane i has its sign bit set (-0.0 and -inf included).
inline unsigned sign_bits(vfloat<1> a) { return std::signbit(a.v) ? 1u : 0u; }
inline float reduce_max(vfloat<1> a) { return a.v; }

inline vfloat<1> madd(vfloat<1> a, vfloat<1> b, vfloat<1> c) { return a * b + c; }
inline vfloat<1> select(vmask<1> m, vfloat<1> a, vfloat<1> b) { return m.v ? a : b; }

// Contiguous lanes at p; lanes outside `valid` are neither read nor written.
inline vfloat<1> load(const float* p, vmask<1> valid) { return {valid.v ? *p : 0.0f}; }
inline vint<1> load(const std::int32_t* p, vmask<1> valid) { return {valid.v ? *p : 0}; }
inline void store(float* p, vfloat<1> a, vmask<1> valid) {
  if (valid.v) *p = a.v;
}
inline void store(std::int32_t* p, vint<1> a, vmask<1> valid) {
  if (valid.v) *p = a.v;
}
// Reinterprets integer lanes as float lanes (bit for bit), to store them with store4.
inline vfloat<1> as_float(vint<1> a) {
  float f;
  std::memcpy(&f, &a.v, sizeof f);
  return {f};
}
inline vint<1> as_int(vfloat<1> a) {
  std::int32_t i;
  std::memcpy(&i, &a.v, sizeof i);
  return {i};
}

// Pairs (a_i, b_i) at p[2 i], p[2 i + 1], every lane.
inline void store_pairs(float* p, vfloat<1> a, vfloat<1> b) {
  p[0] = a.v;
  p[1] = b.v;
}
// Pairs (a_i, b_i) at p[2 i], p[2 i + 1] for the lanes in `m` (`full`: all W lanes
// are inside the buffer).
inline void store_pairs(float* p, vfloat<1> a, vfloat<1> b, vmask<1> m, bool /*full*/) {
  if (m.v) {
    p[0] = a.v;
    p[1] = b.v;
  }
}

// All lanes (vfloat<W>::load and vint<W>::load read W contiguous values).
inline void store(float* p, vfloat<1> a) { *p = a.v; }
// The first k lanes (k in 0..W) with plain stores: see the 8-lane version.
inline void store_first(float* p, vfloat<1> a, int k) {
  if (k > 0) *p = a.v;
}
inline void store(std::int32_t* p, vint<1> a) { *p = a.v; }

// Three consecutive floats at `p`, for `count` = 1 element.
inline void load3(const std::byte* p, std::size_t /*stride*/, vfloat<1>& x, vfloat<1>& y,
                  vfloat<1>& z) {
  float f[3];
  std::memcpy(f, p, sizeof f);
  x.v = f[0];
  y.v = f[1];
  z.v = f[2];
}
// load3 where a fourth float after each element's three may be read (see the 8-lane one).
inline void load3_padded(const std::byte* p, std::size_t stride, vfloat<1>& x, vfloat<1>& y, vfloat<1>& z) {
  load3(p, stride, x, y, z);
}
inline void store3(std::byte* p, std::size_t /*stride*/, vfloat<1> x, vfloat<1> y, vfloat<1> z) {
  const float f[3] = {x.v, y.v, z.v};
  std::memcpy(p, f, sizeof f);
}
// store3 of packed triples with non-temporal stores where the width has them (p 32-byte
// aligned); the caller fences (_mm_sfence) before other threads read them.
inline void stream3(float* p, vfloat<1> x, vfloat<1> y, vfloat<1> z) {
  store3(reinterpret_cast<std::byte*>(p), 3 * sizeof(float), x, y, z);
}

// One float per element, `stride` bytes apart (stride 0 repeats the first).
template <int W>
vfloat<W> load1(const std::byte* p, std::size_t stride);
template <>
inline vfloat<1> load1<1>(const std::byte* p, std::size_t /*stride*/) {
  float f;
  std::memcpy(&f, p, sizeof f);
  return {f};
}

inline void load4(const std::byte* p, std::size_t /*stride*/, vfloat<1>& x, vfloat<1>& y, vfloat<1>& z,
                  vfloat<1>& w) {
  float f[4];
  std::memcpy(f, p, sizeof f);
  x.v = f[0];
  y.v = f[1];
  z.v = f[2];
  w.v = f[3];
}
inline void store4(std::byte* p, vfloat<1> x, vfloat<1> y, vfloat<1> z, vfloat<1> w) {
  const float f[4] = {x.v, y.v, z.v, w.v};
  std::memcpy(p, f, sizeof f);
}

// Double lanes (vdouble<1> and, in AVX2 code, vdouble<4>): the same rounding in every width.
template <int W>
struct vdouble;
template <>
struct vdouble<1> {
  double v;
  static vdouble broadcast(double x) { return {x}; }
  static vdouble load(const double* p) { return {*p}; }
  // Lanes from W int32 at p (exact).
  static vdouble load_int(const std::int32_t* p) { return {double(*p)}; }
  friend vdouble operator+(vdouble a, vdouble b) { return {a.v + b.v}; }
  friend vdouble operator-(vdouble a, vdouble b) { return {a.v - b.v}; }
  friend vdouble operator*(vdouble a, vdouble b) { return {a.v * b.v}; }
  friend vdouble operator/(vdouble a, vdouble b) { return {a.v / b.v}; }
};
// Each lane rounded to float.
inline void store_float(float* p, vdouble<1> a) { *p = static_cast<float>(a.v); }
// Lane l from the 4-float element base + 4 idx[l], its components widened (exactly) to
// x, y, z, w.
inline void load4_indexed(const float* base, const std::uint32_t* idx, vdouble<1>& x, vdouble<1>& y, vdouble<1>& z,
                          vdouble<1>& w) {
  const float* e = base + 4 * std::size_t(idx[0]);
  x.v = e[0];
  y.v = e[1];
  z.v = e[2];
  w.v = e[3];
}
inline vdouble<1> min(vdouble<1> a, vdouble<1> b) { return {b.v < a.v ? b.v : a.v}; }
inline vdouble<1> max(vdouble<1> a, vdouble<1> b) { return {b.v > a.v ? b.v : a.v}; }
inline vdouble<1> floor(vdouble<1> a) { return {std::floor(a.v)}; }
// Lanes holding integers: as int32 (|a| < 2^31), as int64 (|a| < 2^51).
inline void store_int(std::int32_t* p, vdouble<1> a) { *p = static_cast<std::int32_t>(a.v); }
inline void store_int64(std::int64_t* p, vdouble<1> a) { *p = static_cast<std::int64_t>(a.v); }
// Bit i set for the lanes that are finite and non-zero.
inline unsigned finite_nonzero_bits(vdouble<1> a) { return (a.v != 0.0 && a.v - a.v == 0.0) ? 1u : 0u; }
// Bit i set for the lanes that are finite.
inline unsigned finite_bits(vdouble<1> a) { return a.v - a.v == 0.0 ? 1u : 0u; }

// ---- width 8 (AVX2) --------------------------------------------------------------

#if defined(__AVX2__)

// All-ones or all-zeros per lane, as float bits (what blendv and movemask read).
template <>
struct vmask<8> {
  __m256 v;
  friend vmask operator&(vmask a, vmask b) { return {_mm256_and_ps(a.v, b.v)}; }
  friend vmask operator|(vmask a, vmask b) { return {_mm256_or_ps(a.v, b.v)}; }
  friend vmask operator!(vmask a) { return {_mm256_xor_ps(a.v, all().v)}; }
  static vmask all() { return {_mm256_castsi256_ps(_mm256_set1_epi32(-1))}; }
};
inline bool any(vmask<8> m) { return _mm256_movemask_ps(m.v) != 0; }
inline int count(vmask<8> m) { return __builtin_popcount(static_cast<unsigned>(_mm256_movemask_ps(m.v))); }
inline unsigned bits(vmask<8> m) { return static_cast<unsigned>(_mm256_movemask_ps(m.v)); }

template <>
struct vint<8> {
  __m256i v;
  static vint broadcast(std::int32_t x) { return {_mm256_set1_epi32(x)}; }
  static vint load(const std::int32_t* p) { return {_mm256_loadu_si256(reinterpret_cast<const __m256i*>(p))}; }
  static vint lanes() { return {_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7)}; }
  friend vint operator+(vint a, vint b) { return {_mm256_add_epi32(a.v, b.v)}; }
  friend vint operator*(vint a, vint b) { return {_mm256_mullo_epi32(a.v, b.v)}; }
  friend vint operator|(vint a, vint b) { return {_mm256_or_si256(a.v, b.v)}; }
  friend vint operator-(vint a, vint b) { return {_mm256_sub_epi32(a.v, b.v)}; }
  friend vint operator&(vint a, vint b) { return {_mm256_and_si256(a.v, b.v)}; }
  friend vmask<8> operator>(vint a, vint b) { return {_mm256_castsi256_ps(_mm256_cmpgt_epi32(a.v, b.v))}; }
  friend vmask<8> operator==(vint a, vint b) { return {_mm256_castsi256_ps(_mm256_cmpeq_epi32(a.v, b.v))}; }
};
inline vint<8> min(vint<8> a, vint<8> b) { return {_mm256_min_epi32(a.v, b.v)}; }
inline vint<8> max(vint<8> a, vint<8> b) { return {_mm256_max_epi32(a.v, b.v)}; }
template <int k>
inline vint<8> shift_right(vint<8> a) { return {_mm256_srai_epi32(a.v, k)}; }
template <int k>
inline vint<8> shift_left(vint<8> a) { return {_mm256_slli_epi32(a.v, k)}; }
// Each lane's two words as one 64-bit load, the index read back from memory: a qword
// gather (the version before) cost more than its 8 loads on a Zen 3, where cull_pieces
// spent half its time after the gathers. The pairs of lanes 0 1 | 4 5 and 2 3 | 6 7
// go into two vectors, so that one shuffle per word sorts them back into lane order.
inline void gather_pairs(const std::int32_t* base, vint<8> idx, vint<8>& first, vint<8>& second) {
  alignas(32) std::int32_t at[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(at), idx.v);
  const auto pair = [base](std::int32_t i) {
    long long v;
    std::memcpy(&v, base + 2 * std::ptrdiff_t(i), sizeof v);
    return v;
  };
  const auto two = [&](int a, int b) { return _mm_insert_epi64(_mm_cvtsi64_si128(pair(at[a])), pair(at[b]), 1); };
  const __m256 lo = _mm256_castsi256_ps(_mm256_inserti128_si256(_mm256_castsi128_si256(two(0, 1)), two(4, 5), 1));
  const __m256 hi = _mm256_castsi256_ps(_mm256_inserti128_si256(_mm256_castsi128_si256(two(2, 3)), two(6, 7), 1));
  first.v = _mm256_castps_si256(_mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(2, 0, 2, 0)));
  second.v = _mm256_castps_si256(_mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(3, 1, 3, 1)));
}
// In double precision, 4 lanes at a time: products below 2^52 and their difference are
// exact, so the sign is.
inline void cross_sign(vint<8> a, vint<8> b, vint<8> c, vint<8> d, vmask<8>& positive, vmask<8>& negative) {
  auto half = [&](int h, __m256d& pos, __m256d& neg) {
    auto wide = [h](vint<8> v) {
      return _mm256_cvtepi32_pd(h ? _mm256_extracti128_si256(v.v, 1) : _mm256_castsi256_si128(v.v));
    };
    const __m256d r = _mm256_sub_pd(_mm256_mul_pd(wide(a), wide(b)), _mm256_mul_pd(wide(c), wide(d)));
    pos = _mm256_cmp_pd(r, _mm256_setzero_pd(), _CMP_GT_OQ);
    neg = _mm256_cmp_pd(r, _mm256_setzero_pd(), _CMP_LT_OQ);
  };
  __m256d p0, n0, p1, n1;
  half(0, p0, n0);
  half(1, p1, n1);
  // 64-bit lane masks to 32-bit ones: the low half of each 64-bit lane, in order.
  const __m256i pick = _mm256_setr_epi32(0, 2, 4, 6, 0, 2, 4, 6);
  auto narrow = [&](__m256d lo, __m256d hi) {
    const __m128i l = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(_mm256_castpd_si256(lo), pick));
    const __m128i u = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(_mm256_castpd_si256(hi), pick));
    return vmask<8>{_mm256_castsi256_ps(_mm256_inserti128_si256(_mm256_castsi128_si256(l), u, 1))};
  };
  positive = narrow(p0, p1);
  negative = narrow(n0, n1);
}
// Per 8-bit mask, the indices of its set lanes in order, 3 bits each from bit 0.
struct CompressTable {
  std::uint32_t packed[256];
  constexpr CompressTable() : packed() {
    for (unsigned m = 0; m < 256; ++m) {
      std::uint32_t v = 0;
      unsigned k = 0;
      for (unsigned l = 0; l < 8; ++l)
        if (m >> l & 1u) v |= l << (3 * k++);
      packed[m] = v;
    }
  }
};
inline constexpr CompressTable kCompressTable{};
template <>
struct Compress<8> {
  __m256i perm;
  int n;
  explicit Compress(vmask<8> m) {
    const unsigned b = static_cast<unsigned>(_mm256_movemask_ps(m.v));
    const __m256i packed = _mm256_set1_epi32(static_cast<int>(kCompressTable.packed[b]));
    perm = _mm256_and_si256(_mm256_srlv_epi32(packed, _mm256_setr_epi32(0, 3, 6, 9, 12, 15, 18, 21)),
                            _mm256_set1_epi32(7));
    n = __builtin_popcount(b);
  }
  int count() const { return n; }
  void store(std::int32_t* p, vint<8> a) const {
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), _mm256_permutevar8x32_epi32(a.v, perm));
  }
};

inline vmask<8> is_zero(vint<8> a) {
  return {_mm256_castsi256_ps(_mm256_cmpeq_epi32(a.v, _mm256_setzero_si256()))};
}
inline vmask<8> nonnegative(vint<8> a) {
  // Sign bit clear <=> a >= 0; the mask wants the sign bit set, so invert all bits.
  return {_mm256_castsi256_ps(_mm256_xor_si256(a.v, _mm256_set1_epi32(-1)))};
}
template <>
inline vmask<8> lanes_below<8>(std::int32_t first, std::int32_t limit) {
  const __m256i idx = _mm256_add_epi32(_mm256_set1_epi32(first), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  return {_mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32(limit), idx))};
}
// vblendvps as one instruction. GCC 12 folds _mm256_blendv_ps into "m < 0 ? a : b" and
// then tests the sign of masks that are already all-ones or all-zeros (one vpcmpgtd
// per select in the shading pass).
inline __m256 blend(__m256 b, __m256 a, __m256 m) {
  __m256 r;
  asm("vblendvps %3, %2, %1, %0" : "=x"(r) : "x"(b), "x"(a), "x"(m));
  return r;
}
inline vint<8> select(vmask<8> m, vint<8> a, vint<8> b) {
  return {_mm256_castps_si256(blend(_mm256_castsi256_ps(b.v), _mm256_castsi256_ps(a.v), m.v))};
}

template <>
struct vfloat<8> {
  static constexpr int width = 8;
  __m256 v;

  static vfloat broadcast(float x) { return {_mm256_set1_ps(x)}; }
  static vfloat load(const float* p) { return {_mm256_loadu_ps(p)}; }
  friend vfloat operator+(vfloat a, vfloat b) { return {_mm256_add_ps(a.v, b.v)}; }
  friend vfloat operator-(vfloat a, vfloat b) { return {_mm256_sub_ps(a.v, b.v)}; }
  friend vfloat operator*(vfloat a, vfloat b) { return {_mm256_mul_ps(a.v, b.v)}; }
  friend vfloat operator/(vfloat a, vfloat b) { return {_mm256_div_ps(a.v, b.v)}; }
  // Ordered compare: false where either side is NaN, as for scalar '>'.
  friend vmask<8> operator>(vfloat a, vfloat b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GT_OQ)}; }
  friend vmask<8> operator<(vfloat a, vfloat b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_LT_OQ)}; }
  friend vmask<8> operator>=(vfloat a, vfloat b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GE_OQ)}; }
  friend vmask<8> operator<=(vfloat a, vfloat b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_LE_OQ)}; }
  friend vmask<8> operator==(vfloat a, vfloat b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_EQ_OQ)}; }
  // Unordered: true where either side is NaN, as for scalar '!='.
  friend vmask<8> operator!=(vfloat a, vfloat b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_NEQ_UQ)}; }
  static vfloat lanes() { return {_mm256_setr_ps(0, 1, 2, 3, 4, 5, 6, 7)}; }
};

inline vint<8> round_to_int(vfloat<8> a) { return {_mm256_cvtps_epi32(a.v)}; }
inline vint<8> bit_unless(vmask<8> m, std::int32_t bit) {
  return {_mm256_andnot_si256(_mm256_castps_si256(m.v), _mm256_set1_epi32(bit))};
}
// Same NaN handling as the scalar versions: min(a, b) = b < a ? b : a (vminps returns its
// second operand when either is NaN, hence the swapped arguments).
inline vfloat<8> min(vfloat<8> a, vfloat<8> b) { return {_mm256_min_ps(b.v, a.v)}; }
inline vfloat<8> max(vfloat<8> a, vfloat<8> b) { return {_mm256_max_ps(b.v, a.v)}; }
inline vfloat<8> sqrt(vfloat<8> a) { return {_mm256_sqrt_ps(a.v)}; }
template <>
inline vmask<8> from_bits<8>(unsigned b) {
  const __m256i bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
  const __m256i m = _mm256_and_si256(_mm256_set1_epi32(static_cast<int>(b)), bit);
  return {_mm256_castsi256_ps(_mm256_cmpeq_epi32(m, bit))};
}
inline unsigned sign_bits(vfloat<8> a) { return static_cast<unsigned>(_mm256_movemask_ps(a.v)); }
inline float reduce_min(vfloat<8> a) {
  __m128 m = _mm_min_ps(_mm256_castps256_ps128(a.v), _mm256_extractf128_ps(a.v, 1));
  m = _mm_min_ps(m, _mm_movehl_ps(m, m));
  m = _mm_min_ss(m, _mm_shuffle_ps(m, m, 1));
  return _mm_cvtss_f32(m);
}
inline float reduce_max(vfloat<8> a) {
  __m128 m = _mm_max_ps(_mm256_castps256_ps128(a.v), _mm256_extractf128_ps(a.v, 1));
  m = _mm_max_ps(m, _mm_movehl_ps(m, m));
  m = _mm_max_ss(m, _mm_shuffle_ps(m, m, 1));
  return _mm_cvtss_f32(m);
}

inline vfloat<8> madd(vfloat<8> a, vfloat<8> b, vfloat<8> c) { return a * b + c; }
inline vfloat<8> select(vmask<8> m, vfloat<8> a, vfloat<8> b) { return {blend(b.v, a.v, m.v)}; }

inline vfloat<8> load(const float* p, vmask<8> valid) {
  return {_mm256_maskload_ps(p, _mm256_castps_si256(valid.v))};
}
inline vint<8> load(const std::int32_t* p, vmask<8> valid) {
  return {_mm256_maskload_epi32(p, _mm256_castps_si256(valid.v))};
}
inline void store(float* p, vfloat<8> a, vmask<8> valid) {
  _mm256_maskstore_ps(p, _mm256_castps_si256(valid.v), a.v);
}
inline void store(std::int32_t* p, vint<8> a, vmask<8> valid) {
  _mm256_maskstore_epi32(p, _mm256_castps_si256(valid.v), a.v);
}
inline void store(float* p, vfloat<8> a) { _mm256_storeu_ps(p, a.v); }
// The first k lanes (k in 0..8) as one 4-, 2- and 1-float store each as k's bits ask: the
// same memory effect as a masked store of lanes_below(0, k), without vmaskmovps, whose
// store form is microcoded on AMD Zen (a resolve of 6-channel pixels spent a third of
// its time on it on a Zen 3). The resolve passes a constant k, so the choice of stores is
// made at compile time.
inline void store_first(float* p, vfloat<8> a, int k) {
  if (k == 8) return _mm256_storeu_ps(p, a.v);
  __m128 part = _mm256_castps256_ps128(a.v);
  if (k & 4) {
    _mm_storeu_ps(p, part);
    p += 4;
    part = _mm256_extractf128_ps(a.v, 1);
  }
  if (k & 2) {
    _mm_storel_pi(reinterpret_cast<__m64*>(p), part);
    p += 2;
    part = _mm_movehl_ps(part, part);
  }
  if (k & 1) _mm_store_ss(p, part);
}
inline void store(std::int32_t* p, vint<8> a) { _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), a.v); }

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

// load3 of elements whose three floats are each followed by a fourth that may be read (a
// buffer with a float of padding after its last element): one 128-bit load per element
// and a 4 x 4 transpose in each half instead of three gathers. For six-float pixels (a
// normal and a position) on a Zen 3 the shading pass spent a fifth of its time in
// load3's gathers.
// Eight elements of 4 floats (x y z ., the fourth ignored), element i in e[i % 4]'s
// half i / 4 (e[k] = element k | element k + 4), transposed to x, y, z lanes.
inline void transpose3_of_4(const __m256 e[4], vfloat<8>& x, vfloat<8>& y, vfloat<8>& z) {
  const __m256 xy01 = _mm256_unpacklo_ps(e[0], e[1]), xy23 = _mm256_unpacklo_ps(e[2], e[3]);  // x0 x1 y0 y1
  const __m256 z01 = _mm256_unpackhi_ps(e[0], e[1]), z23 = _mm256_unpackhi_ps(e[2], e[3]);    // z0 z1 . .
  x.v = _mm256_shuffle_ps(xy01, xy23, _MM_SHUFFLE(1, 0, 1, 0));
  y.v = _mm256_shuffle_ps(xy01, xy23, _MM_SHUFFLE(3, 2, 3, 2));
  z.v = _mm256_shuffle_ps(z01, z23, _MM_SHUFFLE(1, 0, 1, 0));
}

inline void load3_padded(const std::byte* p, std::size_t stride, vfloat<8>& x, vfloat<8>& y, vfloat<8>& z) {
  if (stride == 3 * sizeof(float)) return load3(p, stride, x, y, z);
  __m256 e[4];
  for (std::size_t k = 0; k < 4; ++k)
    e[k] = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(reinterpret_cast<const float*>(p + k * stride))),
                                _mm_loadu_ps(reinterpret_cast<const float*>(p + (k + 4) * stride)), 1);
  transpose3_of_4(e, x, y, z);
}

inline void stream3(float* p, vfloat<8> x, vfloat<8> y, vfloat<8> z) {
  const __m256 rxy = _mm256_shuffle_ps(x.v, y.v, _MM_SHUFFLE(2, 0, 2, 0));  // as store3
  const __m256 ryz = _mm256_shuffle_ps(y.v, z.v, _MM_SHUFFLE(3, 1, 3, 1));
  const __m256 rzx = _mm256_shuffle_ps(z.v, x.v, _MM_SHUFFLE(3, 1, 2, 0));
  const __m256 r03 = _mm256_shuffle_ps(rxy, rzx, _MM_SHUFFLE(2, 0, 2, 0));  // x0 y0 z0 x1 | x4 y4 z4 x5
  const __m256 r14 = _mm256_shuffle_ps(ryz, rxy, _MM_SHUFFLE(3, 1, 2, 0));  // y1 z1 x2 y2 | y5 z5 x6 y6
  const __m256 r25 = _mm256_shuffle_ps(rzx, ryz, _MM_SHUFFLE(3, 1, 3, 1));  // z2 x3 y3 z3 | z6 x7 y7 z7
  _mm256_stream_ps(p + 0, _mm256_permute2f128_ps(r03, r14, 0x20));
  _mm256_stream_ps(p + 8, _mm256_permute2f128_ps(r25, r03, 0x30));
  _mm256_stream_ps(p + 16, _mm256_permute2f128_ps(r14, r25, 0x31));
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

inline vfloat<8> as_float(vint<8> a) { return {_mm256_castsi256_ps(a.v)}; }
inline vint<8> as_int(vfloat<8> a) { return {_mm256_castps_si256(a.v)}; }

// Pairs (a_i, b_i) at p[2 i], p[2 i + 1], every lane.
inline void store_pairs(float* p, vfloat<8> a, vfloat<8> b) {
  const __m256 lo = _mm256_unpacklo_ps(a.v, b.v), hi = _mm256_unpackhi_ps(a.v, b.v);
  _mm256_storeu_ps(p, _mm256_permute2f128_ps(lo, hi, 0x20));
  _mm256_storeu_ps(p + 8, _mm256_permute2f128_ps(lo, hi, 0x31));
}

inline void store_pairs(float* p, vfloat<8> a, vfloat<8> b, vmask<8> m, bool full) {
  // Interleave: lo = a0 b0 a1 b1 | a4 b4 a5 b5, hi = a2 b2 a3 b3 | a6 b6 a7 b7.
  const __m256 lo = _mm256_unpacklo_ps(a.v, b.v), hi = _mm256_unpackhi_ps(a.v, b.v);
  const __m256 ml = _mm256_unpacklo_ps(m.v, m.v), mh = _mm256_unpackhi_ps(m.v, m.v);
  const __m256 v0 = _mm256_permute2f128_ps(lo, hi, 0x20), v1 = _mm256_permute2f128_ps(lo, hi, 0x31);
  const __m256 m0 = _mm256_permute2f128_ps(ml, mh, 0x20), m1 = _mm256_permute2f128_ps(ml, mh, 0x31);
  if (full) {
    _mm256_storeu_ps(p, _mm256_blendv_ps(_mm256_loadu_ps(p), v0, m0));
    _mm256_storeu_ps(p + 8, _mm256_blendv_ps(_mm256_loadu_ps(p + 8), v1, m1));
  } else {
    _mm256_maskstore_ps(p, _mm256_castps_si256(m0), v0);
    _mm256_maskstore_ps(p + 8, _mm256_castps_si256(m1), v1);
  }
}

template <>
inline vfloat<8> load1<8>(const std::byte* p, std::size_t stride) {
  const float* f = reinterpret_cast<const float*>(p);
  if (stride == sizeof(float)) return {_mm256_loadu_ps(f)};
  if (stride == 0) return {_mm256_set1_ps(*f)};
  const __m256i offsets = _mm256_mullo_epi32(_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
                                             _mm256_set1_epi32(static_cast<int>(stride)));
  return {_mm256_i32gather_ps(f, offsets, 1)};
}

// Eight 4-float elements `stride` bytes apart, transposed to x, y, z, w lanes.
inline void load4(const std::byte* p, std::size_t stride, vfloat<8>& x, vfloat<8>& y, vfloat<8>& z,
                  vfloat<8>& w) {
  if (stride >= 4 * sizeof(float) && stride % sizeof(float) == 0) {  // element by element, then shuffles
    const float* f = reinterpret_cast<const float*>(p);
    const std::size_t s = stride / sizeof(float);
    auto rows = [f, s](std::size_t a, std::size_t b) {
      return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(f + s * a)), _mm_loadu_ps(f + s * b), 1);
    };
    const __m256 v0 = rows(0, 4), v1 = rows(1, 5), v2 = rows(2, 6), v3 = rows(3, 7);
    const __m256 t0 = _mm256_unpacklo_ps(v0, v1);  // x0 x1 y0 y1 | x4 x5 y4 y5
    const __m256 t1 = _mm256_unpackhi_ps(v0, v1);  // z0 z1 w0 w1 | z4 z5 w4 w5
    const __m256 t2 = _mm256_unpacklo_ps(v2, v3);  // x2 x3 y2 y3 | x6 x7 y6 y7
    const __m256 t3 = _mm256_unpackhi_ps(v2, v3);  // z2 z3 w2 w3 | z6 z7 w6 w7
    x.v = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0));
    y.v = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2));
    z.v = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0));
    w.v = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(3, 2, 3, 2));
    return;
  }
  const __m256i offsets = _mm256_mullo_epi32(_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
                                             _mm256_set1_epi32(static_cast<int>(stride)));
  const float* f = reinterpret_cast<const float*>(p);
  x.v = _mm256_i32gather_ps(f + 0, offsets, 1);
  y.v = _mm256_i32gather_ps(f + 1, offsets, 1);
  z.v = _mm256_i32gather_ps(f + 2, offsets, 1);
  w.v = _mm256_i32gather_ps(f + 3, offsets, 1);
}

// Eight packed 4-float elements (x, y, z, w) at p.
inline void store4(std::byte* p, vfloat<8> x, vfloat<8> y, vfloat<8> z, vfloat<8> w) {
  float* f = reinterpret_cast<float*>(p);
  const __m256 t0 = _mm256_unpacklo_ps(x.v, y.v);  // x0 y0 x1 y1 | x4 y4 x5 y5
  const __m256 t1 = _mm256_unpackhi_ps(x.v, y.v);  // x2 y2 x3 y3 | x6 y6 x7 y7
  const __m256 t2 = _mm256_unpacklo_ps(z.v, w.v);  // z0 w0 z1 w1 | ...
  const __m256 t3 = _mm256_unpackhi_ps(z.v, w.v);  // z2 w2 z3 w3 | ...
  const __m256 u0 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0));  // p0 | p4
  const __m256 u1 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2));  // p1 | p5
  const __m256 u2 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0));  // p2 | p6
  const __m256 u3 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(3, 2, 3, 2));  // p3 | p7
  _mm256_storeu_ps(f + 0, _mm256_permute2f128_ps(u0, u1, 0x20));   // p0 p1
  _mm256_storeu_ps(f + 8, _mm256_permute2f128_ps(u2, u3, 0x20));   // p2 p3
  _mm256_storeu_ps(f + 16, _mm256_permute2f128_ps(u0, u1, 0x31));  // p4 p5
  _mm256_storeu_ps(f + 24, _mm256_permute2f128_ps(u2, u3, 0x31));  // p6 p7
}

template <>
struct vdouble<4> {
  __m256d v;
  static vdouble broadcast(double x) { return {_mm256_set1_pd(x)}; }
  static vdouble load(const double* p) { return {_mm256_loadu_pd(p)}; }
  static vdouble load_int(const std::int32_t* p) {
    return {_mm256_cvtepi32_pd(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)))};
  }
  friend vdouble operator+(vdouble a, vdouble b) { return {_mm256_add_pd(a.v, b.v)}; }
  friend vdouble operator-(vdouble a, vdouble b) { return {_mm256_sub_pd(a.v, b.v)}; }
  friend vdouble operator*(vdouble a, vdouble b) { return {_mm256_mul_pd(a.v, b.v)}; }
  friend vdouble operator/(vdouble a, vdouble b) { return {_mm256_div_pd(a.v, b.v)}; }
};
inline void store_float(float* p, vdouble<4> a) { _mm_storeu_ps(p, _mm256_cvtpd_ps(a.v)); }
inline void load4_indexed(const float* base, const std::uint32_t* idx, vdouble<4>& x, vdouble<4>& y, vdouble<4>& z,
                          vdouble<4>& w) {
  __m128 r0 = _mm_loadu_ps(base + 4 * std::size_t(idx[0])), r1 = _mm_loadu_ps(base + 4 * std::size_t(idx[1]));
  __m128 r2 = _mm_loadu_ps(base + 4 * std::size_t(idx[2])), r3 = _mm_loadu_ps(base + 4 * std::size_t(idx[3]));
  _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
  x.v = _mm256_cvtps_pd(r0);
  y.v = _mm256_cvtps_pd(r1);
  z.v = _mm256_cvtps_pd(r2);
  w.v = _mm256_cvtps_pd(r3);
}
inline vdouble<4> min(vdouble<4> a, vdouble<4> b) { return {_mm256_min_pd(b.v, a.v)}; }
inline vdouble<4> max(vdouble<4> a, vdouble<4> b) { return {_mm256_max_pd(b.v, a.v)}; }
inline vdouble<4> floor(vdouble<4> a) { return {_mm256_floor_pd(a.v)}; }
inline void store_int(std::int32_t* p, vdouble<4> a) {
  _mm_storeu_si128(reinterpret_cast<__m128i*>(p), _mm256_cvttpd_epi32(a.v));
}
// Adding 1.5 * 2^52 puts an integer |a| < 2^51 in the low mantissa bits, offset by the
// constant's own bits.
inline void store_int64(std::int64_t* p, vdouble<4> a) {
  const __m256d magic = _mm256_set1_pd(0x1.8p52);
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(p),
                      _mm256_sub_epi64(_mm256_castpd_si256(_mm256_add_pd(a.v, magic)), _mm256_castpd_si256(magic)));
}
inline unsigned finite_bits(vdouble<4> a) {
  return static_cast<unsigned>(
      _mm256_movemask_pd(_mm256_cmp_pd(_mm256_sub_pd(a.v, a.v), _mm256_setzero_pd(), _CMP_EQ_OQ)));
}
inline unsigned finite_nonzero_bits(vdouble<4> a) {
  return finite_bits(a) &
         static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(a.v, _mm256_setzero_pd(), _CMP_NEQ_OQ)));
}

#endif  // __AVX2__

}  // namespace gfxcore::GFXCORE_ISA::simd

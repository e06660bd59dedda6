// Streaming (non-temporal) stores for buffers written whole and not read back soon: their
// lines are not fetched before being written, half the memory traffic of ordinary stores.
// After streaming, the writing thread fences (_mm_sfence) before its results are read
// by another thread.
#pragma once

#include <emmintrin.h>

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace gfxcore::raster {

// p[0, n) = the 32-bit pattern `bits`, streamed where 16-byte aligned.
inline void stream_fill(void* p, std::size_t n, std::uint32_t bits) {
  auto* w = static_cast<std::uint32_t*>(p);
  std::size_t i = 0;
  for (; i < n && (reinterpret_cast<std::uintptr_t>(w + i) & 15) != 0; ++i) w[i] = bits;
  const __m128i v = _mm_set1_epi32(static_cast<int>(bits));
  for (; i + 4 <= n; i += 4) _mm_stream_si128(reinterpret_cast<__m128i*>(w + i), v);
  for (; i < n; ++i) w[i] = bits;
}

// dst[0, n) = src[0, n), 32-bit words, streamed where dst is 16-byte aligned.
inline void stream_copy(void* dst, const void* src, std::size_t n) {
  auto* d = static_cast<std::uint32_t*>(dst);
  const auto* s = static_cast<const std::uint32_t*>(src);
  std::size_t i = 0;
  for (; i < n && (reinterpret_cast<std::uintptr_t>(d + i) & 15) != 0; ++i) d[i] = s[i];
  for (; i + 4 <= n; i += 4)
    _mm_stream_si128(reinterpret_cast<__m128i*>(d + i), _mm_loadu_si128(reinterpret_cast<const __m128i*>(s + i)));
  for (; i < n; ++i) d[i] = s[i];
}

inline std::uint32_t bits_of(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
}

}  // namespace gfxcore::raster

// The 8-bit encoder (gfxcore/shading.h) and the names of the output encodings.
#include <gfxcore/shading.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace gfxcore {

const char* tone_map_name(ToneMap t) noexcept { return t == ToneMap::none ? "none" : "reinhard"; }

ToneMap parse_tone_map(const char* name) {
  const std::string s = name ? name : "";
  if (s == "reinhard") return ToneMap::reinhard;
  if (s == "none") return ToneMap::none;
  throw std::invalid_argument("tone_map must be 'reinhard' or 'none', got '" + s + "'");
}

const char* transfer_name(Transfer t) noexcept { return t == Transfer::srgb ? "srgb" : "gamma2.2"; }

Transfer parse_transfer(const char* name) {
  const std::string s = name ? name : "";
  if (s == "srgb") return Transfer::srgb;
  if (s == "gamma2.2") return Transfer::gamma22;
  throw std::invalid_argument("transfer must be 'srgb' or 'gamma2.2', got '" + s + "'");
}

// 8-bit encoding without a pow per value: code k is the number of thresholds t_j <= v,
// where t_j is the linear value whose encoded value is (j + 0.5) / 255 (decoded midpoints),
// which is rounding the encoded value to the nearest code. A table over buckets of the
// float's bits (1/128 of an octave each, from 2^-30 up to 1, or 256 with Reinhard;
// everything below is bucket 0, everything beyond one last entry of code 255) gives the
// code at each bucket's start. Neighbouring thresholds are at least 0.87% apart (the top
// codes of sRGB; gamma 2.2 near black is much wider in relative terms; Reinhard's
// preimages are wider still) and a bucket is at most 0.79% wide, so at most one
// threshold falls inside a bucket and a single comparison finishes the rounding (checked
// here). The threshold's low 16 bits share the bucket's entry with the code, so one
// lookup per value does. (The table of 2^16 equal buckets of [0, 1] used before had t_0
// and t_1 of gamma 2.2, 1.1e-6 and 1.24e-5, in one bucket, so v in [1.24e-5, 1.53e-5)
// got code 1 instead of 2.)
Encoder::Encoder(ToneMap tone_map, Transfer transfer) {
  // The decoded midpoints t in double, rounded to float once. Reinhard maps v to v / (1 + v):
  // its thresholds are the midpoints' preimages t / (1 - t) (the value v / (1 + v) is never
  // rounded), and its buckets run up to 256, above the last (231 for gamma 2.2, 223 for sRGB).
  const bool reinhard = tone_map == ToneMap::reinhard;
  float threshold[256];
  for (int j = 0; j < 255; ++j) {
    const double e = (j + 0.5) / 255.0;
    const double t = transfer == Transfer::gamma22 ? std::pow(e, 2.2)
                     : e <= 0.04045                  ? e / 12.92
                                                     : std::pow((e + 0.055) / 1.055, 2.4);
    threshold[j] = float(reinhard ? t / (1.0 - t) : t);
  }
  threshold[255] = std::numeric_limits<float>::infinity();
  const float limit = reinhard ? 256.0f : 1.0f;
  std::int32_t limit_bits;
  std::memcpy(&limit_bits, &limit, sizeof limit_bits);
  const int buckets = (limit_bits >> 16) - kBucketBase;
  if (!(threshold[254] < limit)) throw std::logic_error("Encoder: a threshold beyond the table");
  m_table.resize(std::size_t(buckets) + 1);
  auto bucket_start = [](int b) {
    const std::int32_t bits = (b + kBucketBase) << 16;
    float lo;
    std::memcpy(&lo, &bits, sizeof lo);
    return b == 0 ? 0.0f : lo;
  };
  int code = 0;
  for (int b = 0; b < buckets; ++b) {
    const float lo = bucket_start(b), hi = b + 1 < buckets ? bucket_start(b + 1) : limit;
    while (code < 255 && threshold[code] <= lo) ++code;
    std::int32_t low = 0x10000;  // none
    if (threshold[code] < hi) {
      // Bucket 0 also holds everything below 2^-30, whose high bits differ.
      if (b == 0) throw std::logic_error("Encoder: a threshold below 2^-30");
      std::int32_t bits;
      std::memcpy(&bits, &threshold[code], sizeof bits);
      low = bits & 0xffff;
    }
    if (code + 1 < 255 && threshold[code + 1] < hi) throw std::logic_error("Encoder: two thresholds in one bucket");
    m_table[std::size_t(b)] = code | ((low - 1) << 8);
  }
  m_table[std::size_t(buckets)] = 255 | (0xffff << 8);
}

std::uint8_t Encoder::operator()(float v) const {
  v = v > 0.0f ? v : 0.0f;
  std::int32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  const std::int32_t e = m_table[std::size_t(std::clamp((bits >> 16) - kBucketBase, 0, last()))];
  return static_cast<std::uint8_t>((e & 255) + ((bits & 0xffff) > (e >> 8) ? 1 : 0));
}

}  // namespace gfxcore

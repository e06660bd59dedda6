// Small float vector algebra for the renderers (internal).
#pragma once

#include <gfxcore/math.h>

#include <algorithm>
#include <cmath>

namespace gfxcore::render {

struct V3 {
  float x = 0, y = 0, z = 0;
  constexpr V3() = default;
  constexpr V3(float a, float b, float c) : x(a), y(b), z(c) {}
  explicit constexpr V3(float s) : x(s), y(s), z(s) {}
  explicit constexpr V3(Point3f p) : x(p.x), y(p.y), z(p.z) {}
  explicit constexpr V3(Vector3f v) : x(v.x), y(v.y), z(v.z) {}
  float operator[](int i) const { return i == 0 ? x : i == 1 ? y : z; }
  float& operator[](int i) { return i == 0 ? x : i == 1 ? y : z; }
};

inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator-(V3 a) { return {-a.x, -a.y, -a.z}; }
inline V3 operator*(V3 a, V3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
inline V3 operator*(V3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
inline V3 operator*(float s, V3 a) { return a * s; }
inline V3& operator+=(V3& a, V3 b) { return a = a + b; }
inline float dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline float length(V3 a) { return std::sqrt(dot(a, a)); }
// a / |a|, or `fallback` for a zero or non-finite a.
inline V3 normalize(V3 a, V3 fallback = {0, 0, 1}) {
  const float l = length(a);
  return l > 0.0f && std::isfinite(l) ? a * (1.0f / l) : fallback;
}
inline float max_component(V3 a) { return std::max(a.x, std::max(a.y, a.z)); }

// An affine transform in float: rows of (3x3 | t).
struct Affine3 {
  float m[12];
  static Affine3 from(const Mat4& a) {
    Affine3 r{};
    for (int row = 0; row < 3; ++row)
      for (int c = 0; c < 4; ++c) r.m[row * 4 + c] = static_cast<float>(a(row, c));
    return r;
  }
  V3 point(V3 p) const {
    return {m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3], m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7],
            m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11]};
  }
  V3 vector(V3 v) const {
    return {m[0] * v.x + m[1] * v.y + m[2] * v.z, m[4] * v.x + m[5] * v.y + m[6] * v.z,
            m[8] * v.x + m[9] * v.y + m[10] * v.z};
  }
  // Multiplies by the transpose of the 3x3 part (normals, with the inverse's Affine3).
  V3 transposed(V3 v) const {
    return {m[0] * v.x + m[4] * v.y + m[8] * v.z, m[1] * v.x + m[5] * v.y + m[9] * v.z,
            m[2] * v.x + m[6] * v.y + m[10] * v.z};
  }
};

}  // namespace gfxcore::render

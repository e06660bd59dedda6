// gfxcore/math.h: points, vectors, 4x4 matrices and the transform builders.
//
// Conventions (the whole library follows them):
// - Right-handed world; the camera looks down its -z axis (OpenGL).
// - Matrices are row-major and act on column vectors: clip = P * V * M * p, the same
//   layout as a NumPy (4, 4) array, so m(r, c) is row r, column c. Builders return
//   double precision; kernels round what they need to float once, per call.
// - Clip space is OpenGL's: the visible volume is -w <= x, y, z <= w, NDC = clip / w
//   lies in [-1, 1]^3, and the stored depth is (z_ndc + 1) / 2 in [0, 1].
// - Reversed-Z (an option of every projection builder) maps the near plane to stored
//   depth 1 and the far plane to 0; depth tests then use GREATER.
// - Screen space: origin at the top-left corner, x right, y down, in pixels; pixel
//   (i, j) covers [i, i + 1) x [j, j + 1) and its center is (i + 0.5, j + 0.5).
// - Angles are in degrees at the API.
// - Point and vector operations are inline and do exactly the float operations written
//   (left to right, no hidden normalization), so hot loops may use them freely.
// Thread safety: everything here is a pure function of its arguments.
#pragma once

#include <gfxcore/export.h>
#include <gfxcore/view.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

namespace gfxcore {

inline constexpr double kPi = 3.141592653589793238462643383279502884;

// A position and a direction are distinct types: a translation moves a point and
// leaves a vector alone (w = 1 versus w = 0 in homogeneous coordinates). Both stay
// aggregates ({x, y, z}) so that arrays of them are plain float triples.
template <class T>
struct Point3 {
  T x{}, y{}, z{};
  constexpr T operator[](int i) const { return i == 0 ? x : i == 1 ? y : z; }
  constexpr T& operator[](int i) { return i == 0 ? x : i == 1 ? y : z; }
};
template <class T>
struct Vector3 {
  T x{}, y{}, z{};
  constexpr T operator[](int i) const { return i == 0 ? x : i == 1 ? y : z; }
  constexpr T& operator[](int i) { return i == 0 ? x : i == 1 ? y : z; }
};
using Point3f = Point3<float>;
using Point3d = Point3<double>;
using Vector3f = Vector3<float>;
using Vector3d = Vector3<double>;

// Vector algebra. Vector * Vector is component-wise: the renderers use Vector3f for RGB
// triples (colors, path throughput) as well.
template <class T>
constexpr Vector3<T> operator+(Vector3<T> a, Vector3<T> b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class T>
constexpr Vector3<T> operator-(Vector3<T> a, Vector3<T> b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class T>
constexpr Vector3<T> operator-(Vector3<T> a) { return {-a.x, -a.y, -a.z}; }
template <class T>
constexpr Vector3<T> operator*(Vector3<T> a, Vector3<T> b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
template <class T>
constexpr Vector3<T> operator*(Vector3<T> a, T s) { return {a.x * s, a.y * s, a.z * s}; }
template <class T>
constexpr Vector3<T> operator*(T s, Vector3<T> a) { return a * s; }
template <class T>
constexpr Vector3<T>& operator+=(Vector3<T>& a, Vector3<T> b) { return a = a + b; }
template <class T>
constexpr T dot(Vector3<T> a, Vector3<T> b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class T>
constexpr Vector3<T> cross(Vector3<T> a, Vector3<T> b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class T>
T length(Vector3<T> a) { return std::sqrt(dot(a, a)); }
// a / |a| (as a times 1 / |a|), or `fallback` for a zero or non-finite a.
template <class T>
Vector3<T> normalize(Vector3<T> a, Vector3<T> fallback = {0, 0, 1}) {
  const T l = length(a);
  return l > T(0) && std::isfinite(l) ? a * (T(1) / l) : fallback;
}
template <class T>
constexpr T max_component(Vector3<T> a) { return std::max(a.x, std::max(a.y, a.z)); }

// Point algebra: a point moves by a vector, two points differ by one. Scaling and adding
// points is allowed for weighted sums whose weights add up to 1 (barycentric interpolation).
template <class T>
constexpr Point3<T> operator+(Point3<T> p, Vector3<T> v) { return {p.x + v.x, p.y + v.y, p.z + v.z}; }
template <class T>
constexpr Point3<T> operator-(Point3<T> p, Vector3<T> v) { return {p.x - v.x, p.y - v.y, p.z - v.z}; }
template <class T>
constexpr Vector3<T> operator-(Point3<T> a, Point3<T> b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class T>
constexpr Point3<T> operator+(Point3<T> a, Point3<T> b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class T>
constexpr Point3<T> operator*(Point3<T> p, T s) { return {p.x * s, p.y * s, p.z * s}; }
template <class T>
constexpr Vector3<T> as_vector(Point3<T> p) { return {p.x, p.y, p.z}; }  // p - origin
template <class T>
constexpr Point3<T> as_point(Vector3<T> v) { return {v.x, v.y, v.z}; }   // origin + v

// 4x4 double matrix, row-major (see the conventions above).
struct Mat4 {
  std::array<double, 16> m{};

  static constexpr Mat4 identity() {
    Mat4 r;
    r.m[0] = r.m[5] = r.m[10] = r.m[15] = 1.0;
    return r;
  }
  constexpr double& operator()(int row, int col) { return m[row * 4 + col]; }
  constexpr double operator()(int row, int col) const { return m[row * 4 + col]; }
};

GFXCORE_API Mat4 operator*(const Mat4& a, const Mat4& b);

// Determinant of the upper-left 3x3 part (the linear part of an affine matrix): its sign
// says whether the transform mirrors (negative: the winding turns).
constexpr double affine_determinant(const Mat4& m) {
  return m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) + m(0, 1) * (m(1, 2) * m(2, 0) - m(1, 0) * m(2, 2)) +
         m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
}

// An affine transform in float: the rows (3x3 | t) of a Mat4 (last row 0 0 0 1), each
// entry rounded to float once. Applying it costs 9 (vector) or 12 (point) float
// operations, evaluated left to right, as the trace kernels do lane by lane.
struct Affine3f {
  float m[12];

  static constexpr Affine3f from(const Mat4& a) {
    Affine3f r{};
    for (int row = 0; row < 3; ++row)
      for (int c = 0; c < 4; ++c) r.m[row * 4 + c] = static_cast<float>(a(row, c));
    return r;
  }
  constexpr Point3f point(Point3f p) const {
    return {m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3], m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7],
            m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11]};
  }
  constexpr Vector3f vector(Vector3f v) const {
    return {m[0] * v.x + m[1] * v.y + m[2] * v.z, m[4] * v.x + m[5] * v.y + m[6] * v.z,
            m[8] * v.x + m[9] * v.y + m[10] * v.z};
  }
  // Times the transpose of the 3x3 part: normals, with the inverse transform's Affine3f.
  constexpr Vector3f transposed(Vector3f v) const {
    return {m[0] * v.x + m[4] * v.y + m[8] * v.z, m[1] * v.x + m[5] * v.y + m[9] * v.z,
            m[2] * v.x + m[6] * v.y + m[10] * v.z};
  }
};

// Perspective projection from a vertical field of view (degrees, in (0, 180)), the
// aspect ratio width / height (> 0) and the near and far distances (0 < near < far;
// far may be +infinity for an infinite far plane). Throws std::invalid_argument.
GFXCORE_API Mat4 perspective(double fovy_deg, double aspect, double near, double far,
                             bool reversed_z = false);
// General (possibly off-center) perspective frustum: the near-plane window [l, r] x [b, t]
// at distance n, far plane at f (0 < n < f, f may be +infinity; l != r, b != t).
GFXCORE_API Mat4 frustum(double l, double r, double b, double t, double n, double f,
                         bool reversed_z = false);
// Orthographic projection of the box [l, r] x [b, t] x [-n, -f] (eye space) onto NDC.
// n and f are finite and distinct (n may be negative: the box may reach behind the eye).
GFXCORE_API Mat4 orthographic(double l, double r, double b, double t, double n, double f,
                              bool reversed_z = false);
// View matrix of a camera at `eye` looking at `target`; `up` must not be parallel to
// the view direction, and eye != target.
GFXCORE_API Mat4 look_at(Point3d eye, Point3d target, Vector3d up);
GFXCORE_API Mat4 translate(double x, double y, double z);
// Rotation by `deg` degrees about `axis` (any non-zero length), counter-clockwise when
// the axis points at the viewer (right-hand rule).
GFXCORE_API Mat4 rotate(double deg, Vector3d axis);
GFXCORE_API Mat4 scale(double x, double y, double z);
// Inverse of an affine matrix (last row 0 0 0 1) in double precision. Throws
// std::invalid_argument when it is not affine, not finite or singular.
GFXCORE_API Mat4 inverse_affine(const Mat4& m);

// Where a point lands on a framebuffer: pixel coordinates (see the conventions above)
// and the stored depth.
struct ScreenPoint {
  float x, y, depth;
};

// Vertex stage: carries object-space points through `mvp`, the perspective divide and
// the viewport of a width x height framebuffer. out[i] receives (x_s, y_s, depth) with
//   x_s = (x_ndc + 1) / 2 * width,  y_s = (1 - y_ndc) / 2 * height,  depth = (z_ndc + 1) / 2.
// The viewport and the depth mapping are folded into the matrix in double precision
// before it is rounded to float, so the depth is formed as d_clip / w without the
// cancellation of (z / w + 1) / 2: with reversed-Z, distant depths keep float's full
// relative precision. A point whose clip w is <= 0 (on or behind the eye plane) or
// NaN is never divided; all three outputs are NaN. Points outside the frustum are
// still transformed (this is not a clipper).
// Preconditions: width, height > 0, a finite mvp, out.size() == points.size(); `out` may be the
// same memory as `points` (in place) but must not otherwise overlap it.
// Throws std::invalid_argument. Runs the active ISA's kernel (gfxcore/cpu.h); the
// result is bit-identical for every ISA. Single-threaded: callers split big batches.
GFXCORE_API void project(StridedView<const Point3f> points, const Mat4& mvp, int width,
                         int height, StridedView<ScreenPoint> out);

}  // namespace gfxcore

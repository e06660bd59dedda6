// Transform builders. The projection matrices follow the derivation in the seed text:
// x and y by similar triangles onto the near plane, w = -z_e, and the z row (0, 0, A, B)
// fixed by where the near and far planes must land in NDC.
#include <gfxcore/math.h>

#include "math/glm_bridge.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace gfxcore {
namespace {


[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument(what); }

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// z row (A, B) of a perspective projection, z_clip = A z_e + B with w = -z_e, so that
// z_ndc = -A - B / z_e. Forward: near -> -1, far -> +1; reversed: near -> +1, far -> -1.
// An infinite far plane is the limit f -> inf of the same expressions.
void perspective_depth_row(double n, double f, bool reversed, double& A, double& B) {
  const double s = reversed ? -1.0 : 1.0;
  if (std::isinf(f)) {
    A = -s;
    B = -s * 2.0 * n;
  } else {
    A = -s * (f + n) / (f - n);
    B = -s * 2.0 * f * n / (f - n);
  }
}

void check_near_far(const char* fn, double n, double f) {
  if (!(n > 0.0) || !std::isfinite(n))
    fail(std::string(fn) + ": near must be a finite number > 0, got " + fmt(n));
  if (!(f > n)) fail(std::string(fn) + ": far must be > near, got near=" + fmt(n) + " far=" + fmt(f));
}

}  // namespace

Mat4 operator*(const Mat4& a, const Mat4& b) {
  Mat4 r;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      double s = 0.0;
      for (int k = 0; k < 4; ++k) s += a(i, k) * b(k, j);
      r(i, j) = s;
    }
  return r;
}

Mat4 frustum(double l, double r, double b, double t, double n, double f, bool reversed_z) {
  check_near_far("frustum", n, f);
  if (!(l != r) || !std::isfinite(l) || !std::isfinite(r))
    fail("frustum: left and right must be finite and differ, got l=" + fmt(l) + " r=" + fmt(r));
  if (!(b != t) || !std::isfinite(b) || !std::isfinite(t))
    fail("frustum: bottom and top must be finite and differ, got b=" + fmt(b) + " t=" + fmt(t));
  Mat4 p;
  p(0, 0) = 2.0 * n / (r - l);
  p(0, 2) = (r + l) / (r - l);
  p(1, 1) = 2.0 * n / (t - b);
  p(1, 2) = (t + b) / (t - b);
  perspective_depth_row(n, f, reversed_z, p(2, 2), p(2, 3));
  p(3, 2) = -1.0;
  return p;
}

Mat4 perspective(double fovy_deg, double aspect, double near, double far, bool reversed_z) {
  if (!(fovy_deg > 0.0 && fovy_deg < 180.0))
    fail("perspective: fovy_deg must be in (0, 180), got " + fmt(fovy_deg));
  if (!(aspect > 0.0) || !std::isfinite(aspect))
    fail("perspective: aspect must be a finite number > 0, got " + fmt(aspect));
  check_near_far("perspective", near, far);
  // Symmetric frustum: t = n tan(fovy / 2), r = aspect t; n cancels from the x, y scales.
  const double half = fovy_deg * (kPi / 360.0);
  const double cot = std::cos(half) / std::sin(half);
  Mat4 p;
  p(0, 0) = cot / aspect;
  p(1, 1) = cot;
  perspective_depth_row(near, far, reversed_z, p(2, 2), p(2, 3));
  p(3, 2) = -1.0;
  return p;
}

Mat4 orthographic(double l, double r, double b, double t, double n, double f, bool reversed_z) {
  const bool finite = std::isfinite(l) && std::isfinite(r) && std::isfinite(b) &&
                      std::isfinite(t) && std::isfinite(n) && std::isfinite(f);
  if (!finite || !(l != r) || !(b != t) || !(n != f))
    fail("orthographic: l, r, b, t, n, f must be finite with l != r, b != t, n != f; got l=" +
         fmt(l) + " r=" + fmt(r) + " b=" + fmt(b) + " t=" + fmt(t) + " n=" + fmt(n) +
         " f=" + fmt(f));
  // z_ndc is affine in z_e: -n -> -1 and -f -> +1 (reversed: swapped).
  const double s = reversed_z ? -1.0 : 1.0;
  Mat4 p;
  p(0, 0) = 2.0 / (r - l);
  p(0, 3) = -(r + l) / (r - l);
  p(1, 1) = 2.0 / (t - b);
  p(1, 3) = -(t + b) / (t - b);
  p(2, 2) = -s * 2.0 / (f - n);
  p(2, 3) = -s * (f + n) / (f - n);
  p(3, 3) = 1.0;
  return p;
}

Mat4 look_at(Point3d eye, Point3d target, Vector3d up) {
  const glm::dvec3 e = detail::to_glm(eye), c = detail::to_glm(target), u = detail::to_glm(up);
  const glm::dvec3 d = c - e;
  const double dlen = glm::length(d);
  if (!(dlen > 0.0) || !std::isfinite(dlen))
    fail("look_at: eye and target must be finite and distinct");
  const glm::dvec3 f = d / dlen;
  const glm::dvec3 s = glm::cross(f, u);
  const double slen = glm::length(s);
  // Relative test: |f x up| = |up| sin(angle); refuse angles below ~1e-9 rad.
  if (!(slen > 1e-9 * glm::length(u)) || !std::isfinite(slen))
    fail("look_at: up must be finite, non-zero and not parallel to target - eye");
  const glm::dvec3 r = s / slen;
  const glm::dvec3 t = glm::cross(r, f);
  // V = [r; t; -f] * T(-eye)
  Mat4 v;
  const glm::dvec3 rows[3] = {r, t, -f};
  for (int i = 0; i < 3; ++i) {
    v(i, 0) = rows[i].x;
    v(i, 1) = rows[i].y;
    v(i, 2) = rows[i].z;
    v(i, 3) = -glm::dot(rows[i], e);
  }
  v(3, 3) = 1.0;
  return v;
}

Mat4 translate(double x, double y, double z) {
  Mat4 t = Mat4::identity();
  t(0, 3) = x;
  t(1, 3) = y;
  t(2, 3) = z;
  return t;
}

Mat4 rotate(double deg, Vector3d axis) {
  const glm::dvec3 a = detail::to_glm(axis);
  const double len = glm::length(a);
  if (!(len > 0.0) || !std::isfinite(len)) fail("rotate: axis must be finite and non-zero");
  if (!std::isfinite(deg)) fail("rotate: deg must be finite, got " + fmt(deg));
  // Rodrigues' formula. Exact quarter turns give exact 0 / +-1 entries, so that
  // rotate(90, z) maps (x, y) to exactly (-y, x).
  const glm::dvec3 k = a / len;
  const double turns = deg / 90.0;
  double c, s;
  if (turns == std::floor(turns)) {
    const long q = static_cast<long>(std::fmod(std::fmod(turns, 4.0) + 4.0, 4.0));
    const double cs[4] = {1.0, 0.0, -1.0, 0.0};
    c = cs[q];
    s = cs[(q + 3) % 4];
  } else {
    const double rad = deg * (kPi / 180.0);
    c = std::cos(rad);
    s = std::sin(rad);
  }
  const double omc = 1.0 - c;
  Mat4 m = Mat4::identity();
  m(0, 0) = c + k.x * k.x * omc;
  m(0, 1) = k.x * k.y * omc - k.z * s;
  m(0, 2) = k.x * k.z * omc + k.y * s;
  m(1, 0) = k.y * k.x * omc + k.z * s;
  m(1, 1) = c + k.y * k.y * omc;
  m(1, 2) = k.y * k.z * omc - k.x * s;
  m(2, 0) = k.z * k.x * omc - k.y * s;
  m(2, 1) = k.z * k.y * omc + k.x * s;
  m(2, 2) = c + k.z * k.z * omc;
  return m;
}

Mat4 scale(double x, double y, double z) {
  Mat4 s;
  s(0, 0) = x;
  s(1, 1) = y;
  s(2, 2) = z;
  s(3, 3) = 1.0;
  return s;
}

Mat4 inverse_affine(const Mat4& m) {
  for (double v : m.m)
    if (!std::isfinite(v)) throw std::invalid_argument("inverse_affine: the matrix has a non-finite entry");
  if (m(3, 0) != 0 || m(3, 1) != 0 || m(3, 2) != 0 || m(3, 3) != 1)
    throw std::invalid_argument("inverse_affine: the matrix is not affine (last row must be 0 0 0 1)");
  // The 3x3 part by its adjugate; the translation follows.
  const double a = m(0, 0), b = m(0, 1), c = m(0, 2), d = m(1, 0), e = m(1, 1), f = m(1, 2), g = m(2, 0),
               h = m(2, 1), k = m(2, 2);
  // Cofactors as negated differences: x - y and -(y - x) differ in the sign of a zero, and
  // the scene's instance normals (bit for bit those of the mesh) depend on these zeros.
  const double A = e * k - f * h, B = -(d * k - f * g), C = d * h - e * g;
  const double det = a * A + b * B + c * C;
  if (det == 0.0 || !std::isfinite(det)) throw std::invalid_argument("inverse_affine: the matrix is singular");
  const double id = 1.0 / det;
  Mat4 inv = Mat4::identity();
  inv(0, 0) = A * id, inv(0, 1) = -(b * k - c * h) * id, inv(0, 2) = (b * f - c * e) * id;
  inv(1, 0) = B * id, inv(1, 1) = (a * k - c * g) * id, inv(1, 2) = -(a * f - c * d) * id;
  inv(2, 0) = C * id, inv(2, 1) = -(a * h - b * g) * id, inv(2, 2) = (a * e - b * d) * id;
  for (int r = 0; r < 3; ++r) inv(r, 3) = -(inv(r, 0) * m(0, 3) + inv(r, 1) * m(1, 3) + inv(r, 2) * m(2, 3));
  return inv;
}

}  // namespace gfxcore

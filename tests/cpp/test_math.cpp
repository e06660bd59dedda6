// Transforms and the vertex stage, against the seed's worked numbers (Problems 1 and 4)
// and a double-precision reference computed here.
#include <gfxcore/cpu.h>
#include <gfxcore/math.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

using namespace gfxcore;

namespace {

struct Vec4 {
  double x, y, z, w;
};

Vec4 mul(const Mat4& m, Vec4 p) {
  return {m(0, 0) * p.x + m(0, 1) * p.y + m(0, 2) * p.z + m(0, 3) * p.w,
          m(1, 0) * p.x + m(1, 1) * p.y + m(1, 2) * p.z + m(1, 3) * p.w,
          m(2, 0) * p.x + m(2, 1) * p.y + m(2, 2) * p.z + m(2, 3) * p.w,
          m(3, 0) * p.x + m(3, 1) * p.y + m(3, 2) * p.z + m(3, 3) * p.w};
}

// Stored depth of an eye-space depth z_e under projection p, in double.
double stored_depth(const Mat4& p, double ze) {
  const Vec4 c = mul(p, {0, 0, ze, 1});
  return (c.z / c.w + 1) / 2;
}

ScreenPoint project_one(Point3f p, const Mat4& mvp, int w, int h) {
  ScreenPoint out{};
  project(StridedView<const Point3f>(&p, 1), mvp, w, h, StridedView<ScreenPoint>(&out, 1));
  return out;
}

// Same bits, or both NaN (a NaN's sign and payload depend on the instruction that made it).
bool same_bits(float a, float b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return std::memcmp(&a, &b, sizeof a) == 0;
}

class IsaCap : public ::testing::Test {
 protected:
  void TearDown() override { set_max_isa(Isa::avx512); }
};

}  // namespace

// Problem 1: p = (0.5, 0.25, 0) through M = T(1,0,0) Rz(90), V = camera at (0,0,5),
// P = perspective(60, 1.5, 1, 50), onto 1920 x 1080.
TEST(Transforms, SeedProblem1) {
  const Mat4 M = translate(1, 0, 0) * rotate(90, {0, 0, 1});
  // Rz(90) is exact: (x, y) -> (-y, x).
  EXPECT_EQ(M(0, 0), 0.0);
  EXPECT_EQ(M(0, 1), -1.0);
  EXPECT_EQ(M(1, 0), 1.0);
  const Mat4 V = look_at({0, 0, 5}, {0, 0, 0}, {0, 1, 0});
  const Mat4 P = perspective(60, 1.5, 1, 50);
  EXPECT_NEAR(P(0, 0), 1.1547, 5e-5);
  EXPECT_NEAR(P(1, 1), 1.7321, 5e-5);
  EXPECT_NEAR(P(2, 2), -51.0 / 49.0, 1e-15);
  EXPECT_NEAR(P(2, 3), -100.0 / 49.0, 1e-15);
  EXPECT_EQ(P(3, 2), -1.0);

  const Vec4 world = mul(M, {0.5, 0.25, 0, 1});
  EXPECT_DOUBLE_EQ(world.x, 0.75);
  EXPECT_DOUBLE_EQ(world.y, 0.5);
  const Vec4 clip = mul(P * V * M, {0.5, 0.25, 0, 1});
  EXPECT_NEAR(clip.x, 0.8660, 5e-5);
  EXPECT_NEAR(clip.y, 0.8660, 5e-5);
  EXPECT_NEAR(clip.z, 3.1633, 5e-5);
  EXPECT_NEAR(clip.w, 5.0, 1e-12);
  EXPECT_NEAR(clip.x / clip.w, 0.1732, 5e-5);
  EXPECT_NEAR(clip.z / clip.w, 0.6327, 5e-5);

  for (Isa isa : {Isa::scalar, Isa::avx2}) {
    set_max_isa(isa);
    const ScreenPoint s = project_one({0.5f, 0.25f, 0.0f}, P * V * M, 1920, 1080);
    EXPECT_NEAR(s.x, 1126.3, 0.05) << isa_name(isa);
    EXPECT_NEAR(s.y, 446.5, 0.05) << isa_name(isa);
    EXPECT_NEAR(s.depth, 0.8163, 5e-5) << isa_name(isa);
    EXPECT_EQ(static_cast<int>(s.x), 1126);
    EXPECT_EQ(static_cast<int>(s.y), 446);  // pixel row 446 (center 446.5); the seed rounds to 447
  }
  set_max_isa(Isa::avx512);
}

// Problem 4: stored depths for n = 1, f = 50 and the near/far precision ratio.
TEST(Transforms, SeedProblem4) {
  const Mat4 P = perspective(60, 1.5, 1, 50);
  EXPECT_NEAR(stored_depth(P, -1), 0.000, 5e-4);
  EXPECT_NEAR(stored_depth(P, -2), 0.510, 5e-4);
  EXPECT_NEAR(stored_depth(P, -10), 0.918, 5e-4);
  EXPECT_NEAR(stored_depth(P, -50), 1.000, 5e-4);
  const double near_band = stored_depth(P, -1.1) - stored_depth(P, -1);
  const double far_band = stored_depth(P, -49.1) - stored_depth(P, -49);
  EXPECT_NEAR(near_band, 0.09276, 5e-6);
  EXPECT_NEAR(far_band, 4.24e-5, 5e-8);
  // The ratio is exactly 49 * 49.1 / 1.1 = 2187.18 (the n / z_e terms cancel); the seed's
  // "about 2190" is that to three significant figures.
  EXPECT_NEAR(near_band / far_band, 49 * 49.1 / 1.1, 1e-6);
  EXPECT_EQ(std::lround(near_band / far_band / 10) * 10, 2190);
}

TEST(Transforms, ReversedAndInfinite) {
  const double inf = std::numeric_limits<double>::infinity();
  const Mat4 fwd = perspective(60, 1.5, 1, 50);
  const Mat4 rev = perspective(60, 1.5, 1, 50, true);
  for (double ze : {-1.0, -1.5, -7.0, -50.0}) EXPECT_NEAR(stored_depth(rev, ze), 1.0 - stored_depth(fwd, ze), 1e-12);
  const Mat4 finf = perspective(60, 1.5, 1, inf);
  const Mat4 rinf = perspective(60, 1.5, 1, inf, true);
  EXPECT_NEAR(stored_depth(finf, -1), 0.0, 1e-15);
  EXPECT_NEAR(stored_depth(rinf, -1), 1.0, 1e-15);
  EXPECT_NEAR(stored_depth(finf, -1e9), 1.0, 1e-8);
  EXPECT_NEAR(stored_depth(rinf, -1e9), 0.0, 1e-8);
  // The infinite matrix is the limit of finite ones.
  const Mat4 big = perspective(60, 1.5, 1, 1e12);
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(finf.m[i], big.m[i], 1e-9);
}

// Reversed-Z with an infinite far plane keeps float's relative precision far away:
// the vertex stage forms depth = near / w without cancellation.
TEST(Transforms, ReversedInfiniteDepthPrecision) {
  const Mat4 rinf = perspective(60, 1.0, 0.1, std::numeric_limits<double>::infinity(), true);
  for (double ze : {-10.0, -1e3, -1e5}) {
    const ScreenPoint s = project_one({0, 0, static_cast<float>(ze)}, rinf, 64, 64);
    const double exact = 0.1 / -ze;
    EXPECT_NEAR(s.depth / exact, 1.0, 4e-7) << ze;
  }
  // Two surfaces 1 unit apart at 10^4 units: their true depth difference, 1e-9, is far
  // below float's spacing near 1 (6e-8), so forward Z cannot resolve it (the measured
  // difference is 0 or an ulp of noise), while reversed-Z measures it to 0.1%.
  const Mat4 finf = perspective(60, 1.0, 0.1, std::numeric_limits<double>::infinity(), false);
  const float a = -10000.0f, b = -10001.0f;
  const double exact = 0.1 / 10000.0 - 0.1 / 10001.0;
  const double rev = double(project_one({0, 0, a}, rinf, 64, 64).depth) - project_one({0, 0, b}, rinf, 64, 64).depth;
  const double fwd = double(project_one({0, 0, b}, finf, 64, 64).depth) - project_one({0, 0, a}, finf, 64, 64).depth;
  EXPECT_NEAR(rev / exact, 1.0, 1e-3);
  EXPECT_GT(std::abs(fwd - exact), 10 * exact);
}

TEST(Transforms, FrustumMatchesPerspective) {
  const double t = std::tan(30.0 * M_PI / 180.0), r = 1.5 * t;
  const Mat4 a = frustum(-r, r, -t, t, 1, 50), b = perspective(60, 1.5, 1, 50);
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(a.m[i], b.m[i], 1e-12);
  // Off-center: the window corners land on the NDC corners.
  const Mat4 c = frustum(-1, 3, -2, 0.5, 2, 10);
  const Vec4 p = mul(c, {3, 0.5, -2, 1});  // top-right corner of the near window
  EXPECT_NEAR(p.x / p.w, 1.0, 1e-12);
  EXPECT_NEAR(p.y / p.w, 1.0, 1e-12);
  EXPECT_NEAR(p.z / p.w, -1.0, 1e-12);
}

TEST(Transforms, Orthographic) {
  const Mat4 o = orthographic(-2, 2, -1, 1, 0.5, 10);
  const Vec4 a = mul(o, {2, -1, -0.5, 1}), b = mul(o, {-2, 1, -10, 1});
  EXPECT_DOUBLE_EQ(a.x, 1);
  EXPECT_DOUBLE_EQ(a.y, -1);
  EXPECT_DOUBLE_EQ(a.z, -1);
  EXPECT_DOUBLE_EQ(b.z, 1);
  EXPECT_DOUBLE_EQ(a.w, 1);
  const Mat4 r = orthographic(-2, 2, -1, 1, 0.5, 10, true);
  EXPECT_DOUBLE_EQ(mul(r, {0, 0, -0.5, 1}).z, 1);
  EXPECT_DOUBLE_EQ(mul(r, {0, 0, -10, 1}).z, -1);
}

TEST(Transforms, LookAtBasis) {
  const Mat4 v = look_at({1, 2, 3}, {4, -2, 3}, {0, 0, 1});
  // The eye goes to the origin, the target onto -z at its distance (5).
  const Vec4 e = mul(v, {1, 2, 3, 1}), t = mul(v, {4, -2, 3, 1});
  EXPECT_NEAR(e.x, 0, 1e-12);
  EXPECT_NEAR(e.y, 0, 1e-12);
  EXPECT_NEAR(e.z, 0, 1e-12);
  EXPECT_NEAR(t.x, 0, 1e-12);
  EXPECT_NEAR(t.y, 0, 1e-12);
  EXPECT_NEAR(t.z, -5, 1e-12);
  // The rotation part is orthonormal with determinant +1 (right-handed).
  const double det = v(0, 0) * (v(1, 1) * v(2, 2) - v(1, 2) * v(2, 1)) -
                     v(0, 1) * (v(1, 0) * v(2, 2) - v(1, 2) * v(2, 0)) +
                     v(0, 2) * (v(1, 0) * v(2, 1) - v(1, 1) * v(2, 0));
  EXPECT_NEAR(det, 1.0, 1e-12);
  // Up maps to +y.
  const Vec4 u = mul(v, {0, 0, 1, 0});
  EXPECT_GT(u.y, 0.99);
}

TEST(Transforms, RotateRightHanded) {
  const Mat4 r = rotate(30, {0, 0, 2});
  const Vec4 p = mul(r, {1, 0, 0, 1});
  EXPECT_NEAR(p.x, std::cos(M_PI / 6), 1e-15);
  EXPECT_NEAR(p.y, std::sin(M_PI / 6), 1e-15);
  const Mat4 q = rotate(-270, {1, 0, 0});  // == +90 about x: y -> z
  const Vec4 y = mul(q, {0, 1, 0, 0});
  EXPECT_EQ(y.y, 0.0);
  EXPECT_EQ(y.z, 1.0);
}

TEST(Transforms, InvalidArguments) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(perspective(0, 1, 1, 2), std::invalid_argument);
  EXPECT_THROW(perspective(180, 1, 1, 2), std::invalid_argument);
  EXPECT_THROW(perspective(60, 0, 1, 2), std::invalid_argument);
  EXPECT_THROW(perspective(60, 1, 0, 2), std::invalid_argument);
  EXPECT_THROW(perspective(60, 1, 2, 2), std::invalid_argument);
  EXPECT_THROW(perspective(nan, 1, 1, 2), std::invalid_argument);
  EXPECT_THROW(perspective(60, 1, 1, nan), std::invalid_argument);
  EXPECT_THROW(frustum(1, 1, -1, 1, 1, 2), std::invalid_argument);
  EXPECT_THROW(orthographic(-1, 1, -1, 1, 2, 2), std::invalid_argument);
  EXPECT_THROW(look_at({0, 0, 0}, {0, 0, 0}, {0, 1, 0}), std::invalid_argument);
  EXPECT_THROW(look_at({0, 0, 0}, {0, 1, 0}, {0, 1, 0}), std::invalid_argument);
  EXPECT_THROW(rotate(10, {0, 0, 0}), std::invalid_argument);
  EXPECT_THROW(rotate(nan, {0, 0, 1}), std::invalid_argument);
  Point3f p{};
  ScreenPoint s{};
  EXPECT_THROW(project({&p, 1}, Mat4::identity(), 0, 10, {&s, 1}), std::invalid_argument);
  EXPECT_THROW(project({&p, 1}, Mat4::identity(), 10, 10, {&s, 0}), std::invalid_argument);
  Mat4 non_finite = Mat4::identity();
  non_finite(3, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(project({&p, 1}, non_finite, 10, 10, {&s, 1}), std::invalid_argument);  // issue 22
}

// The AVX2 and scalar kernels agree bit for bit, on every lane position and tail length,
// for packed and strided views, with NaN, infinities and points behind the eye.
TEST_F(IsaCap, ProjectIsaVariantsBitIdentical) {
  if (supported_isa() < Isa::avx2) GTEST_SKIP() << "CPU without AVX2";
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  const float special[] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                           -std::numeric_limits<float>::infinity(), 0.0f, -0.0f, 1e30f, -1e-30f};
  const Mat4 mvp = perspective(70, 1.3, 0.1, 100) * look_at({0.3, 0.2, 4}, {0, 0, 0}, {0, 1, 0});
  for (std::size_t n : {1u, 7u, 8u, 9u, 31u, 1000u}) {
    for (std::size_t stride_floats : {3u, 4u, 7u}) {
      std::vector<float> in(n * stride_floats);
      for (float& f : in) f = u(rng);
      for (std::size_t i = 0; i < n; i += 5) in[i * stride_floats + i % 3] = special[i % 7];
      for (std::size_t i = 2; i < n; i += 11) {  // infinities of both signs in one point: inf - inf
        in[i * stride_floats + 0] = -special[1];
        in[i * stride_floats + 2] = special[1];
      }
      const StridedView<const Point3f> view(reinterpret_cast<const Point3f*>(in.data()), n,
                                            stride_floats * sizeof(float));
      std::vector<ScreenPoint> a(n), b(n);
      set_max_isa(Isa::scalar);
      project(view, mvp, 800, 600, {a.data(), n});
      set_max_isa(Isa::avx2);
      project(view, mvp, 800, 600, {b.data(), n});
      for (std::size_t i = 0; i < n; ++i) {
        ASSERT_TRUE(same_bits(a[i].x, b[i].x) && same_bits(a[i].y, b[i].y) && same_bits(a[i].depth, b[i].depth))
            << "n=" << n << " stride=" << stride_floats << " i=" << i;
      }
    }
  }
}

// Against a double-precision reference, and w <= 0 gives NaN without dividing.
TEST_F(IsaCap, ProjectMatchesReference) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  const Mat4 mvp = perspective(50, 16.0 / 9, 0.5, 20) * look_at({1, 1, 6}, {0, 0.5, 0}, {0, 1, 0}) * rotate(25, {1, 1, 0});
  const int w = 1280, h = 720;
  std::vector<Point3f> pts(513);
  for (auto& p : pts) p = {u(rng), u(rng), u(rng)};
  pts[3] = {1, 1, 6.5f};  // behind the camera
  pts[4] = {1, 1, 6};     // in the eye plane: w = 0
  for (Isa isa : {Isa::scalar, Isa::avx2}) {
    set_max_isa(isa);
    std::vector<ScreenPoint> s(pts.size());
    project({pts.data(), pts.size()}, mvp, w, h, {s.data(), s.size()});
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const Vec4 c = mul(mvp, {pts[i].x, pts[i].y, pts[i].z, 1});
      if (!(c.w > 1e-6)) {
        EXPECT_TRUE(std::isnan(s[i].x) && std::isnan(s[i].y) && std::isnan(s[i].depth)) << i;
        continue;
      }
      const double x = (c.x / c.w + 1) / 2 * w, y = (1 - c.y / c.w) / 2 * h, d = (c.z / c.w + 1) / 2;
      EXPECT_NEAR(s[i].x, x, 2e-6 * (std::abs(x) + w)) << i;
      EXPECT_NEAR(s[i].y, y, 2e-6 * (std::abs(y) + h)) << i;
      EXPECT_NEAR(s[i].depth, d, 2e-6 * (std::abs(d) + 1)) << i;
    }
  }
}

TEST_F(IsaCap, ProjectInPlace) {
  const Mat4 mvp = perspective(60, 1, 1, 10) * translate(0, 0, -3);
  std::vector<float> buf = {0, 0, 0, 1, 1, 1, -1, 0.5f, 0.25f, 0.1f, 0.2f, 0.3f, 0, 0, 0, 1, 1, 1, -1, 0.5f, 0.25f, 0.1f, 0.2f, 0.3f, 0.5f, 0.5f, 0.5f};
  const std::size_t n = buf.size() / 3;
  std::vector<ScreenPoint> ref(n);
  project({reinterpret_cast<const Point3f*>(buf.data()), n}, mvp, 100, 50, {ref.data(), n});
  project({reinterpret_cast<const Point3f*>(buf.data()), n}, mvp, 100, 50, {reinterpret_cast<ScreenPoint*>(buf.data()), n});
  EXPECT_EQ(std::memcmp(ref.data(), buf.data(), n * sizeof(ScreenPoint)), 0);
}

// The rasterizer against the reference of raster_reference.h (bit for bit), and its
// properties: shared edges covered exactly once, clipping, depth, threads, attributes,
// the deferred clear (bad input: test_raster_api.cpp).
#include <gfxcore/clip.h>
#include <gfxcore/cpu.h>
#include <gfxcore/raster.h>

#include "raster_reference.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

using namespace gfxcore;

namespace {

constexpr int kW = 203, kH = 131;  // not multiples of the tile or block size

// Clip coordinates (w = 1 unless given) of screen position (sx, sy) in pixels.
ClipPoint at_pixel(double sx, double sy, double z_ndc, int w, int h, double cw = 1.0) {
  return {float((2.0 * sx / w - 1.0) * cw), float((1.0 - 2.0 * sy / h) * cw), float(z_ndc * cw), float(cw)};
}

struct Scene {
  std::vector<ClipPoint> pts;
  std::vector<Triangle> tris;
  void add(ClipPoint a, ClipPoint b, ClipPoint c) {
    const auto n = static_cast<std::uint32_t>(pts.size());
    pts.insert(pts.end(), {a, b, c});
    tris.push_back({{n, n + 1, n + 2}});
  }
};

// Thousands of triangles of every awkward kind, all needing no clipping (the reference
// does not clip): tiny, thin, huge, partly or wholly off screen, vertices on pixel centers
// and on 1/512-pixel ties, random winding, random depths and perspective w.
Scene random_scene(unsigned seed, int count, int w, int h) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Scene s;
  auto coord = [&](double lo, double hi, int kind) {
    double v = lo + (hi - lo) * u(rng);
    if (kind == 1) v = std::floor(v) + 0.5;                       // a pixel center
    if (kind == 2) v = std::floor(v * 256) / 256 + 1.0 / 512;     // a snapping tie
    if (kind == 3) v = std::floor(v * 256) / 256;                 // exactly on the grid
    return v;
  };
  for (int i = 0; i < count; ++i) {
    const int shape = i % 5, kind = (i / 5) % 4;
    double cx = coord(-20, w + 20, kind), cy = coord(-20, h + 20, kind);
    double size = shape == 0 ? 0.3 + 2 * u(rng) : shape == 1 ? 3 + 20 * u(rng) : shape == 2 ? 200 + 3000 * u(rng) : 8 * u(rng);
    ClipPoint v[3];
    for (int k = 0; k < 3; ++k) {
      double x = coord(cx - size, cx + size, kind), y = coord(cy - size, cy + size, kind);
      if (shape == 3 && k == 2) {  // a sliver: nearly collinear third vertex
        x = 0.5 * (v[0].x + v[1].x);
        y = coord(cy - 0.01, cy + 0.01, 0);
        const auto a = v[0], b = v[1];
        const double sx0 = (a.x / a.w + 1) * w / 2, sy0 = (1 - a.y / a.w) * h / 2;
        const double sx1 = (b.x / b.w + 1) * w / 2, sy1 = (1 - b.y / b.w) * h / 2;
        const double t = u(rng);
        x = sx0 + t * (sx1 - sx0);
        y = sy0 + t * (sy1 - sy0) + (u(rng) - 0.5) * 0.02;
      }
      const double cw = shape == 4 ? 0.5 + 4 * u(rng) : 1.0;  // perspective: varying w
      v[k] = at_pixel(x, y, 2 * u(rng) - 1, w, h, cw);
    }
    s.add(v[0], v[1], v[2]);
  }
  return s;
}

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_equal(const Rasterizer& r, const reference::Image& ref, const char* what) {
  const std::size_t n = std::size_t(r.width()) * r.height();
  std::size_t bad = 0, first = n;
  for (std::size_t p = 0; p < n; ++p)
    if (r.triangle_id()[p] != ref.tri[p] || r.draw_id()[p] != ref.draw[p] || !same_bits(r.depth()[p], ref.depth[p])) {
      if (bad++ == 0) first = p;
    }
  EXPECT_EQ(bad, 0u) << what << ": first mismatch at pixel (" << first % r.width() << ", " << first / r.width()
                     << "): triangle " << (first < n ? r.triangle_id()[first] : 0) << " vs "
                     << (first < n ? ref.tri[first] : 0);
}

DrawCall clip_call(const Scene& s, CullMode cull, DepthTest test) {
  DrawCall c;
  c.clip_positions = {s.pts.data(), s.pts.size()};
  c.triangles = {s.tris.data(), s.tris.size()};
  c.cull = cull;
  c.depth_test = test;
  return c;
}

class Raster : public ::testing::TestWithParam<std::tuple<Isa, int>> {
 protected:
  void SetUp() override {
    if (supported_isa() < std::get<0>(GetParam())) GTEST_SKIP() << "ISA not supported";
    set_max_isa(std::get<0>(GetParam()));
  }
  void TearDown() override { set_max_isa(Isa::avx512); }
  int threads() const { return std::get<1>(GetParam()); }
};

}  // namespace

TEST_P(Raster, MatchesReferenceBitForBit) {
  const CullMode culls[] = {CullMode::none, CullMode::back, CullMode::front};
  const DepthTest tests[] = {DepthTest::less, DepthTest::greater, DepthTest::off};
  for (int round = 0; round < 3; ++round) {
    const Scene s = random_scene(100 + round, 3000, kW, kH);
    Rasterizer r(kW, kH, threads());
    const float clear = tests[round] == DepthTest::greater ? 0.0f : 1.0f;
    r.clear(clear);
    reference::Image ref(kW, kH, clear);
    // Three draws, so draw ids and accumulation are checked too. The tile pass draws a
    // tile with many triangles into a tile-local copy and one with few in place: the
    // first draw's tiles (~750 triangles each) start their copies from the clear values,
    // the second's (~125) from the framebuffer, the third's (~10) are drawn in place.
    const DrawStats st = r.draw(clip_call(s, culls[round], tests[round]));
    reference::draw(ref, s.pts, s.tris, culls[round], tests[round], 0);
    const Scene s2 = random_scene(200 + round, 500, kW, kH);
    r.draw(clip_call(s2, culls[(round + 1) % 3], tests[round]));
    reference::draw(ref, s2.pts, s2.tris, culls[(round + 1) % 3], tests[round], 1);
    const Scene s3 = random_scene(300 + round, 40, kW, kH);
    r.draw(clip_call(s3, culls[round], tests[round]));
    reference::draw(ref, s3.pts, s3.tris, culls[round], tests[round], 2);
    expect_equal(r, ref, "random triangles");
    EXPECT_EQ(st.triangles_clipped, 0u);
  }
}

// Fragments counted with the depth test off equal the covered pixels: each pixel of a
// mesh is hit by exactly one triangle. And every pixel center strictly inside the
// mesh's outline is covered, none strictly outside.
namespace {

struct Mesh {
  std::vector<std::array<double, 2>> v;  // screen positions (pixels)
  std::vector<Triangle> tris;
};

// A (nx x ny) grid over [x0, x1] x [y0, y1] with interior vertices jittered (by up to
// `jitter` per axis) or moved to the nearest pixel center, random diagonals and winding.
Mesh grid(std::mt19937& rng, int nx, int ny, double x0, double y0, double x1, double y1, double jitter, bool centers) {
  std::uniform_real_distribution<double> u(-1, 1);
  Mesh m;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      double x = x0 + (x1 - x0) * i / nx, y = y0 + (y1 - y0) * j / ny;
      if (i > 0 && i < nx && j > 0 && j < ny) {
        if (centers) {
          x = std::floor(x) + 0.5;
          y = std::floor(y) + 0.5;
        } else {
          x += jitter * u(rng);
          y += jitter * u(rng);
        }
      }
      m.v.push_back({x, y});
    }
  auto id = [&](int i, int j) { return std::uint32_t(j * (nx + 1) + i); };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const std::uint32_t a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      Triangle t1{{a, b, c}}, t2{{a, c, d}};
      if (u(rng) < 0) t1 = {{a, b, d}}, t2 = {{b, c, d}};
      if (u(rng) < 0) std::swap(t1.v[1], t1.v[2]);
      if (u(rng) < 0) std::swap(t2.v[1], t2.v[2]);
      m.tris.push_back(t1);
      m.tris.push_back(t2);
    }
  return m;
}

// A fan of `n` slivers around (cx, cy), radius r, random winding per triangle.
Mesh fan(std::mt19937& rng, int n, double cx, double cy, double r) {
  Mesh m;
  m.v.push_back({cx, cy});
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    m.v.push_back({cx + r * std::cos(a), cy + r * std::sin(a)});
  }
  std::uniform_int_distribution<int> coin(0, 1);
  for (int i = 0; i < n; ++i) {
    Triangle t{{0, std::uint32_t(1 + i), std::uint32_t(1 + (i + 1) % n)}};
    if (coin(rng)) std::swap(t.v[1], t.v[2]);
    m.tris.push_back(t);
  }
  return m;
}

// Winding number of the snapped outline at a pixel center; `on` reports a center on it.
int winding(const std::vector<std::array<std::int64_t, 2>>& poly, std::int64_t px, std::int64_t py, bool& on) {
  int wn = 0;
  on = false;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const auto& a = poly[i];
    const auto& b = poly[(i + 1) % poly.size()];
    const std::int64_t cross = (b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0]);
    if (cross == 0 && std::min(a[0], b[0]) <= px && px <= std::max(a[0], b[0]) && std::min(a[1], b[1]) <= py &&
        py <= std::max(a[1], b[1]))
      on = true;
    if (a[1] <= py) {
      if (b[1] > py && cross > 0) ++wn;
    } else if (b[1] <= py && cross < 0) {
      --wn;
    }
  }
  return wn;
}

void check_exactly_once(const Mesh& m, const std::vector<std::array<double, 2>>& outline, int threads) {
  constexpr int w = 96, h = 80;
  std::vector<ClipPoint> pts;
  for (const auto& v : m.v) pts.push_back(at_pixel(v[0], v[1], 0.0, w, h));
  Rasterizer r(w, h, threads);
  DrawCall c;
  c.clip_positions = {pts.data(), pts.size()};
  c.triangles = {m.tris.data(), m.tris.size()};
  c.cull = CullMode::none;
  c.depth_test = DepthTest::off;
  const DrawStats st = r.draw(c);
  std::uint64_t covered = 0;
  std::vector<std::array<std::int64_t, 2>> poly;
  for (const auto& p : outline) {
    // Snap the outline as the rasterizer snaps vertices.
    const ClipPoint cp = at_pixel(p[0], p[1], 0, w, h);
    const reference::Hom hs = reference::to_screen(cp, w, h);
    poly.push_back({reference::snap(hs.X / hs.W), reference::snap(hs.Y / hs.W)});
  }
  int cracks = 0, spills = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool hit = r.triangle_id()[std::size_t(y) * w + x] >= 0;
      covered += hit;
      bool on;
      const int wn = winding(poly, std::int64_t(x) * 256 + 128, std::int64_t(y) * 256 + 128, on);
      if (on) continue;
      if (wn != 0 && !hit) ++cracks;
      if (wn == 0 && hit) ++spills;
    }
  EXPECT_EQ(st.fragments, covered) << "some pixel was covered twice";
  EXPECT_EQ(cracks, 0);
  EXPECT_EQ(spills, 0);
  EXPECT_GT(covered, 0u);
}

}  // namespace

TEST_P(Raster, SharedEdgesCoveredExactlyOnce) {
  std::mt19937 rng(3);
  const std::vector<std::array<double, 2>> square = {{3.25, 2.75}, {90.75, 2.75}, {90.75, 77.25}, {3.25, 77.25}};
  for (int round = 0; round < 4; ++round) {
    check_exactly_once(grid(rng, 9, 7, 3.25, 2.75, 90.75, 77.25, 0.0, true), square, threads());
    // Jitter below a quarter of the cell keeps every quad convex, so either diagonal
    // splits it into two non-overlapping triangles.
    check_exactly_once(grid(rng, 13, 11, 3.25, 2.75, 90.75, 77.25, 1.6, false), square, threads());
    check_exactly_once(grid(rng, 40, 37, 3.25, 2.75, 90.75, 77.25, 0.49, false), square, threads());
  }
  // 360 one-degree slivers around a pixel center, and around an arbitrary point.
  for (const auto& c : {std::array<double, 2>{48.5, 40.5}, std::array<double, 2>{47.123, 39.877}}) {
    const Mesh m = fan(rng, 360, c[0], c[1], 36.0);
    std::vector<std::array<double, 2>> outline(m.v.begin() + 1, m.v.end());
    check_exactly_once(m, outline, threads());
  }
}

TEST_P(Raster, ThreadCountsGiveIdenticalBuffers) {
  const Scene s = random_scene(7, 4000, 300, 200);
  Rasterizer a(300, 200, 1), b(300, 200, threads()), c(300, 200, 8);
  for (Rasterizer* r : {&a, &b, &c}) r->draw(clip_call(s, CullMode::none, DepthTest::less));
  const std::size_t n = 300 * 200;
  EXPECT_EQ(std::memcmp(a.depth(), b.depth(), n * 4), 0);
  EXPECT_EQ(std::memcmp(a.depth(), c.depth(), n * 4), 0);
  EXPECT_EQ(std::memcmp(a.triangle_id(), c.triangle_id(), n * 4), 0);
  EXPECT_EQ(std::memcmp(a.barycentrics(), c.barycentrics(), n * 8), 0);
}

// clear() defers its writes (gfxcore/raster.h): the next draw writes the clear values of
// the tiles it reaches along with its own pixels, an accessor writes the rest, and while
// a view token is held clear() writes every buffer at once.
TEST_P(Raster, DeferredClearReadsAsCleared) {
  const Scene big = random_scene(21, 3000, kW, kH);
  Scene one;  // a triangle in the first tile only
  one.add(at_pixel(10.2, 10.7, 0.3, kW, kH, 1.0), at_pixel(30.9, 12.1, 0.3, kW, kH, 1.0),
          at_pixel(14.4, 40.3, 0.3, kW, kH, 1.0));
  Rasterizer r(kW, kH, threads());
  r.draw(clip_call(big, CullMode::none, DepthTest::less));
  r.clear(0.75f);
  r.draw(clip_call(one, CullMode::none, DepthTest::less));
  reference::Image ref(kW, kH, 0.75f);
  reference::draw(ref, one.pts, one.tris, CullMode::none, DepthTest::less, 0);
  expect_equal(r, ref, "a draw after a deferred clear");
  const std::size_t n = std::size_t(kW) * kH;
  const float* bary = r.barycentrics();
  const std::int32_t* ids = r.triangle_id();
  std::size_t stale = 0;
  for (std::size_t p = 0; p < n; ++p) stale += ids[p] < 0 && (bary[2 * p] != 0.0f || bary[2 * p + 1] != 0.0f);
  EXPECT_EQ(stale, 0u) << "barycentrics of uncovered pixels are not 0";
  // A pointer taken before clear() reads the cleared values after the next accessor call.
  const float* depth = r.depth();
  r.clear(0.5f);
  (void)r.draw_id();
  stale = 0;
  for (std::size_t p = 0; p < n; ++p) stale += depth[p] != 0.5f || ids[p] != -1;
  EXPECT_EQ(stale, 0u) << "after clear() and an accessor call";
  // With a view token held, at once.
  r.draw(clip_call(big, CullMode::none, DepthTest::less));
  ids = r.triangle_id();
  depth = r.depth();
  {
    const std::shared_ptr<const void> token = r.view_token();
    r.clear(0.25f);
    stale = 0;
    for (std::size_t p = 0; p < n; ++p) stale += depth[p] != 0.25f || ids[p] != -1;
    EXPECT_EQ(stale, 0u) << "after clear() with a view token held";
  }
}

// The attribute resolve against the per-pixel formula on the visibility buffer, bit for
// bit: a = b0 a0 + b1 a1 + b2 a2 (b0 = 1 - b1 - b2) of the draw that won the pixel, 0
// where none did. Two draws per frame (the second resolves into tiles the first wrote),
// three channels (not a multiple of the lanes), and a second frame that reuses the first
// frame's buffer (stale values that must read as zeros).
TEST_P(Raster, AttributesMatchTheVisibilityBuffer) {
  // Without random_scene's huge triangles (every fifth), so that pixels stay uncovered.
  auto small = [](const Scene& s) {
    Scene t;
    for (std::size_t i = 0; i < s.tris.size(); ++i)
      if (i % 5 != 2) t.add(s.pts[s.tris[i].v[0]], s.pts[s.tris[i].v[1]], s.pts[s.tris[i].v[2]]);
    return t;
  };
  const Scene a = small(random_scene(31, 2000, kW, kH)), b = small(random_scene(32, 300, kW, kH));
  auto values = [](const Scene& s, float salt) {
    std::vector<float> v(3 * s.pts.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = salt + float(i % 97) * 0.37f - float(i % 13);
    return v;
  };
  const std::vector<float> va = values(a, 1.5f), vb = values(b, -7.25f);
  Rasterizer r(kW, kH, threads());
  for (int frame = 0; frame < 2; ++frame) {
    r.clear();
    DrawCall ca = clip_call(a, CullMode::none, DepthTest::less), cb = clip_call(b, CullMode::none, DepthTest::less);
    ca.attributes = va.data();
    cb.attributes = vb.data();
    ca.attribute_count = cb.attribute_count = 3;
    ca.attribute_stride = cb.attribute_stride = 3;
    if (frame == 1) std::swap(ca, cb);  // the other draw first: different pixels are stale
    r.draw(ca);
    r.draw(cb);
    const std::shared_ptr<const float[]> attr = r.attributes();
    const std::int32_t* draws = r.draw_id();
    const std::int32_t* tris = r.triangle_id();
    const float* bary = r.barycentrics();
    std::size_t bad = 0, covered = 0;
    for (std::size_t p = 0; p < std::size_t(kW) * kH; ++p)
      for (std::size_t ch = 0; ch < 3; ++ch) {
        float want = 0.0f;
        if (draws[p] >= 0) {
          const bool first = (draws[p] == 0) == (frame == 0);
          const Scene& s = first ? a : b;
          const std::vector<float>& v = first ? va : vb;
          const Triangle& t = s.tris[std::size_t(tris[p])];
          const float b1 = bary[2 * p], b2 = bary[2 * p + 1], b0 = 1.0f - b1 - b2;
          want = b0 * v[3 * t.v[0] + ch] + b1 * v[3 * t.v[1] + ch] + b2 * v[3 * t.v[2] + ch];
          covered += ch == 0;
        }
        bad += !same_bits(attr[3 * p + ch], want);
      }
    EXPECT_EQ(bad, 0u) << "frame " << frame;
    EXPECT_GT(covered, std::size_t(kW) * kH / 4);
    EXPECT_LT(covered, std::size_t(kW) * kH * 9 / 10);
  }
}

// The setup's 8-wide first pass and the tile kernel's small-triangle path at their
// edges: small triangles straddling tile (64 and 128 px), block (8 px) and framebuffer borders,
// a count that leaves a tail in the last 256-triangle batch and in its last 8 lanes, and
// slivers whose snapped area is exactly 0, +1 or -1 (1/65536 px^2), small ones through
// pixel centers and ones spanning most of the guard band, where the products of the
// area are near 2^46 and only an exact evaluation gets the sign. On a 256 x 256
// framebuffer, positions on the 1/256-px grid map to exactly those snapped values.
TEST_P(Raster, SmallTrianglesAndExactAreaCulling) {
  constexpr int kS = 256;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  auto grid = [](double v) { return std::floor(v * 256) / 256; };
  auto pt = [&](double x, double y, double z) { return at_pixel(x, y, z, kS, kS); };
  Scene s;
  const double borders[] = {0, 8, 64, 128, 192, 256};
  for (int i = 0; i < 1503; ++i) {
    const double cx = borders[i % 6] + 12 * (u(rng) - 0.5), cy = borders[(i / 6) % 6] + 12 * (u(rng) - 0.5);
    const double r = 0.5 + 4.5 * u(rng);
    ClipPoint v[3];
    for (auto& p : v) p = pt(grid(cx + r * (u(rng) - 0.5) * 2), grid(cy + r * (u(rng) - 0.5) * 2), 2 * u(rng) - 1);
    s.add(v[0], v[1], v[2]);
  }
  // Slivers b, a, c with a on a pixel center between b = a + (sx K, K - 1) and
  // c = a - (sx (K + 1), K) (units of 1/256 px): area (b - a) x (c - a) = -sx, or 0 when
  // c = a - (sx K, K - 1). Such a sliver covers at most the pixel of a (no other center
  // lies on it), and covers it in some orientations, so culling it wrongly shows.
  for (const std::int64_t k : {std::int64_t(20) * 256, (std::int64_t(1) << 22) - (std::int64_t(1) << 16)}) {
    for (int i = 0; i < 120; ++i) {
      const double ax = 8.5 + std::floor(240 * u(rng)), ay = 8.5 + std::floor(240 * u(rng)), z = 2 * u(rng) - 1;
      const double sx = i % 2 ? 1 : -1, kk = double(k);
      const ClipPoint a = pt(ax, ay, z), b = pt(ax + sx * kk / 256, ay + (kk - 1) / 256, z);
      const ClipPoint c = (i / 2) % 3 == 2 ? pt(ax - sx * kk / 256, ay - (kk - 1) / 256, z)
                                           : pt(ax - sx * (kk + 1) / 256, ay - kk / 256, z);
      if ((i / 2) % 3 == 1) s.add(a, c, b);
      else s.add(a, b, c);
    }
  }
  ASSERT_NE(s.tris.size() % 256 % 8, 0u);
  for (const CullMode cull : {CullMode::none, CullMode::back, CullMode::front}) {
    Rasterizer r(kS, kS, threads());
    reference::Image ref(kS, kS, 1.0f);
    r.draw(clip_call(s, cull, DepthTest::less));
    reference::draw(ref, s.pts, s.tris, cull, DepthTest::less, 0);
    expect_equal(r, ref, "small triangles and exact area");
    // The same buffers, barycentrics included, from the scalar variant.
    const Isa isa = std::get<0>(GetParam());
    set_max_isa(Isa::scalar);
    Rasterizer q(kS, kS, 1);
    q.draw(clip_call(s, cull, DepthTest::less));
    set_max_isa(isa);
    const std::size_t n = std::size_t(kS) * kS;
    EXPECT_EQ(std::memcmp(r.depth(), q.depth(), n * 4), 0);
    EXPECT_EQ(std::memcmp(r.triangle_id(), q.triangle_id(), n * 4), 0);
    EXPECT_EQ(std::memcmp(r.barycentrics(), q.barycentrics(), n * 8), 0);
  }
}

// Hierarchical depth (the per-tile and per-block bounds the block walk tests before any
// pixel) may only skip what cannot pass. Layers of large, nearly coplanar triangles, each
// a few float ulps in front of or behind the last, with slightly different slopes, make
// most pixels a near tie: a bound off by more than the float evaluation's error would
// drop the fragments that win by an ulp, and the buffers would differ from the
// reference's. (Adding 1.5e-6, a little more than the margin, to the walk's bound makes
// this fail; the random scenes above notice only errors near 0.01.)
TEST_P(Raster, HierarchicalDepthKeepsNearTies) {
  constexpr int kS = 300, kT = 200;
  // Slopes from flat (a block's depths within an ulp, so its bounds are tight) to steep.
  for (const double slope : {0.0, 1e-5, 3e-3, 0.3})
    for (const DepthTest test : {DepthTest::less, DepthTest::greater}) {
      std::mt19937 rng(test == DepthTest::less ? 21 : 22);
      std::uniform_real_distribution<double> u(0, 1);
      const float clear = test == DepthTest::greater ? 0.0f : 1.0f;
      Rasterizer r(kS, kT, threads());
      r.clear(clear);
      reference::Image ref(kS, kT, clear);
      for (int layer = 0; layer < 24; ++layer) {
        const double off = (std::floor(9 * u(rng)) - 4) * 1.2e-7, tilt = slope * (1 + 1e-5 * (u(rng) - 0.5));
        auto pt = [&](double x, double y) {
          return at_pixel(x, y, 0.1 + tilt * x / kS - 0.7 * slope * y / kT + off, kS, kT);
        };
        // Two triangles over the viewport, split along either diagonal, corners jittered.
        const double j = 4 * u(rng);
        const ClipPoint a = pt(-10 - j, -10), b = pt(kS + 10, -10 + j), c = pt(kS + 10 - j, kT + 10),
                        d = pt(-10, kT + 10 + j);
        Scene s;
        if (layer % 2) {
          s.add(a, b, c);
          s.add(a, c, d);
        } else {
          s.add(a, b, d);
          s.add(b, c, d);
        }
        r.draw(clip_call(s, CullMode::none, test));
        reference::draw(ref, s.pts, s.tris, CullMode::none, test, layer);
      }
      expect_equal(r, ref, test == DepthTest::less ? "near ties, less" : "near ties, greater");
    }
}

// Small triangles do not keep the hierarchical depth bounds of the blocks they write
// until a block walk reads them (the blocks are marked dirty): with the test off they
// can leave depths beyond the old bounds, and a later walk must not reject on those.
// Small triangles at depth 0.9 (0.1) over a clear of 0.5 with the test off, then large
// ones at 0.7 (0.3) with less (greater) that pass everywhere, in a later draw and in the
// same draw.
TEST_P(Raster, HierarchicalDepthAfterSmallTrianglesWithTheTestOff) {
  for (const DepthTest test : {DepthTest::less, DepthTest::greater})
    for (const bool same_draw : {false, true}) {
      const double small_z = test == DepthTest::less ? 0.8 : -0.8, large_z = test == DepthTest::less ? 0.4 : -0.4;
      Scene small, large;
      constexpr int kCell = 7;  // (the small-triangle path takes up to 16 x 16 pixels)
      for (int y = 0; y < kH; y += kCell)
        for (int x = 0; x < kW; x += kCell) {
          const auto at = [&](int px, int py) { return at_pixel(px, py, small_z, kW, kH); };
          const ClipPoint a = at(x, y), b = at(x + kCell, y), c = at(x + kCell, y + kCell), d = at(x, y + kCell);
          small.add(a, b, c);
          small.add(a, c, d);
        }
      large.add(at_pixel(-5, -5, large_z, kW, kH), at_pixel(kW + 5, -5, large_z, kW, kH),
                at_pixel(kW + 5, kH + 5, large_z, kW, kH));
      large.add(at_pixel(-5, -5, large_z, kW, kH), at_pixel(kW + 5, kH + 5, large_z, kW, kH),
                at_pixel(-5, kH + 5, large_z, kW, kH));
      Rasterizer r(kW, kH, threads());
      r.clear(0.5f);
      reference::Image ref(kW, kH, 0.5f);
      r.draw(clip_call(small, CullMode::none, DepthTest::off));
      reference::draw(ref, small.pts, small.tris, CullMode::none, DepthTest::off, 0);
      if (same_draw) {  // small ones (dirty blocks), then the large ones, in one draw
        Scene both = small;
        for (const Triangle& t : large.tris)
          both.add(large.pts[t.v[0]], large.pts[t.v[1]], large.pts[t.v[2]]);
        r.draw(clip_call(both, CullMode::none, test));
        reference::draw(ref, both.pts, both.tris, CullMode::none, test, 1);
      } else {
        r.draw(clip_call(large, CullMode::none, test));
        reference::draw(ref, large.pts, large.tris, CullMode::none, test, 1);
      }
      expect_equal(r, ref, same_draw ? "small then large, one draw" : "small then large");
      EXPECT_EQ(r.draw_id()[std::size_t(kH / 2) * kW + kW / 2], 1);
    }
}

// Draw order through setup's batches: the first pass appends each 8-lane group's drawn
// triangles to the piece batch at once, and a group holding a triangle for the clipper
// goes triangle by triangle, so groups mixing drawn, clipped (guard band, near plane),
// culled and dropped triangles, the 256-piece batch filling up and clipped triangles'
// fans must all keep the draw order. With coplanar ties (two depths) and each test,
// one draw of all the triangles must equal the same triangles drawn one per draw call,
// where the order is the calls' (draw_id of the latter = triangle_id of the former).
TEST_P(Raster, OneDrawEqualsOneTrianglePerDraw) {
  constexpr int kS = 160;
  std::mt19937 rng(19);
  std::uniform_real_distribution<double> u(0, 1);
  Scene s;
  for (int i = 0; i < 1500; ++i) {
    const double kind = u(rng), cx = kS * u(rng), cy = kS * u(rng), z = u(rng) < 0.5 ? 0.0 : -0.5;
    ClipPoint v[3];
    for (int k = 0; k < 3; ++k) v[k] = at_pixel(cx + 30 * (u(rng) - 0.5), cy + 30 * (u(rng) - 0.5), z, kS, kS);
    if (kind < 0.2) {
      v[0] = at_pixel(u(rng) < 0.5 ? -1e5 : 1e5, cy, z, kS, kS);  // beyond the guard band
    } else if (kind < 0.35) {
      v[1] = at_pixel(cx, cy, -3.0, kS, kS);  // in front of the near plane
    } else if (kind < 0.4) {
      v[2] = v[1];  // zero area
    } else if (kind < 0.45) {
      for (auto& p : v) p.x += 4 * p.w;  // off screen
    }
    s.add(v[0], v[1], v[2]);
  }
  for (const CullMode cull : {CullMode::back, CullMode::none})
    for (const DepthTest test : {DepthTest::less, DepthTest::off}) {
      Rasterizer one(kS, kS, threads()), each(kS, kS, threads());
      const DrawStats st = one.draw(clip_call(s, cull, test));
      std::uint64_t clipped = 0, culled = 0;
      for (std::size_t t = 0; t < s.tris.size(); ++t) {
        DrawCall c = clip_call(s, cull, test);
        c.triangles = {s.tris.data() + t, 1};
        const DrawStats e = each.draw(c);
        clipped += e.triangles_clipped;
        culled += e.triangles_culled;
      }
      EXPECT_GT(st.triangles_clipped, 300u);
      EXPECT_EQ(st.triangles_clipped, clipped);
      EXPECT_EQ(st.triangles_culled, culled);
      const std::size_t n = std::size_t(kS) * kS;
      EXPECT_EQ(std::memcmp(one.triangle_id(), each.draw_id(), n * 4), 0) << int(cull) << " " << int(test);
      EXPECT_EQ(std::memcmp(one.depth(), each.depth(), n * 4), 0);
      EXPECT_EQ(std::memcmp(one.barycentrics(), each.barycentrics(), n * 8), 0);
    }
}

INSTANTIATE_TEST_SUITE_P(IsaThreads, Raster,
                         ::testing::Combine(::testing::Values(Isa::scalar, Isa::avx2), ::testing::Values(1, 2)),
                         [](const auto& info) {
                           return std::string(isa_name(std::get<0>(info.param))) + "_threads" +
                                  std::to_string(std::get<1>(info.param));
                         });

// clip_polygon against a plain Sutherland-Hodgman written from clip.h's rules (inside
// when a x + b y + c z + d w >= 0, evaluated left to right; new vertices interpolated
// from the inside end), bit for bit, origins included: convex polygons of 3 to 20
// vertices against up to 8 random planes, so both the small polygons' stack buffers and
// the larger ones' heap buffers are used.
TEST(RasterClip, ClipPolygonMatchesSutherlandHodgman) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  auto dist = [](const ClipPlane& p, const Vec4d& v) { return p.a * v.x + p.b * v.y + p.c * v.z + p.d * v.w; };
  auto reference = [&](std::vector<Vec4d> poly, std::vector<int> orig, const std::vector<ClipPlane>& planes) {
    for (const ClipPlane& pl : planes) {
      std::vector<Vec4d> next;
      std::vector<int> next_orig;
      for (std::size_t i = 0; i < poly.size(); ++i) {
        const Vec4d &a = poly[i], &b = poly[(i + 1) % poly.size()];
        const double da = dist(pl, a), db = dist(pl, b);
        if (da >= 0) {
          next.push_back(a);
          next_orig.push_back(orig[i]);
        }
        if ((da >= 0) != (db >= 0)) {
          const Vec4d& in = da >= 0 ? a : b;
          const Vec4d& out = da >= 0 ? b : a;
          const double t = (da >= 0 ? da : db) / ((da >= 0 ? da : db) - (da >= 0 ? db : da));
          next.push_back({in.x + t * (out.x - in.x), in.y + t * (out.y - in.y), in.z + t * (out.z - in.z),
                          in.w + t * (out.w - in.w)});
          next_orig.push_back(-1);
        }
      }
      poly.swap(next);
      orig.swap(next_orig);
    }
    if (poly.size() < 3) poly.clear();
    return std::make_pair(poly, orig);
  };
  std::size_t clipped = 0, emptied = 0;
  for (int round = 0; round < 400; ++round) {
    const std::size_t n = 3 + std::size_t(round % 18), planes_n = 1 + std::size_t(round % 8);
    std::vector<Vec4d> in;
    const double rx = 0.5 + u(rng) * 0.4, ry = 0.5 + u(rng) * 0.4, z = u(rng), w = 1 + 0.5 * u(rng);
    for (std::size_t i = 0; i < n; ++i) {
      const double a = 6.283185307179586 * double(i) / double(n);
      in.push_back({rx * std::cos(a), ry * std::sin(a), z, w});
    }
    std::vector<ClipPlane> planes;
    for (std::size_t k = 0; k < planes_n; ++k) planes.push_back({u(rng), u(rng), u(rng), 0.4 * u(rng)});
    std::vector<int> ids(n);
    for (std::size_t i = 0; i < n; ++i) ids[i] = int(i);
    const auto [want, want_orig] = reference(in, ids, planes);
    std::vector<Vec4d> out(n + planes_n);
    std::vector<int> orig(n + planes_n);
    const std::size_t m = clip_polygon(in.data(), n, planes.data(), planes_n, out.data(), out.size(), orig.data());
    ASSERT_EQ(m, want.size()) << "round " << round;
    for (std::size_t i = 0; i < m; ++i) {
      EXPECT_EQ(std::memcmp(&out[i], &want[i], sizeof(Vec4d)), 0) << "round " << round << " vertex " << i;
      EXPECT_EQ(orig[i], want_orig[i]) << "round " << round << " vertex " << i;
    }
    clipped += m > 0 && m != n;
    emptied += m == 0;
  }
  EXPECT_GT(clipped, 50u);  // the planes cut many polygons,
  EXPECT_GT(emptied, 10u);  // and remove some entirely
  // A polygon that is not convex (here not planar: its z zigzags) may cross a plane more
  // than twice: with the capacity max_clipped_vertices_any gives it is clipped as the
  // reference clips it (the worst case: 12 -> 18 vertices); with only n + planes it is
  // refused instead of overrunning the buffer.
  std::vector<Vec4d> zigzag;
  for (int i = 0; i < 12; ++i) {
    const double a = 6.283185307179586 * i / 12;
    zigzag.push_back({0.5 * std::cos(a), 0.5 * std::sin(a), i % 2 ? 0.5 : -0.5, 1});
  }
  const std::vector<ClipPlane> z0 = {{0, 0, 1, 0}};
  std::vector<Vec4d> out(max_clipped_vertices_any(12, 1));
  EXPECT_EQ(out.size(), 18u);
  std::vector<int> orig(out.size());
  ASSERT_EQ(clip_polygon(zigzag.data(), zigzag.size(), z0.data(), 1, out.data(), out.size(), orig.data()), 18u);
  const auto [want, want_orig] = reference(zigzag, std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11}, z0);
  ASSERT_EQ(want.size(), 18u);
  for (std::size_t i = 0; i < 18; ++i) {
    EXPECT_EQ(std::memcmp(&out[i], &want[i], sizeof(Vec4d)), 0) << "zigzag vertex " << i;
    EXPECT_EQ(orig[i], want_orig[i]) << "zigzag vertex " << i;
  }
  EXPECT_THROW(clip_polygon(zigzag.data(), zigzag.size(), z0.data(), 1, out.data(), 13), std::invalid_argument);
  static_assert(max_clipped_vertices_any(3, 6) == 28);  // 3, 4, 6, 9, 13, 19, 28
}

// A triangle crossing the near plane draws exactly its visible part: the same pixels and
// depths as the visible polygon cut out by hand and drawn as two triangles.
TEST(RasterClip, NearPlaneCrossingDrawsTheVisiblePart) {
  const Mat4 proj = perspective(60, 1.0, 1.0, 10.0);
  // Eye space: the triangle spans z from -3 to +1 (behind the eye).
  const Point3f tri[3] = {{-1, -1, -3}, {1, -1, -3}, {0, 1.5f, 1}};
  Rasterizer r(64, 64, 1);
  const Triangle t{{0, 1, 2}};
  DrawCall c;
  c.positions = {tri, 3};
  c.mvp = &proj;
  c.triangles = {&t, 1};
  c.cull = CullMode::none;
  const DrawStats st = r.draw(c);
  EXPECT_EQ(st.triangles_clipped, 1u);
  EXPECT_GT(st.fragments, 0u);
  // Every drawn depth is in [0, 1] and nothing is NaN.
  for (int p = 0; p < 64 * 64; ++p) {
    EXPECT_FALSE(std::isnan(r.depth()[p]));
    if (r.triangle_id()[p] >= 0) EXPECT_GE(r.depth()[p], 0.0f);
  }
  // The part in front of z = -1 (the near plane) is the quad cut by hand.
  auto cut = [](Point3f a, Point3f b) {  // point on segment a-b at z = -1
    const float s = (-1 - a.z) / (b.z - a.z);
    return Point3f{a.x + s * (b.x - a.x), a.y + s * (b.y - a.y), -1.0f};
  };
  const Point3f quad[4] = {tri[0], tri[1], cut(tri[1], tri[2]), cut(tri[0], tri[2])};
  const Triangle qt[2] = {{{0, 1, 2}}, {{0, 2, 3}}};
  Rasterizer q(64, 64, 1);
  DrawCall c2 = c;
  c2.positions = {quad, 4};
  c2.triangles = {qt, 2};
  q.draw(c2);
  int differ = 0, total = 0;
  for (int p = 0; p < 64 * 64; ++p) {
    const bool a = r.triangle_id()[p] >= 0, b = q.triangle_id()[p] >= 0;
    total += b;
    // Pixels along the cut edge may differ by the rounding of the hand-made cut.
    if (a != b) ++differ;
  }
  EXPECT_GT(total, 100);
  EXPECT_LE(differ, 3);
}

// Vertices with w <= 0 and w == 0, and huge coordinates: no NaN, no wraparound, no write
// outside the buffers (ASan watches the latter).
TEST(RasterClip, DegenerateAndHugeInputs) {
  std::vector<ClipPoint> pts = {
      {0, 0, 0, 0},        {1, 1, 0.5f, 0},   {-1, 0.5f, 0, -1},  {0.2f, 0.1f, 0.3f, 1}, {1e30f, 0, 0, 1},
      {0, -1e30f, 0, 1},   {1e20f, 1e20f, 0, 1e-20f}, {-0.5f, 0.5f, 0, 1}, {0.5f, -0.5f, 0, 1}, {3e38f, -3e38f, 0, 1}};
  std::vector<Triangle> tris;
  for (std::uint32_t a = 0; a < pts.size(); ++a)
    for (std::uint32_t b = 0; b < pts.size(); ++b)
      for (std::uint32_t c = 0; c < pts.size(); ++c)
        if (a != b && b != c && a != c) tris.push_back({{a, b, c}});
  Rasterizer r(97, 61, 2);
  DrawCall call;
  call.clip_positions = {pts.data(), pts.size()};
  call.triangles = {tris.data(), tris.size()};
  call.cull = CullMode::none;
  r.draw(call);
  for (int p = 0; p < 97 * 61; ++p) {
    EXPECT_TRUE(r.depth()[p] >= 0.0f && r.depth()[p] <= 1.0f);
    EXPECT_FALSE(std::isnan(r.barycentrics()[2 * p]));
  }
}

TEST(RasterDepth, NearerWinsAndReversedZGivesTheSameIds) {
  const Scene s = random_scene(11, 2000, 160, 120);
  // Perspective depth: draw with standard and with reversed depth (z -> -z, test greater).
  Scene rev = s;
  for (auto& p : rev.pts) p.z = -p.z;
  Rasterizer a(160, 120, 2), b(160, 120, 2);
  a.clear(1.0f);
  b.clear(0.0f);
  a.draw(clip_call(s, CullMode::none, DepthTest::less));
  b.draw(clip_call(rev, CullMode::none, DepthTest::greater));
  int same = 0, drawn = 0;
  for (int p = 0; p < 160 * 120; ++p) {
    drawn += a.triangle_id()[p] >= 0;
    same += a.triangle_id()[p] == b.triangle_id()[p];
    EXPECT_NEAR(a.depth()[p], 1.0f - b.depth()[p], 1e-6f);
  }
  EXPECT_GT(drawn, 1000);
  EXPECT_EQ(same, 160 * 120);
}

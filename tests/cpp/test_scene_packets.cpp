// The native backend's packet path for coherent rays (scene/trace_packet_kernel.h)
// against its single-ray path: bit-identical hits and occlusion answers on camera
// batches, mixed batches, degenerate rays inside packets, per-ray ranges, tails and
// ties. (Kept apart from test_bvh.cpp, which is near the file-size limit.)
// The single-ray reference is the scalar kernel (set_max_isa: it never forms packets,
// and it is bit-identical to the AVX2 single-ray kernel, test_bvh.cpp) and, under AVX2,
// the same rays in a shuffled order (no 8 consecutive rays are coherent any more).
#include <gfxcore/cpu.h>
#include <gfxcore/scene.h>

#include "icosphere.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <numeric>
#include <random>
#include <vector>

using namespace gfxcore;

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNan = std::numeric_limits<float>::quiet_NaN();

struct Batch {
  std::vector<Point3f> o;
  std::vector<Vector3f> d;
  std::vector<float> tnear, tfar;
  void add(Point3f po, Vector3f pd, float tn = 0, float tf = kInf) {
    o.push_back(po), d.push_back(pd), tnear.push_back(tn), tfar.push_back(tf);
  }
  std::size_t size() const { return o.size(); }
  RayBatch view() const {
    return RayBatch::from_rows({o.data(), o.size()}, {d.data(), d.size()}, {tnear.data(), tnear.size()},
                               {tfar.data(), tfar.size()});
  }
  Batch permuted(const std::vector<std::size_t>& p) const {
    Batch b;
    for (std::size_t i : p) b.add(o[i], d[i], tnear[i], tfar[i]);
    return b;
  }
};

// A pinhole camera at eye looking at the origin, w x h pixels in rows.
void pinhole(Batch& b, Point3f eye, int w, int h, float fov = 50.0f) {
  const float th = std::tan(0.5f * fov * 3.14159265f / 180.0f);
  float f[3] = {-eye.x, -eye.y, -eye.z};
  const float fl = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  for (float& c : f) c /= fl;
  float r[3] = {-f[2], 0, f[0]};  // f x (0, 1, 0)
  const float rl = std::sqrt(r[0] * r[0] + r[2] * r[2]);
  r[0] /= rl, r[2] /= rl;
  const float u[3] = {r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float sx = (2 * (x + 0.5f) / float(w) - 1) * th * float(w) / float(h), sy = (1 - 2 * (y + 0.5f) / float(h)) * th;
      b.add(eye, {f[0] + sx * r[0] + sy * u[0], f[1] + sx * r[1] + sy * u[1], f[2] + sx * r[2] + sy * u[2]});
    }
}

// Orthographic rays along -z (zero x and y components) over [-e, e]^2 at z = 10.
void orthographic(Batch& b, float e, int w, int h) {
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      b.add({-e + 2 * e * (x + 0.5f) / float(w), -e + 2 * e * (y + 0.5f) / float(h), 10.0f}, {0, 0, -1});
}

struct Results {
  Hits hits;
  std::vector<char> occ;
};

Results trace(const Scene& s, const Batch& b) {
  Results r;
  s.intersect(b.view(), r.hits);
  std::unique_ptr<bool[]> occ(new bool[b.size()]);
  s.occluded(b.view(), {occ.get(), b.size()});
  r.occ.assign(occ.get(), occ.get() + b.size());
  return r;
}

void expect_same(const Results& a, const Results& b, std::size_t n, const char* what) {
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_EQ(std::memcmp(&a.hits.t[i], &b.hits.t[i], 4), 0) << what << " ray " << i << " t " << a.hits.t[i] << " " << b.hits.t[i];
    ASSERT_EQ(std::memcmp(&a.hits.u[i], &b.hits.u[i], 4), 0) << what << " ray " << i;
    ASSERT_EQ(std::memcmp(&a.hits.v[i], &b.hits.v[i], 4), 0) << what << " ray " << i;
    ASSERT_EQ(a.hits.prim_id[i], b.hits.prim_id[i]) << what << " ray " << i;
    ASSERT_EQ(a.hits.geom_id[i], b.hits.geom_id[i]) << what << " ray " << i;
    ASSERT_EQ(a.hits.inst_id[i], b.hits.inst_id[i]) << what << " ray " << i;
    ASSERT_EQ(std::memcmp(&a.hits.normal[3 * i], &b.hits.normal[3 * i], 12), 0) << what << " ray " << i;
    ASSERT_EQ(a.occ[i], b.occ[i]) << what << " ray " << i;
  }
}

// Packets (AVX2, batch order) against the scalar kernel and against the AVX2 kernel on
// a shuffled batch; returns the number of rays that hit.
std::size_t expect_packets_match(const Scene& s, const Batch& b) {
  set_max_isa(Isa::scalar);
  const Results single = trace(s, b);
  set_max_isa(Isa::avx2);
  const Results packets = trace(s, b);
  expect_same(single, packets, b.size(), "scalar vs packets");
  std::vector<std::size_t> p(b.size());
  std::iota(p.begin(), p.end(), std::size_t(0));
  std::shuffle(p.begin(), p.end(), std::mt19937(5));
  const Results shuffled = trace(s, b.permuted(p));
  Results unshuffled = packets;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::size_t j = p[i];
    unshuffled.hits.t[j] = shuffled.hits.t[i], unshuffled.hits.u[j] = shuffled.hits.u[i];
    unshuffled.hits.v[j] = shuffled.hits.v[i], unshuffled.hits.prim_id[j] = shuffled.hits.prim_id[i];
    unshuffled.hits.geom_id[j] = shuffled.hits.geom_id[i], unshuffled.hits.inst_id[j] = shuffled.hits.inst_id[i];
    for (int k = 0; k < 3; ++k) unshuffled.hits.normal[3 * j + k] = shuffled.hits.normal[3 * i + k];
    unshuffled.occ[j] = shuffled.occ[i];
  }
  expect_same(unshuffled, packets, b.size(), "shuffled single rays vs packets");
  std::size_t hits = 0;
  for (std::int32_t g : packets.hits.geom_id) hits += g >= 0;
  return hits;
}

class Packets : public ::testing::Test {
 protected:
  void SetUp() override {
    if (supported_isa() < Isa::avx2) GTEST_SKIP() << "CPU without AVX2: no packet path";
  }
  void TearDown() override { set_max_isa(Isa::avx512); }
};

const gfxcore::testing::IndexedMesh& sphere_mesh() {
  static const gfxcore::testing::IndexedMesh m = gfxcore::testing::make_icosphere(4);
  return m;
}

std::uint32_t add_sphere_mesh(Scene& s) {
  const auto& m = sphere_mesh();
  return s.add_mesh({m.vertices.data(), m.vertices.size()}, {m.triangles.data(), m.triangles.size()});
}

}  // namespace

TEST_F(Packets, SingleMeshPinholeAndOrthographic) {
  Scene s;
  add_sphere_mesh(s);
  s.commit();
  Batch b;
  pinhole(b, {0.3f, 0.4f, 3.0f}, 96, 64);
  orthographic(b, 1.2f, 64, 48);
  EXPECT_GT(expect_packets_match(s, b), b.size() / 3);
}

TEST_F(Packets, InstancesSpheresAndMirrors) {
  Scene s;
  const auto m = add_sphere_mesh(s);
  std::vector<Point3f> c;
  std::vector<float> r;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-2, 2), ur(0.05f, 0.3f);
  for (int i = 0; i < 50; ++i) c.push_back({u(rng), u(rng), u(rng) - 3}), r.push_back(ur(rng));
  const auto sp = s.add_spheres({c.data(), c.size()}, {r.data(), r.size()});
  s.add_instance(m, translate(1.5f, 0, 0) * rotate(70, {0, 1, 1}));
  s.add_instance(m, translate(-1.5f, 0.5f, 0) * scale(-1, 2, 0.5f));  // mirrored: signs flip in object space
  s.add_instance(m, translate(0, -1.5f, 0.5f) * rotate(45, {0, 0, 1}));  // dominant axis differs per ray
  s.add_instance(sp, translate(0, 0, 0));
  s.commit();
  Batch b;
  pinhole(b, {0.5f, 1.0f, 6.0f}, 120, 80, 60.0f);
  pinhole(b, {6.0f, 0.2f, 0.1f}, 40, 40, 60.0f);
  orthographic(b, 3.0f, 50, 50);
  EXPECT_GT(expect_packets_match(s, b), b.size() / 6);
}

TEST_F(Packets, MixedChunksDegenerateRaysRangesAndTails) {
  Scene s;
  const auto m = add_sphere_mesh(s);
  s.add_instance(m, translate(0, 0, 0));
  s.add_instance(m, translate(0.8f, 0.3f, -1.0f) * scale(0.7f, 0.7f, 0.7f));
  s.commit();
  Batch cam;
  pinhole(cam, {0.2f, 0.3f, 4.0f}, 80, 50);
  std::mt19937 rng(11);
  std::normal_distribution<float> g;
  std::uniform_real_distribution<float> u(0, 1);
  Batch b;
  std::size_t k = 0;
  while (k < cam.size()) {
    // Runs of camera rays of varying length (coherent groups at every alignment),
    // random rays between them, and degenerate rays inside the runs.
    const std::size_t run = 1 + std::size_t(u(rng) * 40);
    for (std::size_t i = 0; i < run && k < cam.size(); ++i, ++k) {
      const float x = u(rng);
      float tn = 0, tf = kInf;
      if (x < 0.1f) tn = 3.0f + u(rng);             // starts behind the front surface
      else if (x < 0.2f) tf = 2.5f + 2 * u(rng);    // ends before or inside the sphere
      else if (x < 0.22f) tn = tf = 3.2f;           // a single point
      Vector3f d = cam.d[k];
      if (x > 0.98f) d = {0, 0, 0};
      if (x > 0.97f && x <= 0.98f) d.y = kNan;
      b.add(cam.o[k], d, tn, tf);
    }
    const std::size_t noise = std::size_t(u(rng) * 12);
    for (std::size_t i = 0; i < noise; ++i) b.add({g(rng), g(rng), g(rng) + 3}, {g(rng), g(rng), g(rng)});
  }
  b.add({0, 0, 5}, {0, 0, -1});  // odd tail
  ASSERT_NE(b.size() % 8, 0u);
  EXPECT_GT(expect_packets_match(s, b), b.size() / 10);
  for (std::size_t n : {std::size_t(1), std::size_t(7), std::size_t(9), std::size_t(63), std::size_t(65)}) {
    std::vector<std::size_t> first(n);
    std::iota(first.begin(), first.end(), std::size_t(0));
    expect_packets_match(s, cam.permuted(first));
  }
}

// Equal t in different leaves, geometries and instances: the least (inst_id, geom_id,
// prim_id) wins in both paths. A floor of unit quads (flat leaf boxes, rays hitting
// the shared edges and corners), duplicated within the mesh, as a second mesh and as
// two coincident instances.
TEST_F(Packets, TiesResolveToTheLeastIds) {
  std::vector<Point3f> v;
  std::vector<std::array<std::uint32_t, 3>> f;
  const int n = 32;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) v.push_back({float(x - n / 2), 0.0f, float(y - n / 2)});
  for (int copy = 0; copy < 2; ++copy)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const std::uint32_t a = std::uint32_t(y * (n + 1) + x), b = a + 1, c = a + std::uint32_t(n + 1), d = c + 1;
        f.push_back({a, b, d}), f.push_back({a, d, c});
      }
  for (int variant = 0; variant < 3; ++variant) {
    Scene s;
    const auto g0 = s.add_mesh({v.data(), v.size()}, {f.data(), f.size()});
    const auto g1 = s.add_mesh({v.data(), v.size()}, {f.data(), f.size()});
    // g1 without instances is traced in place (inst_id -1, the least).
    if (variant == 1) s.add_instance(g0, translate(0, 0, 0)), s.add_instance(g0, translate(0, 0, 0));
    if (variant == 2) s.add_instance(g1, translate(0, 0, 0)), s.add_instance(g0, scale(1, 1, 1));
    s.commit();
    Batch b;
    for (int y = -12; y < 12; ++y)  // through the grid's vertices and edge midpoints
      for (int x = -12; x < 12; ++x)
        for (int k = 0; k < 4; ++k)
          b.add({float(x) + 0.5f * float(k & 1), 5.0f, float(y) + 0.5f * float(k >> 1)}, {0, -1, 0});
    pinhole(b, {0.0f, 6.0f, 9.0f}, 64, 64, 70.0f);
    ASSERT_GT(expect_packets_match(s, b), b.size() / 2);
    set_max_isa(Isa::avx2);
    Hits h;
    s.intersect(b.view(), h);
    for (std::size_t i = 0; i < 4 * 24 * 24; ++i) {
      ASSERT_NEAR(h.t[i], 5.0f, 1e-5f) << i;
      EXPECT_LT(h.prim_id[i], std::int32_t(f.size() / 2)) << "a duplicate won the tie, ray " << i;
      if (variant == 0) EXPECT_EQ(h.geom_id[i], std::int32_t(g0)) << i;
      if (variant == 1) {
        EXPECT_EQ(h.inst_id[i], -1) << i;
        EXPECT_EQ(h.geom_id[i], std::int32_t(g1)) << i;
      }
      if (variant == 2) {
        EXPECT_EQ(h.inst_id[i], 0) << i;
        EXPECT_EQ(h.geom_id[i], std::int32_t(g1)) << i;
      }
    }
  }
}

// Issue 4: the native backend derives a mesh hit's normal from its leaf copy of the
// triangle (Hit::tri) rather than from the mesh's indices and vertices. The copies are
// the mesh's floats, so the normal must be bit for bit the one of the mesh triangle
// prim_id: cross(v1 - v0, v2 - v0) in double, normalised, rounded to float. Checked for
// a mesh in place and a translated instance (whose inverse is exact, so its world normal
// is the object one), through packets, single AVX2 rays (shuffled) and the scalar kernel.
TEST_F(Packets, NormalsAreThoseOfTheMeshTriangles) {
  const auto& sphere = sphere_mesh();
  const auto other = gfxcore::testing::make_icosphere(3);
  Scene s;
  s.add_mesh({sphere.vertices.data(), sphere.vertices.size()}, {sphere.triangles.data(), sphere.triangles.size()});
  const auto g1 = s.add_mesh({other.vertices.data(), other.vertices.size()},
                             {other.triangles.data(), other.triangles.size()});
  s.add_instance(g1, translate(1.5f, 0.25f, -0.5f));
  s.commit();
  Batch cam;
  pinhole(cam, {0.8f, 0.4f, 4.0f}, 96, 64, 60.0f);
  std::vector<std::size_t> p(cam.size());
  std::iota(p.begin(), p.end(), std::size_t(0));
  std::shuffle(p.begin(), p.end(), std::mt19937(9));
  const Batch shuffled = cam.permuted(p);
  for (int run = 0; run < 3; ++run) {
    set_max_isa(run == 2 ? Isa::scalar : Isa::avx2);
    Hits h;
    s.intersect((run == 1 ? shuffled : cam).view(), h);
    std::size_t hit[2] = {0, 0};
    for (std::size_t i = 0; i < h.t.size(); ++i) {
      if (h.geom_id[i] < 0) continue;
      const auto& m = h.geom_id[i] == 0 ? sphere : other;
      ASSERT_EQ(h.inst_id[i], h.geom_id[i] == 0 ? -1 : 0) << i;
      const auto& tri = m.triangles[std::size_t(h.prim_id[i])];
      const Point3f a = m.vertices[tri[0]], b = m.vertices[tri[1]], c = m.vertices[tri[2]];
      const double e1[3] = {double(b.x) - a.x, double(b.y) - a.y, double(b.z) - a.z};
      const double e2[3] = {double(c.x) - a.x, double(c.y) - a.y, double(c.z) - a.z};
      const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      const float want[3] = {float(n[0] / len), float(n[1] / len), float(n[2] / len)};
      ASSERT_EQ(std::memcmp(want, &h.normal[3 * i], sizeof want), 0)
          << "run " << run << " ray " << i << ": " << h.normal[3 * i] << " " << h.normal[3 * i + 1] << " "
          << h.normal[3 * i + 2] << " want " << want[0] << " " << want[1] << " " << want[2];
      ++hit[h.geom_id[i]];
    }
    EXPECT_GT(hit[0], cam.size() / 12) << run;
    EXPECT_GT(hit[1], cam.size() / 20) << run;
  }
}

// Scenes (both backends) against brute force and each other: closest and any hit,
// instances, spheres, normals, degenerate rays, watertightness, refit, the ISA variants.
#include <gfxcore/bvh.h>
#include <gfxcore/cpu.h>
#include <gfxcore/scene.h>

#include "bvh_test_util.h"
#include "icosphere.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

using namespace gfxcore;
using namespace gfxcore::bvh_test;

// ---- scenes --------------------------------------------------------------------------

class SceneTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    if (GetParam() == Backend::embree && !have_embree()) GTEST_SKIP() << "built without Embree";
  }
  SceneOptions options(int threads = 0) const {
    SceneOptions o;
    o.backend = GetParam();
    o.threads = threads;
    return o;
  }
};

TEST_P(SceneTest, ClosestHitEqualsBruteForce) {
  const Soup soup = random_soup(3000, 21);
  Scene scene(options());
  scene.add_mesh({soup.v.data(), soup.v.size()}, {soup.f.data(), soup.f.size()});
  scene.commit();
  std::vector<Point3f> o;
  std::vector<Vector3f> d;
  random_rays(4000, 22, 12.0f, o, d);
  const float tnear = 0, tfar = kInf;
  Hits hits;
  scene.intersect(rows(o, d, tnear, tfar), hits);
  std::unique_ptr<bool[]> occ(new bool[o.size()]);
  scene.occluded(rows(o, d, tnear, tfar), {occ.get(), o.size()});
  std::size_t hit_count = 0, disagree = 0;
  for (std::size_t i = 0; i < o.size(); ++i) {
    float best = kInf;
    int best_prim = -1;
    for (std::size_t p = 0; p < soup.f.size(); ++p) {
      const auto& t = soup.f[p];
      const auto h = intersect_triangle(o[i], d[i], soup.v[t[0]], soup.v[t[1]], soup.v[t[2]]);
      if (h && h->t < best) best = h->t, best_prim = int(p);
    }
    hit_count += best_prim >= 0;
    EXPECT_EQ(bool(occ[i]), best_prim >= 0);
    if (hits.prim_id[i] != best_prim) {
      ++disagree;
      continue;
    }
    if (best_prim >= 0) {
      EXPECT_NEAR(hits.t[i], best, 1e-5f * best) << i;
      EXPECT_EQ(hits.geom_id[i], 0);
      EXPECT_EQ(hits.inst_id[i], -1);
    } else {
      EXPECT_EQ(hits.t[i], kInf);
    }
  }
  EXPECT_GT(hit_count, o.size() / 10);
  // Native traces with the very test of the oracle: no disagreement at all. Embree's
  // own test may differ on rays grazing an edge.
  if (GetParam() == Backend::native) EXPECT_EQ(disagree, 0u);
  else EXPECT_LE(disagree, 2u);
}

TEST_P(SceneTest, InstancesSpheresAndNormals) {
  Scene scene(options());
  const Point3f v[] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const Tri f[] = {{0, 1, 2}};
  const auto tri = scene.add_mesh({v, 3}, {f, 1});
  const Point3f c[] = {{0, 0, -10}};
  const float r[] = {2.0f};
  const auto sph = scene.add_spheres({c, 1}, {r, 1});
  scene.commit();
  // In place: the triangle at z = 0 faces +z; the sphere.
  std::vector<Point3f> o = {{0.25f, 0.25f, 5}, {0, 0, 5}, {0, 0, -10}};
  std::vector<Vector3f> d = {{0, 0, -1}, {0, 0, -1}, {1, 0, 0}};
  const float tn = 0, tf = kInf;
  Hits h;
  scene.intersect(rows(o, d, tn, tf), h);
  EXPECT_EQ(h.geom_id[0], int(tri));
  EXPECT_FLOAT_EQ(h.t[0], 5.0f);
  EXPECT_FLOAT_EQ(h.normal[2], 1.0f);
  EXPECT_FLOAT_EQ(h.u[0], 0.25f);
  EXPECT_EQ(h.geom_id[1], int(tri));  // the vertex (0, 0, 0) is hit exactly
  EXPECT_EQ(h.geom_id[2], int(sph));  // from the center: the far root
  EXPECT_NEAR(h.t[2], 2.0f, 1e-6f);
  EXPECT_NEAR(h.normal[6], 1.0f, 1e-6f);
  // Once instanced, only the instances are traced.
  const auto i0 = scene.add_instance(tri, translate(10, 0, 0) * scale(2, 2, 2));
  scene.commit();
  o = {{0.25f, 0.25f, 5}, {10.5f, 0.5f, 5}, {10.5f, 0.5f, -5}};
  d = {{0, 0, -1}, {0, 0, -2}, {0, 0, 1}};
  scene.intersect(rows(o, d, tn, tf), h);
  EXPECT_EQ(h.geom_id[0], int(sph));  // the untransformed triangle is gone
  EXPECT_EQ(h.geom_id[1], int(tri));
  EXPECT_EQ(h.inst_id[1], int(i0));
  EXPECT_FLOAT_EQ(h.t[1], 2.5f);  // t in units of |d|
  EXPECT_NEAR(h.u[1], 0.25f, 1e-6f);
  EXPECT_NEAR(h.normal[3 * 1 + 2], 1.0f, 1e-6f);
  EXPECT_EQ(h.inst_id[2], int(i0));
  EXPECT_NEAR(h.normal[3 * 2 + 2], 1.0f, 1e-6f);  // geometric normal, not flipped
  // set_transform + commit moves it; the query before the commit is refused.
  scene.set_transform(i0, translate(20, 0, 0) * rotate(90, {1, 0, 0}));
  EXPECT_THROW(scene.intersect(rows(o, d, tn, tf), h), std::invalid_argument);
  scene.commit();
  o = {{20.25f, 5, 0.25f}};
  d = {{0, -1, 0}};
  scene.intersect(rows(o, d, tn, tf), h);
  EXPECT_EQ(h.inst_id[0], int(i0));
  EXPECT_NEAR(h.t[0], 5.0f, 1e-5f);
  EXPECT_NEAR(h.normal[1], -1.0f, 1e-6f);  // Rx(90) carries +z to -y
}

TEST_P(SceneTest, DegenerateRaysMissWithoutFaults) {
  const Soup soup = random_soup(500, 31, 2.0f, 1.0f);
  Scene scene(options());
  scene.add_mesh({soup.v.data(), soup.v.size()}, {soup.f.data(), soup.f.size()});
  scene.commit();
  std::vector<Point3f> o = {{0, 0, 0}, {NAN, 0, 0}, {0, 0, 0}, {0, 0, 0}, {0, 0, 5}, {0, 0, 0}, {0, 0, 0}};
  std::vector<Vector3f> d = {{0, 0, 0}, {0, 0, 1}, {0, NAN, 1}, {0, 0, -1}, {0, 0, -1}, {1, 0, 0}, {0, INFINITY, 0}};
  std::vector<float> tnear = {0, 0, 0, NAN, 0, 0, 0}, tfar = {kInf, kInf, kInf, kInf, kInf, kInf, kInf};
  const RayBatch rays = RayBatch::from_rows({o.data(), o.size()}, {d.data(), d.size()}, {tnear.data(), 7},
                                            {tfar.data(), 7});
  Hits h;
  scene.intersect(rays, h);
  for (int i : {0, 1, 2, 3, 6}) {
    EXPECT_EQ(h.t[i], kInf) << i;
    EXPECT_EQ(h.prim_id[i], -1) << i;
  }
  EXPECT_GE(h.prim_id[4], 0);  // axis-parallel rays trace normally
  EXPECT_GE(h.prim_id[5], 0);
}

TEST_P(SceneTest, ThreadCountDoesNotChangeResults) {
  const Soup soup = random_soup(20000, 41);
  std::vector<Point3f> o;
  std::vector<Vector3f> d;
  random_rays(20000, 42, 10.0f, o, d);
  const float tn = 0, tf = kInf;
  Hits h[2];
  for (int threads : {1, 2}) {
    Scene scene(options(threads));
    scene.add_mesh({soup.v.data(), soup.v.size()}, {soup.f.data(), soup.f.size()});
    scene.commit();
    EXPECT_EQ(scene.threads(), threads);
    scene.intersect(rows(o, d, tn, tf), h[threads - 1]);
  }
  EXPECT_EQ(h[0].t, h[1].t);
  EXPECT_EQ(h[0].prim_id, h[1].prim_id);
  EXPECT_EQ(h[0].u, h[1].u);
  EXPECT_EQ(h[0].normal, h[1].normal);
}

// A closed icosphere (81,920 triangles, radius 100) moved to ~1e5: rays from inside
// must all hit it (the seed allows 0.002%).
TEST_P(SceneTest, WatertightClosedMeshFarFromOrigin) {
  auto mesh = gfxcore::testing::make_icosphere(6);
  const Point3f center{1e5f, -1e5f, 1e5f};
  for (auto& p : mesh.vertices) p = {center.x + 100 * p.x, center.y + 100 * p.y, center.z + 100 * p.z};
  Scene scene(options());
  scene.add_mesh({mesh.vertices.data(), mesh.vertices.size()}, {mesh.triangles.data(), mesh.triangles.size()});
  scene.commit();
  std::vector<Point3f> o;
  std::vector<Vector3f> d;
  random_rays(100000, 51, 50.0f, o, d);
  for (auto& p : o) p = {center.x + p.x, center.y + p.y, center.z + p.z};
  // Rays aimed exactly at mesh vertices (shared by 5 or 6 triangles) too.
  for (std::size_t i = 0; i < 20000; ++i) {
    const Point3f& v = mesh.vertices[(i * 7919) % mesh.vertices.size()];
    o.push_back(center);
    d.push_back({v.x - center.x, v.y - center.y, v.z - center.z});
  }
  const float tn = 0, tf = kInf;
  Hits h;
  scene.intersect(rows(o, d, tn, tf), h);
  std::size_t misses = 0, vertex_misses = 0;
  for (std::size_t i = 0; i < 100000; ++i) misses += h.prim_id[i] < 0;
  for (std::size_t i = 100000; i < o.size(); ++i) vertex_misses += h.prim_id[i] < 0;
  std::printf("%s: %zu of 100000 random rays and %zu of 20000 vertex-aimed rays from inside missed\n",
              backend_name(GetParam()), misses, vertex_misses);
  EXPECT_LE(double(misses), 2e-5 * 100000);
  // Native: the watertight test never misses. Embree's triangle test is not watertight
  // at vertices; its count is reported, and bounded loosely.
  if (GetParam() == Backend::native) EXPECT_EQ(misses + vertex_misses, 0u);
  else EXPECT_LE(vertex_misses, 2000u);
}

// A grid of unit squares split into triangles; rays aimed exactly at the shared edges
// and vertices, straight down and obliquely, never slip through.
TEST(Watertight, GridEdgesAndVerticesNeverSlipThrough) {
  const int n = 16;
  for (float offset : {0.0f, 1e5f}) {
    std::vector<Point3f> v;
    std::vector<Tri> f;
    for (int y = 0; y <= n; ++y)
      for (int x = 0; x <= n; ++x) v.push_back({offset + float(x), offset + float(y), offset});
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const std::uint32_t a = std::uint32_t(y * (n + 1) + x), b = a + 1, c = a + std::uint32_t(n) + 1, e = c + 1;
        f.push_back({a, b, e});
        f.push_back({a, e, c});
      }
    Scene scene;
    scene.add_mesh({v.data(), v.size()}, {f.data(), f.size()});
    scene.commit();
    std::vector<Point3f> o;
    std::vector<Vector3f> d;
    for (int y = 1; y < n; ++y)
      for (int x = 1; x < n; ++x)
        for (float fx : {0.0f, 0.5f})
          for (float fy : {0.0f, 0.5f})
            for (const Vector3f dir : {Vector3f{0, 0, -1}, Vector3f{0.3f, -0.2f, -1}, Vector3f{-0.7f, 0.7f, -1}}) {
              const Point3f target{offset + x + fx, offset + y + fy, offset};  // vertices, edges, diagonals
              o.push_back({target.x - 3 * dir.x, target.y - 3 * dir.y, target.z - 3 * dir.z});
              d.push_back(dir);
            }
    const float tn = 0, tf = kInf;
    Hits h;
    scene.intersect(rows(o, d, tn, tf), h);
    std::size_t misses = 0;
    for (std::size_t i = 0; i < o.size(); ++i) misses += h.prim_id[i] < 0;
    EXPECT_EQ(misses, 0u) << "offset " << offset;
  }
}

TEST_P(SceneTest, RefitMatchesRebuild) {
  Soup soup = random_soup(4000, 61);
  Scene scene(options());
  const auto m = scene.add_mesh({soup.v.data(), soup.v.size()}, {soup.f.data(), soup.f.size()});
  scene.commit();
  for (auto& p : soup.v) p = {p.x + 0.01f * p.y * p.y, p.y, p.z * 0.9f};
  scene.update_vertices(m, {soup.v.data(), soup.v.size()});
  scene.commit();
  Scene fresh(options());
  fresh.add_mesh({soup.v.data(), soup.v.size()}, {soup.f.data(), soup.f.size()});
  fresh.commit();
  std::vector<Point3f> o;
  std::vector<Vector3f> d;
  random_rays(5000, 62, 10.0f, o, d);
  const float tn = 0, tf = kInf;
  Hits a, b;
  scene.intersect(rows(o, d, tn, tf), a);
  fresh.intersect(rows(o, d, tn, tf), b);
  EXPECT_EQ(a.prim_id, b.prim_id);
  EXPECT_EQ(a.t, b.t);
}

TEST_P(SceneTest, MisuseThrows) {
  Scene scene(options());
  const Point3f v[] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const Tri bad[] = {{0, 1, 3}};
  const Tri good[] = {{0, 1, 2}};
  EXPECT_THROW(scene.commit(), std::invalid_argument);  // empty
  EXPECT_THROW(scene.add_mesh({v, 3}, {bad, 1}), std::out_of_range);
  const auto m = scene.add_mesh({v, 3}, {good, 1});
  std::vector<Point3f> o = {{0, 0, 1}};
  std::vector<Vector3f> d = {{0, 0, -1}};
  const float tn = 0, tf = kInf;
  Hits h;
  EXPECT_THROW(scene.intersect(rows(o, d, tn, tf), h), std::invalid_argument);  // not committed
  Mat4 projective = Mat4::identity();
  projective(3, 2) = -1;
  EXPECT_THROW(scene.add_instance(m, projective), std::invalid_argument);
  EXPECT_THROW(scene.add_instance(m, scale(0, 1, 1)), std::invalid_argument);
  EXPECT_THROW(scene.add_instance(7, Mat4::identity()), std::out_of_range);
  EXPECT_THROW(scene.set_transform(0, Mat4::identity()), std::out_of_range);
  EXPECT_THROW(scene.update_vertices(m, {v, 2}), std::invalid_argument);
  const float radius[] = {-1};
  EXPECT_THROW(scene.add_spheres({v, 1}, {radius, 1}), std::invalid_argument);
  SceneOptions bad_threads = options();
  bad_threads.threads = -1;
  EXPECT_THROW(Scene{bad_threads}, std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(Backends, SceneTest, ::testing::Values(Backend::native, Backend::embree),
                         [](const auto& info) { return std::string(backend_name(info.param)); });

TEST(SceneEmbree, AgreesWithNativeOnMixedInstancedScene) {
  if (!have_embree()) GTEST_SKIP() << "built without Embree";
  const Soup soup = random_soup(5000, 71, 3.0f, 0.4f);
  std::vector<Point3f> centers;
  std::vector<float> radii;
  std::mt19937 rng(72);
  std::uniform_real_distribution<float> u(-3, 3), ur(0.05f, 0.3f);
  for (int i = 0; i < 300; ++i) centers.push_back({u(rng), u(rng), u(rng)}), radii.push_back(ur(rng));
  Hits h[2];
  std::vector<Point3f> o;
  std::vector<Vector3f> d;
  random_rays(30000, 73, 12.0f, o, d);
  const float tn = 0, tf = kInf;
  for (Backend b : {Backend::native, Backend::embree}) {
    SceneOptions opt;
    opt.backend = b;
    Scene s(opt);
    const auto m = s.add_mesh({soup.v.data(), soup.v.size()}, {soup.f.data(), soup.f.size()});
    const auto sp = s.add_spheres({centers.data(), centers.size()}, {radii.data(), radii.size()});
    s.add_instance(m, translate(4, 0, 0) * rotate(30, {0, 1, 1}));
    s.add_instance(m, translate(-4, 1, 0) * scale(1, 2, 0.5));
    s.add_instance(sp, translate(0, 5, 0));
    s.commit();
    s.intersect(rows(o, d, tn, tf), h[int(b)]);
  }
  std::size_t disagree = 0, hits = 0;
  for (std::size_t i = 0; i < o.size(); ++i) {
    hits += h[0].prim_id[i] >= 0;
    const bool same_hit = h[0].prim_id[i] == h[1].prim_id[i] && h[0].geom_id[i] == h[1].geom_id[i] &&
                          h[0].inst_id[i] == h[1].inst_id[i];
    // Relative 1e-5, with a floor at t = 1: at t -> 0 the float ray transforms of the two
    // backends differ by a fixed absolute amount.
    const bool close_t =
        h[0].prim_id[i] < 0 || std::fabs(h[0].t[i] - h[1].t[i]) <= 1e-5f * std::max(h[0].t[i], 1.0f);
    disagree += !(same_hit && close_t);
  }
  std::printf("native vs embree, mixed instanced scene: %zu of %zu rays disagree (%zu hits)\n", disagree, o.size(), hits);
  EXPECT_GT(hits, o.size() / 10);
  EXPECT_LE(double(disagree), 1e-4 * double(o.size()));
}

// ---- native traversal: the 8-wide BVH and its ISA variants ---------------------------

class NativeIsa : public ::testing::TestWithParam<Isa> {
 protected:
  void SetUp() override {
    if (supported_isa() < GetParam()) GTEST_SKIP() << "CPU without " << isa_name(GetParam());
    set_max_isa(GetParam());
  }
  void TearDown() override { set_max_isa(Isa::avx512); }
};

// Closest hits (exact t and prim_id) and any-hit answers against a brute-force loop over
// every triangle with the same watertight test, before and after a refit.
void expect_brute_force(const Scene& scene, const Soup& soup, const std::vector<Point3f>& o,
                        const std::vector<Vector3f>& d, float tfar) {
  const float tnear = 0;
  Hits hits;
  scene.intersect(rows(o, d, tnear, tfar), hits);
  std::unique_ptr<bool[]> occ(new bool[o.size()]);
  scene.occluded(rows(o, d, tnear, tfar), {occ.get(), o.size()});
  std::size_t hit_count = 0;
  for (std::size_t i = 0; i < o.size(); ++i) {
    float best = kInf;
    int best_prim = -1;
    for (std::size_t p = 0; p < soup.f.size(); ++p) {
      const auto& t = soup.f[p];
      const auto h = intersect_triangle(o[i], d[i], soup.v[t[0]], soup.v[t[1]], soup.v[t[2]], tnear, tfar);
      if (h && h->t < best) best = h->t, best_prim = int(p);
    }
    hit_count += best_prim >= 0;
    ASSERT_EQ(hits.prim_id[i], best_prim) << "ray " << i;
    ASSERT_EQ(hits.t[i], best) << "ray " << i;
    ASSERT_EQ(bool(occ[i]), best_prim >= 0) << "ray " << i;
  }
  EXPECT_GT(hit_count, soup.f.size() < 1000 ? 0 : o.size() / 20);
}

TEST_P(NativeIsa, WideTraversalEqualsBruteForceAndAfterRefit) {
  // Leaf sizes 1 and 8 with the default costs, and binary leaves of up to 32 (an
  // expensive C_trav makes the SAH choose them; wide leaves then span several lane
  // groups), also as the root leaf of a small mesh.
  struct Case {
    int leaf;
    float traversal_cost;
    std::size_t triangles;
  };
  for (const Case c : {Case{1, 1.0f, 3000}, Case{8, 1.0f, 3000}, Case{32, 50.0f, 3000}, Case{32, 50.0f, 20}}) {
    Soup soup = random_soup(c.triangles, 81 + unsigned(c.leaf), 10.0f, c.triangles < 100 ? 5.0f : 0.8f);
    SceneOptions opt;
    opt.build.max_leaf_size = c.leaf;
    opt.build.traversal_cost = c.traversal_cost;
    Scene scene(opt);
    const auto m = scene.add_mesh({soup.v.data(), soup.v.size()}, {soup.f.data(), soup.f.size()});
    scene.commit();
    const SceneStats st = scene.stats();
    // Each wide node but a lone root opens at least one interior binary node (subtrees
    // of up to 8 primitives become leaves).
    EXPECT_GT(st.bottom[0].wide_node_count, 0u);
    EXPECT_LE(st.bottom[0].wide_node_count, std::max<std::size_t>(1, st.bottom[0].bvh.node_count - st.bottom[0].bvh.leaf_count));
    if (c.traversal_cost > 1) EXPECT_GT(st.bottom[0].bvh.max_leaf_size, 8u) << "no leaf above the wide leaf size";
    std::vector<Point3f> o;
    std::vector<Vector3f> d;
    random_rays(2000, 83, 12.0f, o, d);
    expect_brute_force(scene, soup, o, d, kInf);
    expect_brute_force(scene, soup, o, d, 4.0f);  // bounded rays: any-hit exits early
    for (auto& p : soup.v) p = {p.x + 0.02f * p.y * p.y, p.y * 1.1f, p.z - 0.05f * p.x};
    scene.update_vertices(m, {soup.v.data(), soup.v.size()});
    scene.commit();  // refit: the binary boxes, then the wide nodes and leaf triangles
    expect_brute_force(scene, soup, o, d, kInf);
  }
}

// A mesh above the collapse's task size (kCollapseTask, 4096 primitives: the wide nodes
// over it are planned serially, the subtrees below emitted in parallel and stitched
// together): hits equal the brute-force loop, and one worker thread and two give the same
// wide tree (node count) and the same hits bit for bit.
TEST_P(NativeIsa, ParallelCollapseEqualsBruteForceAndOneThread) {
  const Soup soup = random_soup(40000, 85, 10.0f, 0.3f);
  std::vector<Point3f> o;
  std::vector<Vector3f> d;
  random_rays(400, 87, 12.0f, o, d);
  Hits hits[2];
  std::size_t wide[2];
  for (int threads : {1, 2}) {
    SceneOptions opt;
    opt.threads = threads;
    Scene scene(opt);
    scene.add_mesh({soup.v.data(), soup.v.size()}, {soup.f.data(), soup.f.size()});
    scene.commit();
    wide[threads - 1] = scene.stats().bottom[0].wide_node_count;
    EXPECT_GT(wide[threads - 1], 40000u / 64) << "several collapse tasks";
    expect_brute_force(scene, soup, o, d, kInf);
    const float tnear = 0, tfar = kInf;
    scene.intersect(rows(o, d, tnear, tfar), hits[threads - 1]);
  }
  EXPECT_EQ(wide[0], wide[1]);
  for (std::size_t i = 0; i < o.size(); ++i) {
    ASSERT_EQ(hits[0].prim_id[i], hits[1].prim_id[i]) << "ray " << i;
    ASSERT_EQ(std::memcmp(&hits[0].t[i], &hits[1].t[i], 4), 0) << "ray " << i;
  }
}

// A mesh large enough (800,000 triangles: 32 MB of leaf triangles, 40 bytes each, plus
// the nodes) that a scene of it alone walks rays in turns (TraceScene::interleave), against
// the same mesh beside a second, unreachable geometry, which takes the top level and
// traces rays one after the other: the same hits, bit for bit, for random rays and for
// coherent groups (AVX2: packets, with the rays left over interleaved out of order).
TEST_P(NativeIsa, InterleavedWalksEqualTheOneByOneTraversal) {
  const Soup soup = random_soup(800000, 91, 10.0f, 0.05f);
  Scene alone, beside;
  alone.add_mesh({soup.v.data(), soup.v.size()}, {soup.f.data(), soup.f.size()});
  beside.add_mesh({soup.v.data(), soup.v.size()}, {soup.f.data(), soup.f.size()});
  const std::vector<Point3f> far_v{{1000, 0, 0}, {1001, 0, 0}, {1000, 1, 0}};
  const std::vector<Tri> far_f{{0, 1, 2}};
  beside.add_mesh({far_v.data(), far_v.size()}, {far_f.data(), far_f.size()});
  alone.commit();
  beside.commit();
  std::vector<Point3f> o;
  std::vector<Vector3f> d;
  random_rays(6000, 93, 12.0f, o, d);
  for (int i = 0; i < 4000; ++i) {  // groups of 8 within a few degrees, then a stray ray every 24
    o.push_back({0.5f, -0.5f, 14.0f});
    const Vector3f coherent{(i % 64) * 0.002f - 0.06f, (i / 64) * 0.002f - 0.06f, -1};
    d.push_back(i % 24 == 23 ? Vector3f{1, 2, 0.5f} : coherent);
  }
  for (const float tfar : {50.0f, 6.0f}) {  // the far triangle is beyond either
    const float tnear = 0;
    Hits a, b;
    alone.intersect(rows(o, d, tnear, tfar), a);
    beside.intersect(rows(o, d, tnear, tfar), b);
    std::unique_ptr<bool[]> occ_a(new bool[o.size()]), occ_b(new bool[o.size()]);
    alone.occluded(rows(o, d, tnear, tfar), {occ_a.get(), o.size()});
    beside.occluded(rows(o, d, tnear, tfar), {occ_b.get(), o.size()});
    std::size_t hit_count = 0;
    for (std::size_t i = 0; i < o.size(); ++i) {
      ASSERT_EQ(a.prim_id[i], b.prim_id[i]) << "ray " << i;
      ASSERT_EQ(a.geom_id[i], b.geom_id[i]) << "ray " << i;
      ASSERT_EQ(std::memcmp(&a.t[i], &b.t[i], 4), 0) << "ray " << i;
      ASSERT_EQ(std::memcmp(&a.u[i], &b.u[i], 4), 0) << "ray " << i;
      ASSERT_EQ(std::memcmp(&a.v[i], &b.v[i], 4), 0) << "ray " << i;
      ASSERT_EQ(occ_a[i], occ_b[i]) << "ray " << i;
      ASSERT_EQ(bool(occ_a[i]), a.prim_id[i] >= 0) << "ray " << i;
      hit_count += a.prim_id[i] >= 0;
    }
    EXPECT_GT(hit_count, o.size() / 8);
    EXPECT_LT(hit_count, o.size());
  }
}

INSTANTIATE_TEST_SUITE_P(Isas, NativeIsa, ::testing::Values(Isa::scalar, Isa::avx2),
                         [](const auto& info) { return std::string(isa_name(info.param)); });

// The scalar and AVX2 kernels visit the same nodes in the same order: bit-identical hits
// on a scene of meshes, spheres and instances.
TEST(NativeIsaVariants, ScalarAndAvx2GiveIdenticalHits) {
  if (supported_isa() < Isa::avx2) GTEST_SKIP() << "CPU without AVX2";
  const Soup soup = random_soup(5000, 91, 3.0f, 0.4f);
  std::vector<Point3f> centers;
  std::vector<float> radii;
  std::mt19937 rng(92);
  std::uniform_real_distribution<float> u(-3, 3), ur(0.05f, 0.3f);
  for (int i = 0; i < 300; ++i) centers.push_back({u(rng), u(rng), u(rng)}), radii.push_back(ur(rng));
  Scene s;
  const auto m = s.add_mesh({soup.v.data(), soup.v.size()}, {soup.f.data(), soup.f.size()});
  const auto sp = s.add_spheres({centers.data(), centers.size()}, {radii.data(), radii.size()});
  s.add_instance(m, translate(4, 0, 0) * rotate(30, {0, 1, 1}));
  s.add_instance(m, translate(-4, 1, 0) * scale(1, 2, 0.5));
  s.add_instance(sp, translate(0, 5, 0));
  s.commit();
  std::vector<Point3f> o;
  std::vector<Vector3f> d;
  random_rays(30000, 93, 12.0f, o, d);
  const float tn = 0, tf = kInf, tf_short = 3.0f;
  Hits h[2];
  std::unique_ptr<bool[]> occ[2] = {std::unique_ptr<bool[]>(new bool[o.size()]),
                                    std::unique_ptr<bool[]>(new bool[o.size()])};
  for (int k = 0; k < 2; ++k) {
    set_max_isa(k == 0 ? Isa::scalar : Isa::avx2);
    s.intersect(rows(o, d, tn, tf), h[k]);
    s.occluded(rows(o, d, tn, tf_short), {occ[k].get(), o.size()});
  }
  set_max_isa(Isa::avx512);
  std::size_t hits = 0;
  for (std::size_t i = 0; i < o.size(); ++i) hits += h[0].prim_id[i] >= 0;
  EXPECT_GT(hits, o.size() / 10);
  EXPECT_EQ(0, std::memcmp(h[0].t.data(), h[1].t.data(), o.size() * sizeof(float)));
  EXPECT_EQ(0, std::memcmp(h[0].u.data(), h[1].u.data(), o.size() * sizeof(float)));
  EXPECT_EQ(0, std::memcmp(h[0].v.data(), h[1].v.data(), o.size() * sizeof(float)));
  EXPECT_EQ(h[0].prim_id, h[1].prim_id);
  EXPECT_EQ(h[0].geom_id, h[1].geom_id);
  EXPECT_EQ(h[0].inst_id, h[1].inst_id);
  EXPECT_EQ(0, std::memcmp(occ[0].get(), occ[1].get(), o.size()));
}

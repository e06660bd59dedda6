// The thread-safety contract of gfxcore/threads.h, exercised from C++: Scene queries racing
// its mutations, Rasterizer draws and Renderer renders from several threads, a Renderer
// built while its source scene is copied elsewhere, and CancelToken cancellation from
// another thread. Each race is checked against the same calls made on one thread first, so
// a torn or interleaved result fails here; scripts/tsan.sh runs this file under
// ThreadSanitizer, which also reports the unsynchronized accesses that happen to give
// right answers.
#include <gfxcore/raster.h>
#include <gfxcore/render.h>
#include <gfxcore/scene.h>
#include <gfxcore/threads.h>

#include "icosphere.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

using namespace gfxcore;

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Rays of a pinhole camera at (0, 0, 3) looking down -z, w x w pixels in rows.
struct Rays {
  std::vector<Point3f> o;
  std::vector<Vector3f> d;
  std::vector<float> tnear, tfar;
  explicit Rays(int w) {
    for (int y = 0; y < w; ++y)
      for (int x = 0; x < w; ++x) {
        o.push_back({0, 0, 3});
        d.push_back({(2 * (x + 0.5f) / float(w) - 1) * 0.45f, (1 - 2 * (y + 0.5f) / float(w)) * 0.45f, -1});
        tnear.push_back(0), tfar.push_back(kInf);
      }
  }
  RayBatch view() const {
    return RayBatch::from_rows({o.data(), o.size()}, {d.data(), d.size()}, {tnear.data(), tnear.size()},
                               {tfar.data(), tfar.size()});
  }
};

struct Answer {
  Hits hits;
  std::vector<char> occluded;  // (bool has no contiguous vector)
  bool same_hits(const Answer& o) const {
    return hits.t == o.hits.t && hits.u == o.hits.u && hits.v == o.hits.v && hits.prim_id == o.hits.prim_id &&
           hits.geom_id == o.hits.geom_id && hits.inst_id == o.hits.inst_id && hits.normal == o.hits.normal;
  }
  bool operator==(const Answer& o) const { return same_hits(o) && occluded == o.occluded; }
};

Answer query(const Scene& s, const Rays& r, const CancelToken* cancel = nullptr) {
  Answer a;
  s.intersect(r.view(), a.hits, cancel);
  a.occluded.assign(r.o.size(), 0);
  s.occluded(r.view(), {reinterpret_cast<bool*>(a.occluded.data()), a.occluded.size()}, cancel);
  return a;
}

// The two committed states the mutating thread alternates between: the icosphere as made
// under the identity, or shrunk and moved.
struct SceneStates {
  gfxcore::testing::IndexedMesh mesh = gfxcore::testing::make_icosphere(2);
  std::vector<Point3f> shrunk;
  SceneStates() {
    for (const Point3f& p : mesh.vertices) shrunk.push_back({0.6f * p.x, 0.6f * p.y, 0.6f * p.z});
  }
  void set(Scene& s, bool second) const {
    const std::vector<Point3f>& v = second ? shrunk : mesh.vertices;
    s.update_vertices(0, {v.data(), v.size()});
    s.set_transform(0, second ? translate(0.25, -0.1, 0) : Mat4::identity());
    s.commit();
  }
};

std::vector<Backend> backends() {
  std::vector<Backend> b = {Backend::native};
  if (have_embree()) b.push_back(Backend::embree);
  return b;
}

class SceneThreads : public ::testing::TestWithParam<Backend> {};

// Two threads query (intersect, occluded, stats) while a third moves the mesh and its
// instance and commits. Every query that is not refused as uncommitted answers exactly as
// one of the two committed states does (each call on its own: a commit may come between
// a thread's intersect and its occluded).
TEST_P(SceneThreads, QueriesDuringMutationsSeeOneCommittedState) {
  SceneOptions opt;
  opt.backend = GetParam();
  opt.threads = 2;
  Scene scene(opt);
  const SceneStates states;
  scene.add_mesh({states.mesh.vertices.data(), states.mesh.vertices.size()},
                 {states.mesh.triangles.data(), states.mesh.triangles.size()});
  scene.add_instance(0, Mat4::identity());
  scene.commit();
  const Rays rays(24);
  states.set(scene, true);
  const Answer second = query(scene, rays);
  states.set(scene, false);
  const Answer first = query(scene, rays);
  ASSERT_FALSE(first.same_hits(second));  // the states are told apart
  ASSERT_NE(first.occluded, second.occluded);

  constexpr int kCycles = 12;
  std::atomic<bool> done{false};
  std::atomic<int> answered{0}, torn{0};
  auto reader = [&] {
    while (!done.load()) {
      try {
        const Answer a = query(scene, rays);
        if (!a.same_hits(first) && !a.same_hits(second)) ++torn;
        if (a.occluded != first.occluded && a.occluded != second.occluded) ++torn;
        ++answered;
        if (scene.stats().geometry_count != 1) ++torn;
      } catch (const std::invalid_argument&) {
        // Between a mutation and its commit: refused, as scene.h says.
      }
    }
  };
  std::thread r1(reader), r2(reader);
  for (int k = 0; k < 2 * kCycles; ++k) {
    states.set(scene, k % 2 == 0);
    // Queries waiting on the mutations are answered before the next one, however the
    // threads are scheduled: a bare loop of mutations can finish before any reader runs.
    const int before = answered.load();
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (answered.load() < before + 2 && std::chrono::steady_clock::now() < until) std::this_thread::yield();
  }
  done = true;
  r1.join(), r2.join();
  EXPECT_EQ(torn.load(), 0);
  EXPECT_GT(answered.load(), 0);
  EXPECT_TRUE(query(scene, rays) == first);  // kCycles pairs end on the first state
}

INSTANTIATE_TEST_SUITE_P(Backends, SceneThreads, ::testing::ValuesIn(backends()),
                         [](const auto& info) { return std::string(backend_name(info.param)); });

// Twelve spheres at disjoint depths, overlapping on screen: at every pixel the nearest one
// wins whatever order the draws arrive in (no depth ties between draws), so depth, triangle
// ids, barycentrics and attributes do not depend on the order; draw ids are a relabeling.
struct Spheres {
  static constexpr int kDraws = 12;
  gfxcore::testing::IndexedMesh mesh = gfxcore::testing::make_icosphere(2);
  std::vector<float> attributes;  // the object-space position, 3 channels
  std::vector<Mat4> mvp;
  Spheres() {
    for (const Point3f& p : mesh.vertices) attributes.insert(attributes.end(), {p.x, p.y, p.z});
    const Mat4 camera = perspective(50.0, 4.0 / 3.0, 0.1, 20.0) * look_at({0, 0, 4}, {0, 0, 0}, {0, 1, 0});
    for (int d = 0; d < kDraws; ++d)
      mvp.push_back(camera * translate(0.3 * (d % 4 - 1.5), 0.3 * (d / 4 - 1), -0.25 * d) * scale(0.2, 0.2, 0.1));
  }
  DrawCall call(int d) const {
    DrawCall c;
    c.positions = {mesh.vertices.data(), mesh.vertices.size()};
    c.mvp = &mvp[std::size_t(d)];
    c.triangles = {reinterpret_cast<const Triangle*>(mesh.triangles.data()), mesh.triangles.size()};
    c.attributes = attributes.data();
    c.attribute_count = c.attribute_stride = 3;
    return c;
  }
};

struct Buffers {
  std::vector<float> depth, barycentrics, attributes;
  std::vector<std::int32_t> triangle_id, draw_id;
  explicit Buffers(const Rasterizer& r) {
    const std::size_t n = std::size_t(r.width()) * r.height();
    depth.assign(r.depth(), r.depth() + n);
    barycentrics.assign(r.barycentrics(), r.barycentrics() + 2 * n);
    std::size_t channels = 0;
    const std::shared_ptr<const float[]> a = r.attributes(&channels);
    if (a) attributes.assign(a.get(), a.get() + channels * n);
    triangle_id.assign(r.triangle_id(), r.triangle_id() + n);
    draw_id.assign(r.draw_id(), r.draw_id() + n);
  }
};

// Whether `got` is `want` up to a one-to-one renaming of the draw ids.
bool same_up_to_draw_order(const Buffers& want, const Buffers& got) {
  if (want.depth != got.depth || want.triangle_id != got.triangle_id || want.barycentrics != got.barycentrics ||
      want.attributes != got.attributes)
    return false;
  std::map<std::int32_t, std::int32_t> forward, backward;
  for (std::size_t i = 0; i < want.draw_id.size(); ++i) {
    const auto f = forward.emplace(want.draw_id[i], got.draw_id[i]).first;
    const auto b = backward.emplace(got.draw_id[i], want.draw_id[i]).first;
    if (f->second != got.draw_id[i] || b->second != want.draw_id[i]) return false;
  }
  return true;
}

// Four threads draw three spheres each into one rasterizer (its lock serializes them): the
// buffers equal those of the twelve draws made in order on one thread.
TEST(RasterizerThreads, ConcurrentDrawsEqualSerialDraws) {
  const Spheres s;
  Rasterizer serial(96, 72, 2);
  std::vector<DrawStats> want(Spheres::kDraws);
  for (int d = 0; d < Spheres::kDraws; ++d) want[std::size_t(d)] = serial.draw(s.call(d));
  const Buffers reference(serial);
  ASSERT_GT(std::count(reference.draw_id.begin(), reference.draw_id.end(), 11), 0);  // the last sphere shows

  Rasterizer shared(96, 72, 2);
  std::vector<DrawStats> got(Spheres::kDraws);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (int d = t; d < Spheres::kDraws; d += 4) got[std::size_t(d)] = shared.draw(s.call(d));
    });
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(shared.draw_count(), Spheres::kDraws);
  EXPECT_TRUE(same_up_to_draw_order(reference, Buffers(shared)));
  for (int d = 0; d < Spheres::kDraws; ++d) {  // fragments depend on the order, the rest not
    EXPECT_EQ(got[std::size_t(d)].triangles_in, want[std::size_t(d)].triangles_in);
    EXPECT_EQ(got[std::size_t(d)].triangles_culled, want[std::size_t(d)].triangles_culled);
  }
}

RenderScene small_scene() {
  RenderScene s;
  const gfxcore::testing::IndexedMesh ico = gfxcore::testing::make_icosphere(2);
  Mesh sphere;  // no normals: the renderer computes them, on its own copy
  sphere.positions = ico.vertices;
  sphere.triangles = ico.triangles;
  s.meshes.push_back(sphere);
  Mesh floor;
  floor.positions = {{-3, -1, -3}, {3, -1, -3}, {3, -1, 3}, {-3, -1, 3}};
  floor.triangles = {{0, 2, 1}, {0, 3, 2}};
  floor.material = 0;
  s.meshes.push_back(floor);
  Material mirror;
  mirror.metallic = 1, mirror.roughness = 0.05f;
  s.materials.push_back(mirror);
  s.instances.push_back({0, translate(0, 0.2, 0), "sphere"});
  s.instances.push_back({1, Mat4::identity(), "floor"});
  Light sun;
  sun.direction = {-0.3f, -1, -0.2f};
  sun.intensity = 3;
  s.lights.push_back(sun);
  return s;
}

RenderOptions small_options(RenderMode mode, int size) {
  RenderOptions o;
  o.width = o.height = size;
  o.mode = mode;
  return o;
}

bool same_frame(const Frame& a, const Frame& b) {
  return a.hdr == b.hdr && a.color == b.color && a.instance == b.instance && a.triangle == b.triangle;
}

// Renderers are built on one thread while another copies the same source scene (both only
// read it), then two threads render from one renderer at once (render() is serialized):
// every frame equals the frame of a renderer built and used alone.
TEST(RendererThreads, BuiltWhileTheSourceIsCopiedAndRenderedFromTwoThreads) {
  const RenderScene source = small_scene();
  const Camera camera = default_camera(source);
  const RenderOptions opt = small_options(RenderMode::hybrid, 40);
  const Frame reference = Renderer(source, Backend::native, 1).render(camera, opt);

  constexpr int kCopies = 3;
  std::vector<std::unique_ptr<Renderer>> built;
  std::vector<RenderScene> copies;
  std::thread builder([&] {
    for (int k = 0; k < kCopies; ++k) built.push_back(std::make_unique<Renderer>(source, Backend::native, 2));
  });
  std::thread copier([&] {
    for (int k = 0; k < kCopies; ++k) copies.push_back(source);
  });
  builder.join(), copier.join();
  for (const RenderScene& c : copies) {
    const std::vector<Point3f>& a = c.meshes[0].positions;
    const std::vector<Point3f>& b = source.meshes[0].positions;
    EXPECT_TRUE(a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Point3f)) == 0);
    EXPECT_TRUE(c.meshes[0].normals.empty());  // the renderer's normals stayed in its copy
  }
  for (const auto& r : built) EXPECT_TRUE(same_frame(r->render(camera, opt), reference));

  Frame a, b;
  std::thread ta([&] { a = built[0]->render(camera, opt); });
  std::thread tb([&] { b = built[0]->render(camera, opt); });
  ta.join(), tb.join();
  EXPECT_TRUE(same_frame(a, reference));
  EXPECT_TRUE(same_frame(b, reference));
}

// Runs `call(size, token)` on this thread while another thread cancels the token once the
// call has polled it (its poll runs on this thread, inside the call). A call that finished
// before the cancel arrived is retried with twice the work, up to 2^6 times the first
// size; returns whether a call threw Cancelled.
template <class Call>
bool cancelled_from_another_thread(std::size_t size, Call&& call) {
  for (int attempt = 0; attempt < 7; ++attempt, size *= 2) {
    std::atomic<bool> polled{false}, finished{false};
    CancelToken token([&] {
      polled = true;
      return false;
    });
    std::thread canceller([&] {
      while (!polled.load() && !finished.load()) std::this_thread::yield();
      if (polled.load()) token.cancel();
    });
    bool threw = false;
    try {
      call(size, token);
    } catch (const Cancelled&) {
      threw = true;
    }
    finished = true;
    canceller.join();
    if (threw) return true;
  }
  return false;
}

TEST_P(SceneThreads, CancelStopsIntersectAndOccludedAndTheSceneStillAnswers) {
  SceneOptions opt;
  opt.backend = GetParam();
  opt.threads = 2;
  Scene scene(opt);
  const SceneStates states;
  scene.add_mesh({states.mesh.vertices.data(), states.mesh.vertices.size()},
                 {states.mesh.triangles.data(), states.mesh.triangles.size()});
  scene.commit();
  const Rays rays(16);
  const Answer reference = query(scene, rays);
  // One ray repeated (stride-0 views): any amount of work without memory for the rays.
  const Point3f o{0, 0, 3};
  const Vector3f d{0.1f, 0.05f, -1};
  const float tnear = 0, tfar = kInf;
  auto batch = [&](std::size_t n) {
    return RayBatch::from_rows({&o, n, 0}, {&d, n, 0}, RayBatch::uniform(tnear, n), RayBatch::uniform(tfar, n));
  };
  EXPECT_TRUE(cancelled_from_another_thread(1 << 16, [&](std::size_t n, const CancelToken& token) {
    Hits hits;
    scene.intersect(batch(n), hits, &token);
  }));
  EXPECT_TRUE(query(scene, rays) == reference);
  EXPECT_TRUE(cancelled_from_another_thread(1 << 16, [&](std::size_t n, const CancelToken& token) {
    std::unique_ptr<bool[]> out(new bool[n]);
    scene.occluded(batch(n), {out.get(), n}, &token);
  }));
  EXPECT_TRUE(query(scene, rays) == reference);
}

TEST(RasterizerThreads, CancelStopsADrawAndTheRasterizerStillDraws) {
  const Spheres s;
  Rasterizer fresh(96, 72, 2);
  fresh.draw(s.call(0));
  const Buffers reference(fresh);

  Rasterizer r(96, 72, 2);
  // One small triangle repeated (a stride-0 index view): any amount of setup and binning.
  const ClipPoint pts[3] = {{0, 0, 0.5f, 1}, {0.05f, 0, 0.5f, 1}, {0, 0.05f, 0.5f, 1}};
  const Triangle tri{{0, 1, 2}};
  EXPECT_TRUE(cancelled_from_another_thread(1 << 15, [&](std::size_t n, const CancelToken& token) {
    DrawCall c;
    c.clip_positions = {pts, 3};
    c.triangles = {&tri, n, 0};
    c.cull = CullMode::none;
    c.cancel = &token;
    r.draw(c);
  }));
  r.clear();
  r.draw(s.call(0));
  EXPECT_TRUE(same_up_to_draw_order(reference, Buffers(r)));
  EXPECT_EQ(r.draw_count(), 1);
}

TEST(RendererThreads, CancelStopsARenderAndTheRendererStillRenders) {
  const RenderScene source = small_scene();
  const Camera camera = default_camera(source);
  const Renderer renderer(source, Backend::native, 2);
  const RenderOptions small = small_options(RenderMode::raytrace, 32);
  const Frame reference = renderer.render(camera, small);
  for (RenderMode mode : {RenderMode::raytrace, RenderMode::hybrid, RenderMode::raster}) {
    EXPECT_TRUE(cancelled_from_another_thread(64, [&](std::size_t n, const CancelToken& token) {
      RenderOptions o = small_options(mode, int(std::min<std::size_t>(n, kMaxFramebufferSize)));
      o.cancel = &token;
      renderer.render(camera, o);
    })) << render_mode_name(mode);
    EXPECT_TRUE(same_frame(renderer.render(camera, small), reference)) << render_mode_name(mode);
  }
}

// The poll alone (the Python binding's KeyboardInterrupt check) cancels too, on the
// calling thread.
TEST(CancelToken, APollThatAsksToStopCancels) {
  Scene scene;
  const SceneStates states;
  scene.add_mesh({states.mesh.vertices.data(), states.mesh.vertices.size()},
                 {states.mesh.triangles.data(), states.mesh.triangles.size()});
  scene.commit();
  const Rays rays(16);
  const CancelToken stop([] { return true; });
  Hits hits;
  EXPECT_THROW(scene.intersect(rays.view(), hits, &stop), Cancelled);
  const CancelToken go([] { return false; });
  EXPECT_NO_THROW(scene.intersect(rays.view(), hits, &go));
  EXPECT_TRUE(stop.cancelled());
  EXPECT_FALSE(go.cancelled());
}

}  // namespace

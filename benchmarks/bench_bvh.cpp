// Ray tracing throughput (rays/s) and BVH build speed (triangles/s), native and Embree
// side by side, on 1 and 2 scene threads. The native traversal runs its AVX2 kernel and,
// for reference, its scalar one (set_max_isa); Embree is pinned to AVX2 (rtcNewDevice
// "isa=avx2") for a like-for-like ISA and gets 64 rays per call (rtcIntersect1M).
//   S1  icosphere, 8 subdivisions: 1,310,720 triangles (generated)
//   R1  primary rays of a 1920x1080 pinhole camera outside the bounds, aimed at the center
//   R2  2M incoherent rays: origins uniform in the bounds, directions uniform on the sphere
//   R3  occlusion of the R2 rays with tfar = half the bounds' diagonal
// GFXCORE_BENCH_SMALL=1 shrinks everything (5 subdivisions, 1/36 of the rays) for the
// ctest smoke run.
#include <gfxcore/cpu.h>
#include <gfxcore/scene.h>

#include "icosphere.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace {

using namespace gfxcore;

bool small() {
  const char* s = std::getenv("GFXCORE_BENCH_SMALL");
  return s != nullptr && *s == '1';
}

const testing::IndexedMesh& s1() {
  static const testing::IndexedMesh mesh = testing::make_icosphere(small() ? 5 : 8);
  return mesh;
}

struct Rays {
  std::vector<Point3f> o;
  std::vector<Vector3f> d;
  float tfar = std::numeric_limits<float>::infinity();
};

// The icosphere's bounds are [-1, 1]^3.
const Rays& primary() {
  static const Rays r = [] {
    const int w = small() ? 320 : 1920, h = small() ? 180 : 1080;
    Rays rays;
    const float eye[3] = {0.3f, 0.4f, 3.0f};
    const float tan_half = std::tan(0.5f * 45.0f * 3.14159265f / 180.0f), aspect = float(w) / float(h);
    // Camera basis looking at the origin (up = +y).
    float f[3] = {-eye[0], -eye[1], -eye[2]};
    const float fl = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    for (float& c : f) c /= fl;
    float r[3] = {f[2] * 0 - f[1] * 0 + (-f[2]), 0, f[0]};  // f x up = (-f.z, 0, f.x)
    const float rl = std::sqrt(r[0] * r[0] + r[2] * r[2]);
    r[0] /= rl, r[2] /= rl;
    const float u[3] = {r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]};
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const float sx = (2 * (x + 0.5f) / float(w) - 1) * tan_half * aspect, sy = (1 - 2 * (y + 0.5f) / float(h)) * tan_half;
        rays.o.push_back({eye[0], eye[1], eye[2]});
        rays.d.push_back({f[0] + sx * r[0] + sy * u[0], f[1] + sx * r[1] + sy * u[1], f[2] + sx * r[2] + sy * u[2]});
      }
    return rays;
  }();
  return r;
}

const Rays& incoherent() {
  static const Rays r = [] {
    Rays rays;
    const std::size_t n = small() ? 2000000 / 36 : 2000000;
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> pos(-1, 1);
    std::normal_distribution<float> g;
    for (std::size_t i = 0; i < n; ++i) {
      rays.o.push_back({pos(rng), pos(rng), pos(rng)});
      rays.d.push_back({g(rng), g(rng), g(rng)});
    }
    rays.tfar = std::sqrt(12.0f) / 2;  // half the diagonal of [-1, 1]^3 (R3)
    return rays;
  }();
  return r;
}

SceneOptions options(Backend b, int threads, BuildMethod m = BuildMethod::binned) {
  SceneOptions o;
  o.backend = b;
  o.threads = threads;
  o.build.method = m;
  if (b == Backend::embree) o.embree_config = "isa=avx2";
  return o;
}

Scene& scene(Backend b, int threads) {
  static std::map<std::pair<int, int>, std::unique_ptr<Scene>> cache;
  auto& s = cache[{int(b), threads}];
  if (!s) {
    s = std::make_unique<Scene>(options(b, threads));
    const auto& m = s1();
    s->add_mesh({m.vertices.data(), m.vertices.size()}, {m.triangles.data(), m.triangles.size()});
    s->commit();
  }
  return *s;
}

void label(benchmark::State& state, Backend b) {
  state.SetLabel(b == Backend::embree ? "embree isa=avx2" : std::string("native ") + isa_name(active_isa()));
}

// Caps the native kernels' ISA for one benchmark.
class IsaCap {
 public:
  explicit IsaCap(Isa isa) { set_max_isa(isa); }
  ~IsaCap() { set_max_isa(Isa::avx512); }
  IsaCap(const IsaCap&) = delete;
  IsaCap& operator=(const IsaCap&) = delete;
};

void BM_trace(benchmark::State& state, Backend b, int workload, Isa isa) {
  if (b == Backend::embree && !have_embree()) return state.SkipWithError("built without Embree");
  if (supported_isa() < isa) return state.SkipWithError("ISA not supported by this CPU");
  const IsaCap cap(isa);
  const int threads = int(state.range(0));
  Scene& s = scene(b, threads);
  const Rays& rays = workload == 1 ? primary() : incoherent();
  const std::size_t n = rays.o.size();
  const float tnear = 0, tfar = workload == 3 ? rays.tfar : std::numeric_limits<float>::infinity();
  const RayBatch batch = RayBatch::from_rows({rays.o.data(), n}, {rays.d.data(), n}, RayBatch::uniform(tnear, n),
                                             RayBatch::uniform(tfar, n));
  Hits hits;
  std::unique_ptr<bool[]> occ(new bool[n]);
  for (auto _ : state) {
    if (workload == 3) s.occluded(batch, {occ.get(), n});
    else s.intersect(batch, hits);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(n));
  label(state, b);
}

void BM_build(benchmark::State& state, Backend b, BuildMethod m) {
  if (b == Backend::embree && !have_embree()) return state.SkipWithError("built without Embree");
  const int threads = int(state.range(0));
  const auto& mesh = s1();
  double sah = 0;
  for (auto _ : state) {
    Scene s(options(b, threads, m));
    s.add_mesh({mesh.vertices.data(), mesh.vertices.size()}, {mesh.triangles.data(), mesh.triangles.size()});
    s.commit();
    state.PauseTiming();
    sah = s.stats().bottom[0].bvh.sah_cost;  // 0 under Embree (no stats)
    state.ResumeTiming();
  }
  // The binary tree's SAH cost (C_trav = C_isect = 1, normalised by the root's area).
  if (b == Backend::native) state.counters["sah_cost"] = sah;
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(mesh.triangles.size()));
  label(state, b);
}

#define GFXCORE_TRACE(name, backend, workload, isa)                                               \
  BENCHMARK_CAPTURE(BM_trace, name, backend, workload, isa)->Arg(1)->Arg(2)->ArgName("threads") \
      ->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(small() ? 0.01 : 0.5)

GFXCORE_TRACE(R1_primary_native_avx2, Backend::native, 1, Isa::avx2);
GFXCORE_TRACE(R1_primary_embree_avx2, Backend::embree, 1, Isa::avx2);
GFXCORE_TRACE(R2_incoherent_native_avx2, Backend::native, 2, Isa::avx2);
GFXCORE_TRACE(R2_incoherent_embree_avx2, Backend::embree, 2, Isa::avx2);
GFXCORE_TRACE(R3_occlusion_native_avx2, Backend::native, 3, Isa::avx2);
GFXCORE_TRACE(R3_occlusion_embree_avx2, Backend::embree, 3, Isa::avx2);
GFXCORE_TRACE(R1_primary_native_scalar, Backend::native, 1, Isa::scalar);
GFXCORE_TRACE(R2_incoherent_native_scalar, Backend::native, 2, Isa::scalar);
GFXCORE_TRACE(R3_occlusion_native_scalar, Backend::native, 3, Isa::scalar);

BENCHMARK_CAPTURE(BM_build, S1_binned_native, Backend::native, BuildMethod::binned)
    ->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(small() ? 2 : 3);
BENCHMARK_CAPTURE(BM_build, S1_sweep_native, Backend::native, BuildMethod::sweep)
    ->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(small() ? 2 : 1);
BENCHMARK_CAPTURE(BM_build, S1_embree_avx2, Backend::embree, BuildMethod::binned)
    ->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(small() ? 2 : 3);

}  // namespace

BENCHMARK_MAIN();

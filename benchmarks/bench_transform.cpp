// Vertex stage throughput: gfxcore::project, vertices/s, per ISA, on 1 and 2 threads
// (each benchmark thread projects its own buffer; the rate is the sum over threads).
#include <gfxcore/cpu.h>
#include <gfxcore/math.h>

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

namespace {

using namespace gfxcore;

struct Batch {
  std::vector<Point3f> in;
  std::vector<ScreenPoint> out;
  explicit Batch(std::size_t n) : in(n), out(n) {
    std::mt19937 rng(42);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    for (auto& p : in) p = {u(rng), u(rng), u(rng)};
  }
};

void BM_project(benchmark::State& state, Isa isa) {
  if (supported_isa() < isa) {
    state.SkipWithError("ISA not supported on this CPU");
    return;
  }
  set_max_isa(isa);
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  Batch batch(n);
  const Mat4 mvp = perspective(60, 16.0 / 9, 0.1, 100) * look_at({0, 0, 3}, {0, 0, 0}, {0, 1, 0});
  for (auto _ : state) {
    project({batch.in.data(), n}, mvp, 1920, 1080, {batch.out.data(), n});
    benchmark::DoNotOptimize(batch.out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(n));
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(n) *
                          static_cast<int64_t>(sizeof(Point3f) + sizeof(ScreenPoint)));
  state.SetLabel(isa_name(isa));
}

// 4K vertices stay in L1/L2; 1M (24 MB in + out) streams from memory.
BENCHMARK_CAPTURE(BM_project, scalar, Isa::scalar)->Arg(4096)->Arg(1 << 20)->Threads(1)->Threads(2)->UseRealTime();
BENCHMARK_CAPTURE(BM_project, avx2, Isa::avx2)->Arg(4096)->Arg(1 << 20)->Threads(1)->Threads(2)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();

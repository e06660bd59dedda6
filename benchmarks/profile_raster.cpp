// One steady-state draw of a workload of raster_workloads.h, for instruction profiles:
//   valgrind --tool=callgrind --collect-atstart=no build/test/benchmarks/profile_raster W1_small
// draws the workload twice (the first grows the bins to their steady size) and, under
// callgrind, collects only the second draw. Prints the draw's statistics and a hash of
// every output buffer (depth, ids, barycentrics), which must not change when the
// rasterizer is optimized.
// With a repetition count it also times that many further draws (each after a clear)
// and prints the best, for A/B runs of two builds in one session (LD_LIBRARY_PATH).
//   profile_raster NAME [threads=1] [scalar|avx2|avx512] [repetitions=0]
#include <gfxcore/cpu.h>
#include <gfxcore/raster.h>

#include "raster_workloads.h"

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#else
#define CALLGRIND_TOGGLE_COLLECT
#endif

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

using namespace gfxcore;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: profile_raster W1_small|W2_sphere|W3_large|W4_near [threads] [scalar|avx2|avx512] [reps]\n");
    return 2;
  }
  const std::string name = argv[1];
  const int threads = argc > 2 ? std::atoi(argv[2]) : 1;
  try {
    if (argc > 3) set_max_isa(parse_isa(argv[3]));
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "profile_raster: %s\n", e.what());
    return 2;
  }
  const workloads::Workload w = name == "W1_small"    ? workloads::w1_small()
                                : name == "W2_sphere" ? workloads::w2_sphere()
                                : name == "W3_large"  ? workloads::w3_large()
                                                      : workloads::w4_near();
  const DrawCall c = workloads::draw_call(w);
  Rasterizer r(workloads::kWidth, workloads::kHeight, threads);
  r.draw(c);
  r.clear();
  CALLGRIND_TOGGLE_COLLECT;
  const DrawStats st = r.draw(c);
  CALLGRIND_TOGGLE_COLLECT;
  const std::size_t n = std::size_t(r.width()) * std::size_t(r.height());
  std::uint64_t h = workloads::kFnvBasis;
  h = workloads::fnv1a(h, r.depth(), n * 4);
  h = workloads::fnv1a(h, r.triangle_id(), n * 4);
  h = workloads::fnv1a(h, r.draw_id(), n * 4);
  h = workloads::fnv1a(h, r.barycentrics(), n * 8);
  double best = 0;
  for (int i = 0, reps = argc > 4 ? std::atoi(argv[4]) : 0; i < reps; ++i) {
    r.clear();
    const auto t0 = std::chrono::steady_clock::now();
    r.draw(c);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    best = i == 0 ? ms : std::min(best, ms);
  }
  if (best > 0) std::printf("%s: best draw %.1f ms (%d threads)\n", w.name.c_str(), best, threads);
  std::printf("%s: %zu triangles, %llu culled, %llu clipped, %llu fragments, isa %s, output hash %016llx\n",
              w.name.c_str(), w.triangles.size(), (unsigned long long)st.triangles_culled,
              (unsigned long long)st.triangles_clipped, (unsigned long long)st.fragments, isa_name(active_isa()),
              (unsigned long long)h);
  return 0;
}

// One workload of raster_workloads.h, drawn on request: the server half of ab_draws.py,
// which starts one of these per build of libgfxcore (LD_LIBRARY_PATH) and alternates
// draws between them, so that every build sees the same moments of a noisy machine.
//   ab_draws WORKLOAD THREADS
// WORKLOAD: W1_small, W2_sphere, W3_large, W4_near (plain draws) or W2_ggx, W2_lambert
// (one-pass shaded draws, as bench_raster's W2_*_one_pass). Reads commands from stdin, one
// per line, and answers each with one line: "d" draws once (a clear and the draw) and
// prints its milliseconds; "h" prints a 64-bit FNV-1a hash of the outputs (color for a
// shaded draw, else depth, triangle ids and barycentrics), which must be the same for
// builds that claim the same results.
#include <gfxcore/raster.h>

#include "raster_workloads.h"

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: ab_draws WORKLOAD THREADS\n");
    return 2;
  }
  const std::string name = argv[1];
  const int threads = std::atoi(argv[2]);
  const bool shaded = name == "W2_ggx" || name == "W2_lambert";
  workloads::Workload w;
  if (name == "W1_small") w = workloads::w1_small();
  else if (name == "W2_sphere" || shaded) w = workloads::w2_sphere();
  else if (name == "W3_large") w = workloads::w3_large();
  else if (name == "W4_near") w = workloads::w4_near();
  else {
    std::fprintf(stderr, "ab_draws: unknown workload %s\n", name.c_str());
    return 2;
  }
  std::unique_ptr<workloads::ShadedW2> shade;
  gfxcore::DrawCall c = workloads::draw_call(w);
  if (shaded) {
    shade = std::make_unique<workloads::ShadedW2>(w, name == "W2_ggx" ? gfxcore::ShadingModel::metal_rough
                                                                       : gfxcore::ShadingModel::lambert);
    shade->attach(c);
    c.shade = &shade->params;
  }
  gfxcore::Rasterizer r(workloads::kWidth, workloads::kHeight, threads);
  const auto draw = [&] {
    const auto t0 = std::chrono::steady_clock::now();
    r.clear();
    r.draw(c);
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  draw();  // the bins and buffers grow to their steady size
  char line[64];
  while (std::fgets(line, sizeof line, stdin)) {
    if (line[0] == 'h') {
      const std::size_t n = std::size_t(workloads::kWidth) * workloads::kHeight;
      std::uint64_t h = workloads::kFnvBasis;
      if (shaded) {
        h = workloads::fnv1a(h, r.color(), 4 * n);
      } else {
        h = workloads::fnv1a(h, r.depth(), n * sizeof(float));
        h = workloads::fnv1a(h, r.triangle_id(), n * sizeof(std::int32_t));
        h = workloads::fnv1a(h, r.barycentrics(), 2 * n * sizeof(float));
      }
      std::printf("%016llx\n", static_cast<unsigned long long>(h));
    } else {
      std::printf("%.3f\n", draw());
    }
    std::fflush(stdout);
  }
  return 0;
}

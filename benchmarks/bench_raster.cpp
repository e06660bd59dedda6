// Rasterizer throughput on the workloads of raster_workloads.h at 1920x1080: triangles/s
// (items) and fragments/s, per ISA, with 1 and 2 threads. Each iteration clears the
// framebuffer and draws the whole workload.
//   bench_raster [benchmark flags]           run the suite
//   bench_raster --dump-workloads DIR        write the workloads for benchmarks/peers
#include <gfxcore/cpu.h>
#include <gfxcore/raster.h>

#include "raster_workloads.h"

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <string>

namespace {

using namespace gfxcore;

const workloads::Workload& get(const std::string& name) {
  static const workloads::Workload w1 = workloads::w1_small(), w2 = workloads::w2_sphere(),
                                   w3 = workloads::w3_large(), w4 = workloads::w4_near();
  if (name == w1.name) return w1;
  if (name == w2.name) return w2;
  if (name == w3.name) return w3;
  return w4;
}

void BM_raster(benchmark::State& state, std::string name, Isa isa) {
  if (supported_isa() < isa) {
    state.SkipWithError("ISA not supported on this CPU");
    return;
  }
  set_max_isa(isa);
  const workloads::Workload& w = get(name);
  Rasterizer r(workloads::kWidth, workloads::kHeight, static_cast<int>(state.range(0)));
  const DrawCall c = workloads::draw_call(w);
  DrawStats st;
  for (auto _ : state) {
    r.clear();
    st = r.draw(c);
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(w.triangles.size()));
  state.counters["fragments_per_second"] =
      benchmark::Counter(double(st.fragments) * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["fragments"] = double(st.fragments);
  state.counters["threads"] = double(state.range(0));
  state.SetLabel(isa_name(isa));
}

// W2 shaded: W2 with normals and positions as attributes, then the shading pass with one
// light: Lambert (W2_lambert, issue 3's "W2-shaded") or the seed's Cook-Torrance with a
// point light (W2_ggx). Each iteration is clear + draw + shade, or (one_pass) clear + a
// shaded draw (DrawCall::shade): the same output, shaded as the tiles are drawn.
void BM_shaded(benchmark::State& state, ShadingModel model, bool one_pass, Isa isa) {
  if (supported_isa() < isa) {
    state.SkipWithError("ISA not supported on this CPU");
    return;
  }
  set_max_isa(isa);
  const workloads::Workload& w = get("W2_sphere");
  const workloads::ShadedW2 shaded(w, model);
  Rasterizer r(workloads::kWidth, workloads::kHeight, static_cast<int>(state.range(0)));
  DrawCall c = workloads::draw_call(w);
  shaded.attach(c);
  const ShadeParams& p = shaded.params;
  if (one_pass) c.shade = &p;
  for (auto _ : state) {
    r.clear();
    r.draw(c);
    if (!one_pass) r.shade(p);
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(w.triangles.size()));
  state.counters["pixels_per_second"] =
      benchmark::Counter(double(workloads::kWidth) * workloads::kHeight * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["threads"] = double(state.range(0));
  state.SetLabel(isa_name(isa));
}

void register_all() {
  for (const char* name : {"W1_small", "W2_sphere", "W3_large", "W4_near"})
    for (Isa isa : {Isa::scalar, Isa::avx2}) {
      const std::string id = std::string("BM_raster/") + name + "/" + isa_name(isa);
      benchmark::RegisterBenchmark(id.c_str(), BM_raster, std::string(name), isa)
          ->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond);
    }
  // The shading pass also has an AVX-512 variant (the rasterizer runs its AVX2 one there).
  for (Isa isa : {Isa::scalar, Isa::avx2, Isa::avx512})
    for (bool one_pass : {false, true})
      for (auto model : {ShadingModel::lambert, ShadingModel::metal_rough}) {
        const std::string id = std::string("BM_raster/") + (model == ShadingModel::lambert ? "W2_lambert" : "W2_ggx") +
                               (one_pass ? "_one_pass/" : "/") + isa_name(isa);
        benchmark::RegisterBenchmark(id.c_str(), BM_shaded, model, one_pass, isa)
            ->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond);
      }
}

bool dump(const std::string& dir) {
  for (const char* name : {"W1_small", "W2_sphere", "W3_large", "W4_near"}) {
    const workloads::Workload& w = get(name);
    const std::string base = dir + "/" + name;
    std::ofstream p(base + ".positions.f32", std::ios::binary), t(base + ".triangles.u32", std::ios::binary),
        m(base + ".meta.txt");
    p.write(reinterpret_cast<const char*>(w.positions.data()), std::streamsize(w.positions.size() * sizeof(ClipPoint)));
    t.write(reinterpret_cast<const char*>(w.triangles.data()), std::streamsize(w.triangles.size() * sizeof(Triangle)));
    m << "cull " << (w.cull == CullMode::back ? "back" : "none") << "\nmvp";
    for (double v : w.mvp.m) m << ' ' << v;
    m << "\n";
    if (!p || !t || !m) return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "--dump-workloads") == 0) {
    if (!dump(argv[2])) {
      std::fprintf(stderr, "bench_raster: cannot write to %s\n", argv[2]);
      return 1;
    }
    return 0;
  }
  register_all();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

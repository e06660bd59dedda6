// Shading and textures: texture samples/s per filter, and shaded pixels/s of a full-screen
// 1920x1080 Cook-Torrance pass with one base-color texture, with 1 and 2 threads.
#include <gfxcore/raster.h>
#include <gfxcore/shading.h>
#include <gfxcore/texture.h>

#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace {

using namespace gfxcore;

// A 1024 x 1024 RGB texture with detail at every scale (value noise of a few octaves).
const Texture& texture() {
  static const Texture tex = [] {
    const int n = 1024;
    std::vector<float> t(std::size_t(n) * n * 3);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0, 1);
    for (float& v : t) v = u(rng);
    return Texture(t.data(), n, n, 3, Wrap::repeat, true);
  }();
  return tex;
}

// Coherent lookups, as a rasterizer makes them: a 1024 x 1024 grid of uv over the texture
// seen at a slant (1 texel per sample across, 4 along).
struct Lookups {
  std::vector<Vec2f> uv;
  Vec2f dx{1.0f / 1024, 0.0f}, dy{0.0f, 4.0f / 1024};
  Lookups() {
    for (int j = 0; j < 1024; ++j)
      for (int i = 0; i < 1024; ++i) uv.push_back({(i + 0.5f) / 1024, 4 * (j + 0.5f) / 1024});
  }
};

void BM_sample(benchmark::State& state, Filter filter) {
  static const Lookups l;
  const Texture& tex = texture();
  tbb::task_arena arena(int(state.range(0)));
  std::vector<float> out(l.uv.size() * 3);
  for (auto _ : state) {
    arena.execute([&] {
      tex.sample(l.uv.size(), {l.uv.data(), l.uv.size()}, {&l.dx, 1}, {&l.dy, 1}, filter, 16, out.data());
    });
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(l.uv.size()));
}
BENCHMARK_CAPTURE(BM_sample, nearest, Filter::nearest)->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_sample, bilinear, Filter::bilinear)->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_sample, trilinear, Filter::trilinear)->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_sample, anisotropic, Filter::anisotropic)->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond);

// Texel layout: the library stores each level row-major (so that tex.levels are plain
// (H, W, C) views). This measures the alternative the shading issue asks about: the same
// pyramid in 4 x 4 texel tiles, sampled with the same trilinear arithmetic (repeat wrap),
// against row-major addressing of the same copy, on the same lookups.
struct LayoutPyramid {
  struct Level {
    int w, h, tiles_x;
    std::vector<float> rows, tiles;
  };
  std::vector<Level> levels;
  explicit LayoutPyramid(const Texture& t) {
    for (int k = 0; k < t.levels(); ++k) {
      Level l{t.level_width(k), t.level_height(k), (t.level_width(k) + 3) / 4, {}, {}};
      const float* d = t.level_data(k);
      l.rows.assign(d, d + std::size_t(l.w) * l.h * 3);
      l.tiles.assign(std::size_t(l.tiles_x) * ((l.h + 3) / 4) * 16 * 3, 0.0f);
      for (int j = 0; j < l.h; ++j)
        for (int i = 0; i < l.w; ++i)
          for (int c = 0; c < 3; ++c) l.tiles[tiled(l, i, j) + c] = d[(std::size_t(j) * l.w + i) * 3 + c];
      levels.push_back(std::move(l));
    }
  }
  static std::size_t tiled(const Level& l, int i, int j) {
    return ((std::size_t(j >> 2) * l.tiles_x + (i >> 2)) * 16 + (j & 3) * 4 + (i & 3)) * 3;
  }
  template <bool Tiled>
  void bilinear(int k, float u, float v, float* out) const {
    const Level& l = levels[std::size_t(k)];
    const float x = u * l.w - 0.5f, y = v * l.h - 0.5f;
    const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    const float ax = x - x0, ay = y - y0;
    auto wrap = [](int q, int n) { return ((q % n) + n) % n; };
    const int i0 = wrap(x0, l.w), i1 = wrap(x0 + 1, l.w), j0 = wrap(y0, l.h), j1 = wrap(y0 + 1, l.h);
    auto at = [&](int i, int j) {
      return Tiled ? &l.tiles[tiled(l, i, j)] : &l.rows[(std::size_t(j) * l.w + i) * 3];
    };
    const float *a = at(i0, j0), *b = at(i1, j0), *c = at(i0, j1), *d = at(i1, j1);
    for (int ch = 0; ch < 3; ++ch) {
      const float top = a[ch] + ax * (b[ch] - a[ch]), bottom = c[ch] + ax * (d[ch] - c[ch]);
      out[ch] = top + ay * (bottom - top);
    }
  }
  template <bool Tiled>
  void trilinear(float u, float v, float lambda, float* out) const {
    const int l0 = std::min(int(lambda), int(levels.size()) - 2);
    const float t = lambda - float(l0);
    float a[3], b[3];
    bilinear<Tiled>(l0, u, v, a);
    bilinear<Tiled>(l0 + 1, u, v, b);
    for (int c = 0; c < 3; ++c) out[c] = a[c] + t * (b[c] - a[c]);
  }
};

void BM_layout(benchmark::State& state, bool tiled) {
  static const Lookups l;
  static const LayoutPyramid pyr(texture());
  std::vector<float> out(l.uv.size() * 3);
  const float lambda = 2.0f;  // the level of the lookups' footprint (4 texels along)
  for (auto _ : state) {
    for (std::size_t i = 0; i < l.uv.size(); ++i) {
      if (tiled) pyr.trilinear<true>(l.uv[i].x, l.uv[i].y, lambda, &out[3 * i]);
      else pyr.trilinear<false>(l.uv[i].x, l.uv[i].y, lambda, &out[3 * i]);
    }
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(l.uv.size()));
}
BENCHMARK_CAPTURE(BM_layout, row_major, false)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_layout, tiled_4x4, true)->UseRealTime()->Unit(benchmark::kMillisecond);

// The shading pass alone, over a screen-filling quad drawn once.
void BM_shade_fullscreen(benchmark::State& state) {
  const int w = 1920, h = 1080;
  Rasterizer r(w, h, int(state.range(0)));
  const ClipPoint pos[4] = {{-1, -1, 0, 1}, {1, -1, 0, 1}, {1, 1, 0, 1}, {-1, 1, 0, 1}};
  // normal, world position, uv (4 repeats across the screen)
  const float attr[4][8] = {{0, 0, 1, -1, -1, 0, 0, 4}, {0, 0, 1, 1, -1, 0, 4, 4}, {0, 0, 1, 1, 1, 0, 4, 0}, {0, 0, 1, -1, 1, 0, 0, 0}};
  const Triangle tris[2] = {{{0, 1, 2}}, {{0, 2, 3}}};
  DrawCall c;
  c.clip_positions = {pos, 4};
  c.triangles = {tris, 2};
  c.cull = CullMode::none;
  c.attributes = &attr[0][0];
  c.attribute_count = c.attribute_stride = 8;
  r.draw(c);
  const Light light = Light::point({0.5f, 0.8f, 1.5f}, {3, 3, 3}, 1.0f, Light::Falloff::none);
  ShadeParams p;
  p.normal_channel = 0;
  p.position_channel = 3;
  p.uv_channel = 6;
  p.eye = {0, 0, 2};
  const Texture* table[1] = {&texture()};
  p.textures = table;
  p.texture_count = 1;
  p.material.base_color_texture.texture = 0;
  p.material.base_color = {1, 1, 1, 1};
  p.lights = &light;
  p.light_count = 1;
  for (auto _ : state) r.shade(p);
  state.SetItemsProcessed(int64_t(state.iterations()) * w * h);
}
BENCHMARK(BM_shade_fullscreen)->Arg(1)->Arg(2)->ArgName("threads")->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

// The rasterizer's benchmark workloads (issue 3), seeded. bench_raster draws them, and
// `bench_raster --dump-workloads DIR` writes them as raw arrays for the peers script,
// so that llvmpipe draws exactly the same triangles.
#pragma once

#include <gfxcore/math.h>
#include <gfxcore/raster.h>

#include "icosphere.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace workloads {

inline constexpr int kWidth = 1920, kHeight = 1080;

struct Workload {
  std::string name;
  std::vector<gfxcore::ClipPoint> positions;  // homogeneous; transformed by mvp
  std::vector<gfxcore::Triangle> triangles;
  gfxcore::Mat4 mvp = gfxcore::Mat4::identity();
  gfxcore::CullMode cull = gfxcore::CullMode::none;
};

// The draw of a workload as every benchmark issues it (depth test less); the workload
// must outlive the call's views.
inline gfxcore::DrawCall draw_call(const Workload& w) {
  gfxcore::DrawCall c;
  c.clip_positions = {w.positions.data(), w.positions.size()};
  c.triangles = {w.triangles.data(), w.triangles.size()};
  c.mvp = &w.mvp;
  c.cull = w.cull;
  c.depth_test = gfxcore::DepthTest::less;
  return c;
}

// W2 as a shaded draw (bench_raster's BM_shaded, ab_draws): six attribute channels per
// vertex (its position's x, y, z twice, as the normal and the position), and the seed's
// Cook-Torrance with one point light (metal_rough) or Lambert with one directional light.
// Holds what the draw's views point at: neither copied nor moved.
struct ShadedW2 {
  std::vector<float> attributes;
  gfxcore::Light light;
  gfxcore::ShadeParams params;

  ShadedW2(const Workload& w, gfxcore::ShadingModel model) {
    using gfxcore::Light;
    attributes.reserve(w.positions.size() * 6);
    for (const gfxcore::ClipPoint& p : w.positions) attributes.insert(attributes.end(), {p.x, p.y, p.z, p.x, p.y, p.z});
    light = model == gfxcore::ShadingModel::lambert
                ? Light::directional({-0.4f, -0.5f, -0.77f}, {1.0f, 1.0f, 1.0f})
                : Light::point({2.0f, 3.0f, 3.0f}, {3.0f, 3.0f, 3.0f}, 1.0f, Light::Falloff::none);
    params.normal_channel = 0;
    params.position_channel = 3;
    params.eye = {0, 0, 1.44f};
    params.model = model;
    params.material.base_color = {0.8f, 0.6f, 0.4f, 1.0f};
    params.material.roughness = 0.5f;
    params.lights = &light;
    params.light_count = 1;
    params.transfer = gfxcore::Transfer::gamma22;
  }
  ShadedW2(const ShadedW2&) = delete;
  ShadedW2& operator=(const ShadedW2&) = delete;

  // The attributes into c (c.shade is the caller's: set for a one-pass draw).
  void attach(gfxcore::DrawCall& c) const {
    c.attributes = attributes.data();
    c.attribute_count = c.attribute_stride = 6;
  }
};

// 64-bit FNV-1a of `bytes` bytes, continuing from h (start: kFnvBasis): the output hashes
// that profile_raster and ab_draws print.
inline constexpr std::uint64_t kFnvBasis = 1469598103934665603ull;
inline std::uint64_t fnv1a(std::uint64_t h, const void* p, std::size_t bytes) {
  const auto* b = static_cast<const unsigned char*>(p);
  for (std::size_t i = 0; i < bytes; ++i) h = (h ^ b[i]) * 1099511628211ull;
  return h;
}

// Clip coordinates (w = 1) of a screen position in pixels.
inline gfxcore::ClipPoint screen(double x, double y, double z_ndc) {
  return {float(2 * x / kWidth - 1), float(1 - 2 * y / kHeight), float(z_ndc), 1.0f};
}

// W1: 1M small triangles, area 10-20 px, random winding, cull none, depth test on.
inline Workload w1_small(std::size_t count = 1000000) {
  Workload w{"W1_small"};
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  for (std::size_t i = 0; i < count; ++i) {
    const double cx = u(rng) * kWidth, cy = u(rng) * kHeight, z = 2 * u(rng) - 1;
    const double area = 10 + 10 * u(rng), a0 = u(rng) * 2 * M_PI;
    // An equilateral-ish triangle of the wanted area, randomly rotated and mirrored.
    const double r = std::sqrt(area * 4 / (3 * std::sqrt(3.0)));
    const int dir = u(rng) < 0.5 ? 1 : -1;
    const auto n = static_cast<std::uint32_t>(w.positions.size());
    for (int k = 0; k < 3; ++k) {
      const double a = a0 + dir * k * 2 * M_PI / 3;
      w.positions.push_back(screen(cx + r * std::cos(a), cy + r * std::sin(a), z + 0.01 * (u(rng) - 0.5)));
    }
    w.triangles.push_back({{n, n + 1, n + 2}});
  }
  return w;
}

// The icosphere of tests/cpp/icosphere.h (20 * 4^level triangles on the unit sphere,
// counter-clockwise outside) as homogeneous positions.
inline void icosphere(int level, std::vector<gfxcore::ClipPoint>& v, std::vector<gfxcore::Triangle>& f) {
  const gfxcore::testing::IndexedMesh m = gfxcore::testing::make_icosphere(level);
  v.clear();
  for (const auto& p : m.vertices) v.push_back({p.x, p.y, p.z, 1.0f});
  f.clear();
  for (const auto& t : m.triangles) f.push_back({{t[0], t[1], t[2]}});
}

// W2: the 1,310,720-triangle icosphere (level 8), eye (0, 0, 1.44), fovy 60, near 0.1,
// far 100, back-face culling, depth test.
inline Workload w2_sphere() {
  Workload w{"W2_sphere"};
  icosphere(8, w.positions, w.triangles);
  w.mvp = gfxcore::perspective(60, double(kWidth) / kHeight, 0.1, 100) *
          gfxcore::look_at({0, 0, 1.44}, {0, 0, 0}, {0, 1, 0});
  w.cull = gfxcore::CullMode::back;
  return w;
}

// W3: 10k large triangles (~5% of the screen each), tilted depths, depth only.
inline Workload w3_large(std::size_t count = 10000) {
  Workload w{"W3_large"};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  const double area = 0.05 * kWidth * kHeight;
  const double r = std::sqrt(area * 4 / (3 * std::sqrt(3.0)));
  for (std::size_t i = 0; i < count; ++i) {
    const double cx = r + u(rng) * (kWidth - 2 * r), cy = r / 2 + u(rng) * (kHeight - r), a0 = u(rng) * 2 * M_PI;
    const auto n = static_cast<std::uint32_t>(w.positions.size());
    for (int k = 0; k < 3; ++k) {
      const double a = a0 + k * 2 * M_PI / 3;
      w.positions.push_back(screen(cx + r * std::cos(a), cy + r * std::sin(a), 1.8 * u(rng) - 0.9));
    }
    w.triangles.push_back({{n, n + 1, n + 2}});
  }
  return w;
}

// W4: 100k triangles in eye space under a perspective camera; a third cross the near
// plane, and half of those have a vertex behind the eye.
inline Workload w4_near(std::size_t count = 100000) {
  Workload w{"W4_near"};
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0, 1);
  const double n = 0.1;
  for (std::size_t i = 0; i < count; ++i) {
    const int kind = int(i % 6);  // 0..3 in front, 4 crosses near in front of the eye, 5 reaches behind it
    const double zc = kind < 4 ? -(0.5 + 5 * u(rng)) : -(n + 0.02 + 0.3 * u(rng));
    const double x = (2 * u(rng) - 1) * 0.5 * -zc, y = (2 * u(rng) - 1) * 0.3 * -zc, s = 0.02 * -zc + 0.01;
    const auto b = static_cast<std::uint32_t>(w.positions.size());
    for (int k = 0; k < 3; ++k) {
      double z = zc + s * (u(rng) - 0.5);
      if (k == 2 && kind == 4) z = -n * 0.5;         // in front of the eye, before the near plane
      if (k == 2 && kind == 5) z = 0.05 + 0.1 * u(rng);  // behind the eye
      w.positions.push_back({float(x + s * (u(rng) - 0.5) * 3), float(y + s * (u(rng) - 0.5) * 3), float(z), 1.0f});
    }
    w.triangles.push_back({{b, b + 1, b + 2}});
  }
  w.mvp = gfxcore::perspective(60, double(kWidth) / kHeight, n, 100);
  return w;
}

}  // namespace workloads

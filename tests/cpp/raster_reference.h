// An independent reference rasterizer for the tests: per pixel, per triangle, plain int64
// edge functions, no tiles, blocks, SIMD or threads. It implements the rules written in
// gfxcore/raster.h (snapping, top-left rule, culling, depth plane and its float
// evaluation order) for triangles that need no clipping, and nothing else.
#pragma once

#include <gfxcore/raster.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace reference {

struct Image {
  int w, h;
  std::vector<float> depth;
  std::vector<std::int32_t> tri, draw;
  std::uint64_t fragments = 0;
  Image(int w_, int h_, float clear) : w(w_), h(h_), depth(std::size_t(w_) * h_, clear), tri(depth.size(), -1), draw(depth.size(), -1) {}
};

struct Hom {
  float X, Y, D, W;
};

// Clip coordinates to homogeneous screen coordinates, as the library's vertex stage does
// for an identity mvp: rows (hw, 0, 0, hw), (0, -hh, 0, hh), (0, 0, .5, .5), (0, 0, 0, 1),
// each evaluated as m0 x + (m1 y + (m2 z + m3 w)).
inline Hom to_screen(const gfxcore::ClipPoint& p, int w, int h) {
  const float hw = 0.5f * float(w), hh = 0.5f * float(h);
  const float r[4][4] = {{hw, 0, 0, hw}, {0, -hh, 0, hh}, {0, 0, 0.5f, 0.5f}, {0, 0, 0, 1}};
  float o[4];
  for (int i = 0; i < 4; ++i) o[i] = r[i][0] * p.x + (r[i][1] * p.y + (r[i][2] * p.z + r[i][3] * p.w));
  return {o[0], o[1], o[2], o[3]};
}

inline std::int32_t snap(float v) { return static_cast<std::int32_t>(std::nearbyint(v * 256.0f)); }

// Whether the triangle needs no clipping (all vertices in front, inside the guard band).
inline bool unclipped(const Hom v[3]) {
  const float g = float(gfxcore::kGuardBandPixels);
  for (int i = 0; i < 3; ++i) {
    if (!(v[i].D >= 0 && v[i].D <= v[i].W && v[i].W > 0)) return false;
    if (!(v[i].X >= -g * v[i].W && v[i].X <= g * v[i].W && v[i].Y >= -g * v[i].W && v[i].Y <= g * v[i].W)) return false;
  }
  return true;
}

// Draws triangles that need no clipping (others are skipped: the caller only passes those).
inline void draw(Image& img, const std::vector<gfxcore::ClipPoint>& pts, const std::vector<gfxcore::Triangle>& tris,
                 gfxcore::CullMode cull, gfxcore::DepthTest test, std::int32_t draw_id) {
  for (std::size_t t = 0; t < tris.size(); ++t) {
    Hom v[3];
    for (int i = 0; i < 3; ++i) v[i] = to_screen(pts[tris[t].v[i]], img.w, img.h);
    if (!unclipped(v)) continue;
    std::int64_t x[3], y[3];
    for (int i = 0; i < 3; ++i) {
      x[i] = snap(v[i].X / v[i].W);
      y[i] = snap(v[i].Y / v[i].W);
    }
    const std::int64_t area = (x[1] - x[0]) * (y[2] - y[0]) - (y[1] - y[0]) * (x[2] - x[0]);
    if (area == 0) continue;
    const bool front = area < 0;  // counter-clockwise in NDC
    if ((cull == gfxcore::CullMode::back && !front) || (cull == gfxcore::CullMode::front && front)) continue;
    const int s = area > 0 ? 1 : -1;  // orientation: interior has s * E > 0
    // Depth plane from the adjugate of [X; Y; W], in double.
    double a[3], b[3], c[3];
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3, k = (i + 2) % 3;
      a[i] = double(v[j].Y) * v[k].W - double(v[k].Y) * v[j].W;
      b[i] = double(v[k].X) * v[j].W - double(v[j].X) * v[k].W;
      c[i] = double(v[j].X) * v[k].Y - double(v[k].X) * v[j].Y;
    }
    const double det = v[0].W * c[0] + v[1].W * c[1] + v[2].W * c[2];
    if (det == 0) continue;
    const double zx = (a[0] * v[0].D + a[1] * v[1].D + a[2] * v[2].D) / det;
    const double zy = (b[0] * v[0].D + b[1] * v[1].D + b[2] * v[2].D) / det;
    const double zc = (c[0] * v[0].D + c[1] * v[1].D + c[2] * v[2].D) / det;
    // First covered pixel: the smallest pixel whose center is inside the bounding box.
    auto first = [](std::int64_t lo) { return std::int64_t(std::ceil((double(lo) - 128.0) / 256.0)); };
    const std::int64_t min_x = std::max<std::int64_t>(0, first(std::min({x[0], x[1], x[2]})));
    const std::int64_t min_y = std::max<std::int64_t>(0, first(std::min({y[0], y[1], y[2]})));
    const float z0 = float(zx * (min_x + 0.5) + zy * (min_y + 0.5) + zc), fzx = float(zx), fzy = float(zy);
    for (int py = 0; py < img.h; ++py)
      for (int px = 0; px < img.w; ++px) {
        const std::int64_t cx = std::int64_t(px) * 256 + 128, cy = std::int64_t(py) * 256 + 128;
        bool inside = true;
        for (int e = 0; e < 3 && inside; ++e) {
          // Edge from vertex e to e + 1 in the orientation where the interior is positive.
          int i0 = e, i1 = (e + 1) % 3;
          if (s < 0) std::swap(i0, i1);
          const std::int64_t dx = x[i1] - x[i0], dy = y[i1] - y[i0];
          const std::int64_t E = dx * (cy - y[i0]) - dy * (cx - x[i0]);
          const bool top_left = dy < 0 || (dy == 0 && dx > 0);
          inside = E > 0 || (E == 0 && top_left);
        }
        if (!inside) continue;
        float z = (z0 + fzy * float(py - min_y)) + fzx * float(px - min_x);
        z = std::fmin(std::fmax(z, 0.0f), 1.0f);
        const std::size_t p = std::size_t(py) * img.w + px;
        const bool pass = test == gfxcore::DepthTest::off || (test == gfxcore::DepthTest::less && z < img.depth[p]) ||
                          (test == gfxcore::DepthTest::greater && z > img.depth[p]);
        if (!pass) continue;
        img.depth[p] = z;
        img.tri[p] = std::int32_t(t);
        img.draw[p] = draw_id;
        ++img.fragments;
      }
  }
}

}  // namespace reference

// Coverage, depth test and visibility-buffer writes for one tile, written once over the
// lane width W (1 or 8). Included only by tile_<isa>.cpp.
//
// The tile is walked in 8 x 8 blocks. Per block and edge, the int64 value of Q at the
// block corner and the edge's steps give the block's Q range: an edge whose Q is < 0 on
// the whole block rejects it; one whose Q is >= 0 on the whole block is dropped from the
// per-pixel test; the rest (edges crossing the block) are evaluated per pixel in exact
// 32-bit lanes (see setup.h for the bound). A block row is one 8-lane step (W = 8) or
// eight scalar steps (W = 1); both compute the same integers and the same float depths.
#pragma once

#include "raster/tile.h"
#include "simd/vfloat.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace gfxcore::GFXCORE_ISA {

template <int W>
struct TileKernel {
  using vf = simd::vfloat<W>;
  using vi = simd::vint<W>;
  using vm = simd::vmask<W>;

  const raster::TileJob& job;
  std::uint64_t fragments = 0;

  // Processes the pixels [x, x + W) of row y: `q` holds the row's Q for each crossing
  // edge at pixel x (n of them), `zrow` the row's depth term.
  // `full`: all W lanes are inside the framebuffer (plain loads and stores suffice).
  // Row terms (c + cy * fy) of the triangle's planes, for one row.
  struct RowTerms {
    float z, e1, e2, s;
  };

  // Returns whether any fragment was written.
  bool span(const raster::RasterTriangle& t, int x, int y, int n, const std::int32_t* q,
            const vi* lane_q, const RowTerms& row, vm inside_fb, bool full) {
    vm cover = inside_fb;
    if (n > 0) {
      vi acc = vi::broadcast(q[0]) + lane_q[0];
      for (int e = 1; e < n; ++e) acc = acc | (vi::broadcast(q[e]) + lane_q[e]);
      cover = cover & simd::nonnegative(acc);
    }
    if (!simd::any(cover)) return false;
    const std::size_t at = std::size_t(y) * job.stride + std::size_t(x);
    float* depth = job.depth + at;
    const vf fx = vf::broadcast(float(x - t.min_x)) + vf::lanes();
    vf z = simd::madd(vf::broadcast(t.z.cx), fx, vf::broadcast(row.z));
    z = simd::min(simd::max(z, vf::broadcast(0.0f)), vf::broadcast(1.0f));
    std::int32_t* tri = job.triangle_id + at;
    std::int32_t* drw = job.draw_id + at;
    const vf old = full ? vf::load(depth) : simd::load(depth, inside_fb);
    vm pass = cover;
    if (job.test == DepthTest::less) pass = pass & (z < old);
    else if (job.test == DepthTest::greater) pass = pass & (z > old);
    if (!simd::any(pass)) return false;
    if (full) {
      simd::store(depth, simd::select(pass, z, old));
      simd::store(tri, simd::select(pass, vi::broadcast(t.triangle_id), vi::load(tri)));
      simd::store(drw, simd::select(pass, vi::broadcast(job.draw), vi::load(drw)));
    } else {
      simd::store(depth, z, pass);
      simd::store(tri, vi::broadcast(t.triangle_id), pass);
      simd::store(drw, vi::broadcast(job.draw), pass);
    }
    // Perspective-correct barycentrics of the fragments that passed.
    const vf sv = simd::madd(vf::broadcast(t.s.cx), fx, vf::broadcast(row.s));
    const vf inv = vf::broadcast(1.0f) / sv;
    const vf b1 = simd::madd(vf::broadcast(t.e1.cx), fx, vf::broadcast(row.e1)) * inv;
    const vf b2 = simd::madd(vf::broadcast(t.e2.cx), fx, vf::broadcast(row.e2)) * inv;
    simd::store_pairs(job.barycentrics + 2 * at, b1, b2, pass, full);
    fragments += static_cast<std::uint64_t>(simd::count(pass));
    return true;
  }

  // Whether the triangle may pass the depth test somewhere in the block at (bx, by).
  bool may_pass(const raster::RasterTriangle& t, int bx, int by, std::size_t block) const {
    if (job.test == DepthTest::off) return true;
    constexpr double B1 = raster::kBlockSize - 1;
    const double fx = bx - t.min_x, fy = by - t.min_y;
    const double z = double(t.z.c) + double(t.z.cy) * fy + double(t.z.cx) * fx;
    const double sx = double(t.z.cx) * B1, sy = double(t.z.cy) * B1;
    // Per-pixel depths are three float operations on terms no larger than these.
    const double margin = 1e-6 * (std::abs(double(t.z.c)) + std::abs(double(t.z.cy)) * (std::abs(fy) + B1) +
                                  std::abs(double(t.z.cx)) * (std::abs(fx) + B1)) + 1e-30;
    if (job.test == DepthTest::less) {
      const double lo = z + std::min(sx, 0.0) + std::min(sy, 0.0) - margin;
      return lo < double(job.block_max[block]);
    }
    const double hi = z + std::max(sx, 0.0) + std::max(sy, 0.0) + margin;
    return hi > double(job.block_min[block]);
  }

  // Recomputes the depth bounds of a block after writes.
  void update_bounds(int bx, int by, std::size_t block) {
    const int y_end = std::min(by + raster::kBlockSize, job.y1);
    vf lo = vf::broadcast(1.0f), hi = vf::broadcast(0.0f);
    float slo = 1.0f, shi = 0.0f;
    for (int y = by; y < y_end; ++y) {
      const float* row = job.depth + std::size_t(y) * job.stride;
      for (int x = bx; x < bx + raster::kBlockSize; x += W) {
        if (x + W <= job.x1) {
          const vf d = vf::load(row + x);
          lo = simd::min(lo, d);
          hi = simd::max(hi, d);
        } else {
          for (int i = x; i < job.x1; ++i) {
            slo = std::min(slo, row[i]);
            shi = std::max(shi, row[i]);
          }
        }
      }
    }
    job.block_min[block] = std::min(slo, simd::reduce_min(lo));
    job.block_max[block] = std::max(shi, simd::reduce_max(hi));
  }

  // The block at (bx, by), restricted to rows [y0, y1) (the triangle's rows in the tile).
  void block(const raster::RasterTriangle& t, int bx, int by, int y0, int y1, const vi lane_q_all[3]) {
    constexpr int B = raster::kBlockSize;
    const std::size_t block_index = std::size_t(by / B) * job.block_stride + std::size_t(bx / B);
    // The crossing edges: their Q at pixel (bx, by), their steps and lane offsets.
    std::int32_t q[3], step_x[3], step_y[3];
    vi lane_q[3];
    int n = 0;
    for (int e = 0; e < 3; ++e) {
      const std::int64_t qb = t.q0[e] + std::int64_t(t.qx[e]) * (bx - t.min_x) + std::int64_t(t.qy[e]) * (by - t.min_y);
      const std::int64_t sx = std::int64_t(t.qx[e]) * (B - 1), sy = std::int64_t(t.qy[e]) * (B - 1);
      const std::int64_t lo = qb + std::min<std::int64_t>(sx, 0) + std::min<std::int64_t>(sy, 0);
      const std::int64_t hi = qb + std::max<std::int64_t>(sx, 0) + std::max<std::int64_t>(sy, 0);
      if (hi < 0) return;     // the edge excludes the whole block
      if (lo >= 0) continue;  // the edge includes the whole block
      q[n] = static_cast<std::int32_t>(qb);  // |qb| <= hi - lo < 2^27
      step_x[n] = t.qx[e];
      step_y[n] = t.qy[e];
      lane_q[n] = lane_q_all[e];
      ++n;
    }
    if (!may_pass(t, bx, by, block_index)) return;
    const int y_begin = std::max(by, y0), y_end = std::min(by + B, y1);
    bool wrote = false;
    for (int i = 0; i < n; ++i) q[i] += step_y[i] * (y_begin - by);
    for (int y = y_begin; y < y_end; ++y) {
      const float fy = float(y - t.min_y);
      const RowTerms row{t.z.cy * fy + t.z.c, t.e1.cy * fy + t.e1.c, t.e2.cy * fy + t.e2.c, t.s.cy * fy + t.s.c};
      for (int x = bx; x < bx + B; x += W) {
        std::int32_t qs[3];
        for (int i = 0; i < n; ++i) qs[i] = q[i] + step_x[i] * (x - bx);
        wrote |= span(t, x, y, n, qs, lane_q, row, simd::lanes_below<W>(x, job.x1), x + W <= job.x1);
      }
      for (int i = 0; i < n; ++i) q[i] += step_y[i];
    }
    if (wrote) update_bounds(bx, by, block_index);
  }

  void triangle(const raster::RasterTriangle& t) {
    constexpr int B = raster::kBlockSize;
    const int x0 = std::max(t.min_x, job.x0), x1 = std::min(t.max_x + 1, job.x1);
    const int y0 = std::max(t.min_y, job.y0), y1 = std::min(t.max_y + 1, job.y1);
    if (x0 >= x1 || y0 >= y1) return;
    vi lane_q_all[3];
    for (int e = 0; e < 3; ++e) lane_q_all[e] = vi::lanes() * vi::broadcast(t.qx[e]);
    // Blocks are aligned to the tile (tile origins are multiples of the block size).
    const int bx0 = job.x0 + (x0 - job.x0) / B * B, by0 = job.y0 + (y0 - job.y0) / B * B;
    for (int by = by0; by < y1; by += B)
      for (int bx = bx0; bx < x1; bx += B) block(t, bx, by, y0, y1, lane_q_all);
  }
};

// Draws `count` triangles, in order, into the tile of `job`; returns the fragments written.
template <int W>
std::uint64_t raster_tile(const raster::TileJob& job, const raster::RasterTriangle* tris, std::size_t count) {
  TileKernel<W> k{job};
  for (std::size_t i = 0; i < count; ++i) k.triangle(tris[i]);
  return k.fragments;
}

}  // namespace gfxcore::GFXCORE_ISA

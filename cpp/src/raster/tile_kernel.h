// Coverage, depth test and visibility-buffer writes for one tile, written once over the
// lane width W (1 or 8). Included only by tile_<isa>.cpp.
//
// The tile is walked in 8 x 8 blocks, a row of blocks at a time: first the blocks whose
// stored depth bounds the triangle cannot pass are masked out (depth_bits), then those
// outside the edges' range. Per remaining block and edge, the int64 value of Q at the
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

template <int W, DepthTest kTest>
struct TileKernel {
  using vf = simd::vfloat<W>;
  using vi = simd::vint<W>;
  using vm = simd::vmask<W>;

  // A copy, not a reference: the kernel's stores through the buffer pointers cannot
  // change it, so its fields stay in registers instead of being reloaded per span.
  const raster::TileJob job;
  std::uint64_t fragments = 0;

  // One W-lane span of a row, from column x: the lanes inside the triangle's columns in
  // the tile, whether all W lanes are inside the tile (plain loads and stores suffice,
  // and touch no other tile), and the products cx * fx of the planes with the lanes'
  // offsets from the triangle's first column. Those are the same in every row: each plane
  // is evaluated as (c + cy * fy) + cx * fx, every product and sum rounded once.
  struct Span {
    vm lanes;
    bool full;
    vf zx, e1x, e2x, sx;
  };

  Span make_span(const raster::RasterTriangle& t, int x, int x_end) const {
    const vf fx = vf::broadcast(float(x - t.min_x)) + vf::lanes();
    return {simd::lanes_below<W>(x, x_end), x + W <= job.x1, vf::broadcast(t.z.cx) * fx, vf::broadcast(t.e1.cx) * fx,
            vf::broadcast(t.e2.cx) * fx, vf::broadcast(t.s.cx) * fx};
  }

  // Depths one triangle wrote in a block (or a small triangle's rectangle): their least
  // and greatest, and how many.
  struct Written {
    vf lo = vf::broadcast(1.0f), hi = vf::broadcast(0.0f);
    int count = 0;
  };

  // The depth test and the writes for the lanes `cover` of span p at pixel index `at`, in
  // the row fy pixels below the triangle's first; the written depths' range too when
  // kBounds (the small-triangle path may mark its blocks dirty instead).
  template <bool kBounds>
  void write_span(const raster::RasterTriangle& t, const Span& p, vm cover, std::size_t at, float fy, Written& w) {
    const vf one = vf::broadcast(1.0f), zero = vf::broadcast(0.0f);
    float* depth = job.pixels.depth + at;
    vf z = p.zx + vf::broadcast(t.z.cy * fy + t.z.c);
    z = simd::min(simd::max(z, zero), one);
    const bool full = p.full;
    const vf old = full ? vf::load(depth) : simd::load(depth, p.lanes);
    vm pass = cover;
    if constexpr (kTest == DepthTest::less) pass = pass & (z < old);
    else if constexpr (kTest == DepthTest::greater) pass = pass & (z > old);
    if (!simd::any(pass)) return;
    std::int32_t* tri = job.pixels.triangle_id + at;
    std::int32_t* drw = job.pixels.draw_id + at;
    float* bary = job.pixels.barycentrics + 2 * at;
    const vi tri_id = vi::broadcast(t.triangle_id), draw_id = vi::broadcast(job.draw);
    if (full) {
      simd::store(depth, simd::select(pass, z, old));
      simd::store(tri, simd::select(pass, tri_id, vi::load(tri)));
      simd::store(drw, simd::select(pass, draw_id, vi::load(drw)));
    } else {
      simd::store(depth, z, pass);
      simd::store(tri, tri_id, pass);
      simd::store(drw, draw_id, pass);
    }
    // Perspective-correct barycentrics of the fragments that passed.
    const vf inv = one / (p.sx + vf::broadcast(t.s.cy * fy + t.s.c));
    const vf b1 = (p.e1x + vf::broadcast(t.e1.cy * fy + t.e1.c)) * inv;
    const vf b2 = (p.e2x + vf::broadcast(t.e2.cy * fy + t.e2.c)) * inv;
    simd::store_pairs(bary, b1, b2, pass, full);
    w.count += simd::count(pass);
    if constexpr (kBounds) {
      w.lo = simd::min(w.lo, simd::select(pass, z, one));
      w.hi = simd::max(w.hi, simd::select(pass, z, zero));
    }
  }

  // Whether the triangle may pass the depth test somewhere in the w x h pixels from
  // (x, y), whose stored depths lie in [stored_min, stored_max].
  bool may_pass(const raster::RasterTriangle& t, int x, int y, int w, int h, float stored_min,
                float stored_max) const {
    if constexpr (kTest == DepthTest::off) return true;
    const double fx = x - t.min_x, fy = y - t.min_y, ex = w - 1, ey = h - 1;
    const double z = double(t.z.c) + double(t.z.cy) * fy + double(t.z.cx) * fx;
    const double sx = double(t.z.cx) * ex, sy = double(t.z.cy) * ey;
    // Per-pixel depths are three float operations on terms no larger than these.
    const double margin = 1e-6 * (std::abs(double(t.z.c)) + std::abs(double(t.z.cy)) * (std::abs(fy) + ey) +
                                  std::abs(double(t.z.cx)) * (std::abs(fx) + ex)) + 1e-30;
    if constexpr (kTest == DepthTest::less) return z + std::min(sx, 0.0) + std::min(sy, 0.0) - margin < double(stored_max);
    return z + std::max(sx, 0.0) + std::max(sy, 0.0) + margin > double(stored_min);
  }

  // may_pass for a row of blocks at once. Per row, `row` (double) is the plane at the
  // row's first block plus `offset`, a bound on the depths in that block (the least less
  // any error for DepthTest::less, the greatest plus any error for greater); each block
  // further adds dx. In float lanes, bound_k = float(row) + k * float(dx) errs by at most
  // 2^-24 (|row| + 2 |k dx| + |bound_k|) <= 10 * 2^-24 M, where M is may_pass's margin
  // term over the walk's rectangle (|c| + |cy| (|fy| + 7) + |cx| (|fx| + 7), no smaller
  // than any block's; |row| <= 2 M, |k dx| <= 2 M); with the per-pixel float evaluation's
  // 3 * 2^-24 M that is below 8e-7 M, inside the 2e-6 M margin. (The double sums carried
  // from row to row add a few units of 2^-53.) Rows whose terms approach the float range
  // (|row| or 16 |dx| >= 2^100) are not culled.
  struct DepthWalk {
    double row, dx, dy;
  };

  DepthWalk depth_walk(const raster::RasterTriangle& t, int bx0, int by0, int nbx, int y1) const {
    constexpr int B = raster::kBlockSize;
    const double fx0 = bx0 - t.min_x, fy0 = by0 - t.min_y;
    const double fx1 = fx0 + (nbx - 1) * B, fy1 = fy0 + ((y1 - 1 - by0) / B) * B;
    const double cx = t.z.cx, cy = t.z.cy, e = B - 1;
    const double margin = 2e-6 * (std::abs(double(t.z.c)) + std::abs(cy) * (std::max(std::abs(fy0), std::abs(fy1)) + e) +
                                  std::abs(cx) * (std::max(std::abs(fx0), std::abs(fx1)) + e)) + 1e-30;
    const double offset = kTest == DepthTest::less ? std::min(cx * e, 0.0) + std::min(cy * e, 0.0) - margin
                                                      : std::max(cx * e, 0.0) + std::max(cy * e, 0.0) + margin;
    return {double(t.z.c) + cy * fy0 + cx * fx0 + offset, cx * B, cy * B};
  }

  // Bit k set for the blocks k in [0, nbx) of a row (nbx <= 32, blocks from row_block on)
  // that the triangle's depths may pass.
  unsigned depth_bits(const DepthWalk& dw, std::size_t row_block, int nbx) const {
    const unsigned all = nbx >= 32 ? ~0u : (1u << nbx) - 1;
    if (kTest == DepthTest::off || !(std::abs(dw.row) < 0x1p100 && std::abs(dw.dx) < 0x1p96)) return all;
    constexpr bool less = kTest == DepthTest::less;
    const float* stored = (less ? job.block_max : job.block_min) + row_block;
    const vf row = vf::broadcast(float(dw.row)), dx = vf::broadcast(float(dw.dx));
    unsigned bits = 0;
    for (int k = 0; k < nbx; k += W) {
      const vm valid = simd::lanes_below<W>(k, nbx);
      const vf bound = row + (vf::broadcast(float(k)) + vf::lanes()) * dx;
      const vf s = simd::load(stored + k, valid);
      bits |= simd::bits(valid & (less ? bound < s : bound > s)) << k;
    }
    return bits;
  }

  // The tile's depth bounds: the extremes of its blocks' bounds, recomputed when a
  // triangle has written since they were last computed.
  float tile_min = 0.0f, tile_max = 1.0f;
  bool tile_bounds_stale = true;

  // (W blocks of a row at a time: with 128 px tiles, 256 blocks one by one took a tenth
  // of W4's block walk.)
  void refresh_tile_bounds() {
    constexpr int B = raster::kBlockSize;
    const int bx0 = job.x0 / B, nbx = (job.x1 - 1) / B - bx0 + 1;
    vf lo = vf::broadcast(1.0f), hi = vf::broadcast(0.0f);
    for (int by = job.y0 / B; by <= (job.y1 - 1) / B; ++by) {
      const std::size_t row = std::size_t(by) * job.block_stride + std::size_t(bx0);
      for (int k = 0; k < nbx; k += W) {
        const vm valid = simd::lanes_below<W>(k, nbx);
        lo = simd::min(lo, simd::select(valid, simd::load(job.block_min + row + k, valid), lo));
        hi = simd::max(hi, simd::select(valid, simd::load(job.block_max + row + k, valid), hi));
      }
    }
    tile_min = simd::reduce_min(lo);
    tile_max = simd::reduce_max(hi);
    tile_bounds_stale = false;
  }

  // Updates a block's depth bounds after a triangle wrote `written` to it. Widening
  // the bounds by the written depths always keeps them valid bounds; when the triangle
  // wrote every pixel of the block, the written depths are the block's depths, and the
  // bounds become exact (which is what lets later triangles behind it be rejected).
  void update_bounds(int bx, int by, std::size_t block, const Written& written) {
    const int w = std::min(raster::kBlockSize, job.x1 - bx), h = std::min(raster::kBlockSize, job.y1 - by);
    const float lo = simd::reduce_min(written.lo), hi = simd::reduce_max(written.hi);
    if (written.count == w * h) {
      job.block_min[block] = lo;
      job.block_max[block] = hi;
    } else if (written.count >= kRecomputeAfter) {
      recompute_bounds(bx, by, w, h, block);
    } else {
      job.block_min[block] = std::min(job.block_min[block], lo);
      job.block_max[block] = std::max(job.block_max[block], hi);
    }
  }

  // Recomputes the bounds of the tile's dirty blocks and marks them clean (kept out of
  // line: it runs at most once per call).
  [[gnu::noinline]] void clean_tile() {
    constexpr int B = raster::kBlockSize;
    for (int by = job.y0; by < job.y1; by += B) {
      const std::size_t row = std::size_t(by / B) * job.block_stride;
      for (int bx = job.x0; bx < job.x1; bx += B) {
        std::uint8_t& dirty = job.block_dirty[row + std::size_t(bx / B)];
        if (!dirty) continue;
        recompute_bounds(bx, by, std::min(B, job.x1 - bx), std::min(B, job.y1 - by), row + std::size_t(bx / B));
        dirty = 0;
      }
    }
    *job.tile_dirty = 0;
  }

  // After this many writes to a block, re-reading its 64 depths for exact bounds pays
  // off (big triangles: W3); after fewer (small triangles: W1), widening is cheaper.
  static constexpr int kRecomputeAfter = 16;

  void recompute_bounds(int bx, int by, int w, int h, std::size_t block) {
    vf lo = vf::broadcast(1.0f), hi = vf::broadcast(0.0f);
    float slo = 1.0f, shi = 0.0f;
    for (int y = by; y < by + h; ++y) {
      const float* row = job.pixels.depth + job.pixels.index(bx, y);  // from column bx
      for (int x = 0; x < raster::kBlockSize; x += W) {
        if (x + W <= w) {
          const vf d = vf::load(row + x);
          lo = simd::min(lo, d);
          hi = simd::max(hi, d);
        } else {
          for (int i = x; i < w; ++i) {
            slo = std::min(slo, row[i]);
            shi = std::max(shi, row[i]);
          }
        }
      }
    }
    job.block_min[block] = std::min(slo, simd::reduce_min(lo));
    job.block_max[block] = std::max(shi, simd::reduce_max(hi));
  }

  // Per-triangle constants of the block walk, for one edge: Q at a block's first pixel
  // plus `lo` / `hi` is the least / greatest Q over the block.
  struct EdgeWalk {
    std::int64_t lo, hi;
  };

  // The block at (bx, by), restricted to rows [y0, y1) (the triangle's rows in the tile),
  // which the depth bounds did not reject; qb[e] is each edge's Q at pixel (bx, by).
  // Edges that include the whole block are dropped (their lanes hold 0, which every test
  // passes); the crossing ones are one vector per W-lane span (B / W spans per block
  // row), stepped by qy from row to row.
  void block(const raster::RasterTriangle& t, int bx, int by, int y0, int y1, const std::int64_t qb[3],
             const EdgeWalk walk[3], const vi lane_q_all[3], std::size_t block_index) {
    constexpr int B = raster::kBlockSize, K = B / W;
    const int y_begin = std::max(by, y0), y_end = std::min(by + B, y1);
    vi q[K][3], step[3];
    for (int e = 0; e < 3; ++e) {
      if (qb[e] + walk[e].hi < 0) return;  // the edge excludes the whole block
      if (qb[e] + walk[e].lo >= 0) {  // the edge includes the whole block
        for (int k = 0; k < K; ++k) q[k][e] = vi::broadcast(0);
        step[e] = vi::broadcast(0);
        continue;
      }
      // |qb| <= hi - lo < 2^27, and so is every value in the block.
      const auto q_first = static_cast<std::int32_t>(qb[e] + std::int64_t(t.qy[e]) * (y_begin - by));
      for (int k = 0; k < K; ++k) q[k][e] = vi::broadcast(q_first + k * W * t.qx[e]) + lane_q_all[e];
      step[e] = vi::broadcast(t.qy[e]);
    }
    Span sp[K];
    for (int k = 0; k < K; ++k) sp[k] = make_span(t, bx + k * W, job.x1);
    Written w;
    std::size_t at = job.pixels.index(bx, y_begin);
    for (int y = y_begin; y < y_end; ++y, at += job.pixels.stride) {
      const float fy = float(y - t.min_y);
      for (int k = 0; k < K; ++k) {
        const vm cover = sp[k].lanes & simd::nonnegative(q[k][0] | q[k][1] | q[k][2]);
        for (int e = 0; e < 3; ++e) q[k][e] = q[k][e] + step[e];
        if (simd::any(cover)) write_span<true>(t, sp[k], cover, at + std::size_t(k) * W, fy, w);
      }
    }
    if (w.count == 0) return;
    fragments += static_cast<std::uint64_t>(w.count);
    update_bounds(bx, by, block_index, w);
  }

  // ceil(a / b) and floor(a / b) for b > 0.
  static std::int64_t ceil_div(std::int64_t a, std::int64_t b) { return a >= 0 ? (a + b - 1) / b : -((-a) / b); }
  static std::int64_t floor_div(std::int64_t a, std::int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

  // Small triangles: at most S W x kSmallRows pixels in this tile (S = 1 or 2 spans per
  // row), walked row by row from the first column (not block-aligned), all three edges
  // tested per pixel, no block walk. The edge values of a span are one vector per edge,
  // stepped by qy from row to row (the spans' plane products come from make_span, as in
  // the block walk). Hierarchical depth is not consulted; the bounds of the blocks the
  // triangle touched are widened by the depths it wrote (kBounds), or the blocks are
  // marked dirty (see bounds_read). Returns false (and does nothing) when an edge's
  // values could leave 32 bits, which sends the triangle to the block walk: over the
  // pixels walked (and the one row step after them) Q moves by at most
  // 2 W |qx| + (kSmallRows + 1) |qy| < 2^29 (|qx|, |qy| < 2^23, setup.h), so |Q| < 2^30
  // at (x0, y0) keeps every value below 2^31.
  static constexpr int kSmallRows = 16;
  template <int S, bool kBounds>
  bool small(const raster::RasterTriangle& t, int x0, int y0, int x1, int y1) {
    static_assert(W <= 8 && S <= 2);
    vi q[S][3], q_step[3];
    for (int e = 0; e < 3; ++e) {
      const std::int64_t qv = t.q0[e] + std::int64_t(t.qx[e]) * (x0 - t.min_x) + std::int64_t(t.qy[e]) * (y0 - t.min_y);
      if (std::uint64_t(qv + (std::int64_t(1) << 30)) >= (std::uint64_t(1) << 31)) return false;
      const vi lane_q = vi::lanes() * vi::broadcast(t.qx[e]);
      for (int k = 0; k < S; ++k)
        q[k][e] = vi::broadcast(static_cast<std::int32_t>(qv) + k * W * t.qx[e]) + lane_q;
      q_step[e] = vi::broadcast(t.qy[e]);
    }
    Span sp[S];
    for (int k = 0; k < S; ++k) sp[k] = make_span(t, x0 + k * W, x1);
    Written w;
    std::size_t at = job.pixels.index(x0, y0);
    for (int y = y0; y < y1; ++y, at += job.pixels.stride) {
      const float fy = float(y - t.min_y);
      for (int k = 0; k < S; ++k) {
        const vm cover = sp[k].lanes & simd::nonnegative(q[k][0] | q[k][1] | q[k][2]);
        for (int e = 0; e < 3; ++e) q[k][e] = q[k][e] + q_step[e];
        if (simd::any(cover)) write_span<kBounds>(t, sp[k], cover, at + std::size_t(k) * W, fy, w);
      }
    }
    if (w.count == 0) return true;
    fragments += static_cast<std::uint64_t>(w.count);
    // (Coordinates are non-negative: unsigned division is a shift.)
    constexpr unsigned B = raster::kBlockSize;
    const unsigned bx0 = unsigned(x0) / B, bx1 = unsigned(x1 - 1) / B;
    const unsigned by0 = unsigned(y0) / B, by1 = unsigned(y1 - 1) / B;
    if constexpr (!kBounds) {
      std::uint8_t* dirty = job.block_dirty + std::size_t(by0) * job.block_stride;
      for (unsigned by = by0; by <= by1; ++by, dirty += job.block_stride)
        for (unsigned bx = bx0; bx <= bx1; ++bx) dirty[bx] = 1;
      *job.tile_dirty = 1;
      return true;
    }
    const float zlo = simd::reduce_min(w.lo), zhi = simd::reduce_max(w.hi);
    float* lo = job.block_min + std::size_t(by0) * job.block_stride;
    float* hi = job.block_max + std::size_t(by0) * job.block_stride;
    for (unsigned by = by0; by <= by1; ++by, lo += job.block_stride, hi += job.block_stride)
      for (unsigned bx = bx0; bx <= bx1; ++bx) {
        lo[bx] = std::min(lo[bx], zlo);
        hi[bx] = std::max(hi[bx], zhi);
      }
    return true;
  }

  // Whether a block walk has read the tile's bounds in this call: from then on small
  // triangles keep the bounds of the blocks they write (widened by their depths), since
  // they are likely to be read again; before, they only mark the blocks dirty, which costs
  // less where no walk follows (W2: 5% of a frame) and at most one recomputation per
  // block where one does (the first walk cleans the tile).
  bool bounds_read = false;

  void triangle(const raster::RasterTriangle& t) {
    const int x0 = std::max(t.min_x, job.x0), x1 = std::min(t.max_x + 1, job.x1);
    const int y0 = std::max(t.min_y, job.y0), y1 = std::min(t.max_y + 1, job.y1);
    if (x0 >= x1 || y0 >= y1) return;
    const std::uint64_t before = fragments;
    const bool narrow = x1 - x0 <= W;
    if (W > 1 && y1 - y0 <= kSmallRows && x1 - x0 <= 2 * W &&
        (bounds_read ? (narrow ? small<1, true>(t, x0, y0, x1, y1) : small<2, true>(t, x0, y0, x1, y1))
                     : (narrow ? small<1, false>(t, x0, y0, x1, y1) : small<2, false>(t, x0, y0, x1, y1)))) {
      tile_bounds_stale |= fragments != before;
      return;
    }
    walk(t, x0, y0, x1, y1);
  }

  // The block walk over the triangle's pixels [x0, x1) x [y0, y1) in this tile (kept out
  // of line, so that the small-triangle path does not pay for its frame).
  [[gnu::noinline]] void walk(const raster::RasterTriangle& t, int x0, int y0, int x1, int y1) {
    constexpr int B = raster::kBlockSize;
    const std::uint64_t before = fragments;
    // Hierarchical depth at the tile level: the whole rectangle at once.
    if (!bounds_read) {
      bounds_read = true;
      if (*job.tile_dirty) clean_tile();
    }
    if (tile_bounds_stale) refresh_tile_bounds();
    if (!may_pass(t, x0, y0, x1 - x0, y1 - y0, tile_min, tile_max)) return;
    vi lane_q_all[3];
    EdgeWalk walk[3];
    std::int64_t q_row[3], step_bx[3], step_by[3];
    // Blocks are aligned to the tile (tile origins are multiples of the block size).
    const int bx0 = job.x0 + (x0 - job.x0) / B * B, by0 = job.y0 + (y0 - job.y0) / B * B;
    const int nbx = (x1 - bx0 + B - 1) / B;
    static_assert(raster::kTileSize / B <= 32, "a row of a tile's blocks is one 32-bit mask");
    for (int e = 0; e < 3; ++e) {
      lane_q_all[e] = vi::lanes() * vi::broadcast(t.qx[e]);
      const std::int64_t sx = std::int64_t(t.qx[e]) * (B - 1), sy = std::int64_t(t.qy[e]) * (B - 1);
      walk[e] = {std::min<std::int64_t>(sx, 0) + std::min<std::int64_t>(sy, 0),
                 std::max<std::int64_t>(sx, 0) + std::max<std::int64_t>(sy, 0)};
      step_bx[e] = std::int64_t(t.qx[e]) * B;
      step_by[e] = std::int64_t(t.qy[e]) * B;
      q_row[e] = t.q0[e] + std::int64_t(t.qx[e]) * (bx0 - t.min_x) + std::int64_t(t.qy[e]) * (by0 - t.min_y);
    }
    DepthWalk dw = depth_walk(t, bx0, by0, nbx, y1);
    std::size_t row_block = std::size_t(by0 / B) * job.block_stride + std::size_t(bx0 / B);
    for (int by = by0; by < y1; by += B, row_block += job.block_stride, dw.row += dw.dy) {
      // Blocks k in [k0, k1] of this row are the only ones no edge rejects: solve
      // q_row + k step_bx + hi >= 0 for k, per edge.
      // (Divisions cost more than classifying a block or two: small rows skip this.)
      std::int64_t k0 = 0, k1 = nbx - 1;
      for (int e = 0; e < 3 && k0 <= k1 && nbx > 2; ++e) {
        const std::int64_t c = q_row[e] + walk[e].hi;
        if (step_bx[e] > 0) k0 = std::max(k0, ceil_div(-c, step_bx[e]));
        else if (step_bx[e] < 0) k1 = std::min(k1, floor_div(c, -step_bx[e]));
        else if (c < 0) k1 = -1;
      }
      // The depth bounds first: in deep scenes they reject most blocks, and cost less.
      unsigned bits = k0 > k1 ? 0u : depth_bits(dw, row_block, nbx) & (~0u >> (31 - k1)) & (~0u << k0);
      for (; bits != 0; bits &= bits - 1) {
        const int k = __builtin_ctz(bits);
        const std::int64_t qb[3] = {q_row[0] + k * step_bx[0], q_row[1] + k * step_bx[1], q_row[2] + k * step_bx[2]};
        block(t, bx0 + k * B, by, y0, y1, qb, walk, lane_q_all, row_block + std::size_t(k));
      }
      for (int e = 0; e < 3; ++e) q_row[e] += step_by[e];
    }
    tile_bounds_stale |= fragments != before;
  }
};

// Draws `count` triangles, in order, into the tile of `job`; returns the fragments written.
template <int W, DepthTest kTest>
std::uint64_t raster_tile(const raster::TileJob& job, const raster::RasterTriangle* tris, std::size_t count) {
  TileKernel<W, kTest> k{job};
  for (std::size_t i = 0; i < count; ++i) k.triangle(tris[i]);
  return k.fragments;
}

// The depth test is a template parameter of the kernel: its per-span branches go.
template <int W>
std::uint64_t raster_tile(const raster::TileJob& job, const raster::RasterTriangle* tris, std::size_t count) {
  if (job.test == DepthTest::less) return raster_tile<W, DepthTest::less>(job, tris, count);
  if (job.test == DepthTest::greater) return raster_tile<W, DepthTest::greater>(job, tris, count);
  return raster_tile<W, DepthTest::off>(job, tris, count);
}

}  // namespace gfxcore::GFXCORE_ISA

// The first and last passes of triangle setup, written once over the lane width W:
// cull_pieces (W = 1 or 8 triangles at a time, from the vertex stage's outcodes and
// snapped positions only; the survivors appended to the piece batch by compaction) and
// plane_batch (W = 1 or 4 pieces at a time, double lanes).
// Included only by setup_<isa>.cpp.
//
// Per lane: a triangle outside one clip plane (or holding the degenerate w = 0 point) is
// dropped; one with a vertex outside the guard band or near / far goes to the clipper;
// the rest are culled by the exact sign of their snapped area (cross_sign: exact for the
// guard band's |coordinate differences| < 2^24), oriented to positive area (vertices 1
// and 2 swapped) and bounded by the pixel centers they span in the viewport. Only the
// clipper's triangles (and the groups holding them) go through the scalar rest of setup
// (setup.cpp), which sees the same integers the per-triangle code used to compute.
#pragma once

#include "raster/setup.h"
#include "simd/vfloat.h"

#include <cstddef>
#include <cstdint>

namespace gfxcore::GFXCORE_ISA {

// Triangles [i, i + W) of a batch, classified. (Always inlined: out of line, its result
// is returned through memory, 16 vectors of it.)
template <int W>
struct CullLanes {
  simd::vint<W> vertex[3];                     // vertex indices, input order
  simd::vint<W> x[3], y[3];                    // oriented snapped vertices
  simd::vint<W> min_x, min_y, max_x, max_y;    // pixel-center range in the viewport
  simd::vint<W> code;                          // union of the vertices' outcodes
  simd::vmask<W> draw, clip;
  simd::vmask<W> bad;                          // an index out of range (SetupParams::vertices)
};

template <int W>
[[gnu::always_inline]] inline CullLanes<W> cull_lanes(const raster::VertexSnap* snaps, const Triangle* tris,
                                                      std::size_t i, const raster::SetupParams& p) {
  using vi = simd::vint<W>;
  using vm = simd::vmask<W>;
  using vf = simd::vfloat<W>;
  constexpr int kHalf = (1 << kSubpixelBits) / 2;
  CullLanes<W> c;
  vf f0, f1, f2;
  simd::load3(reinterpret_cast<const std::byte*>(tris + i), sizeof(Triangle), f0, f1, f2);
  // A VertexSnap is two int32 words (256 x + outcode, y).
  static_assert(sizeof(raster::VertexSnap) == 2 * sizeof(std::int32_t));
  const auto* words = reinterpret_cast<const std::int32_t*>(snaps);
  c.vertex[0] = simd::as_int(f0);
  c.vertex[1] = simd::as_int(f1);
  c.vertex[2] = simd::as_int(f2);
  c.bad = !vm::all();
  if (p.vertices > 0) {  // indices as int32: those >= 2^31 are negative
    const vi limit = vi::broadcast(p.vertices), minus_one = vi::broadcast(-1);
    vm ok = vm::all();
    for (int k = 0; k < 3; ++k) ok = ok & (c.vertex[k] > minus_one) & (limit > c.vertex[k]);
    c.bad = !ok;
    for (int k = 0; k < 3; ++k) c.vertex[k] = simd::select(ok, c.vertex[k], vi::broadcast(0));
  }
  vi x[3], y[3], code[3];
  for (int k = 0; k < 3; ++k) {
    vi x_code;
    simd::gather_pairs(words, c.vertex[k], x_code, y[k]);
    x[k] = simd::shift_right<8>(x_code);
    code[k] = x_code & vi::broadcast(255);
  }
  const vi zero = vi::broadcast(0);
  const vi all = code[0] & code[1] & code[2] & vi::broadcast(~std::int32_t(raster::kBehindEye));
  const vi any = code[0] | code[1] | code[2];
  const vm dropped = (!simd::is_zero(all)) | (any == vi::broadcast(std::int32_t(raster::kBehindEye)));
  c.clip = (!dropped) & (!simd::is_zero(any));
  // Area of the snapped triangle; counter-clockwise in NDC (y up) is negative on screen.
  vm positive, negative;
  simd::cross_sign(x[1] - x[0], y[2] - y[0], y[1] - y[0], x[2] - x[0], positive, negative);
  const vm kept = p.cull == CullMode::back ? negative : p.cull == CullMode::front ? positive : positive | negative;
  c.x[0] = x[0];
  c.y[0] = y[0];
  c.x[1] = simd::select(negative, x[2], x[1]);
  c.y[1] = simd::select(negative, y[2], y[1]);
  c.x[2] = simd::select(negative, x[1], x[2]);
  c.y[2] = simd::select(negative, y[1], y[2]);
  // First and last pixel centers (256 i + 128) inside the bounds, clamped to the viewport.
  const vi half = vi::broadcast(kHalf);
  c.min_x = simd::max(zero - simd::shift_right<kSubpixelBits>(half - simd::min(simd::min(x[0], x[1]), x[2])), zero);
  c.min_y = simd::max(zero - simd::shift_right<kSubpixelBits>(half - simd::min(simd::min(y[0], y[1]), y[2])), zero);
  c.max_x = simd::min(simd::shift_right<kSubpixelBits>(simd::max(simd::max(x[0], x[1]), x[2]) - half),
                      vi::broadcast(p.width - 1));
  c.max_y = simd::min(simd::shift_right<kSubpixelBits>(simd::max(simd::max(y[0], y[1]), y[2]) - half),
                      vi::broadcast(p.height - 1));
  c.draw = simd::is_zero(any) & kept & !(c.min_x > c.max_x) & !(c.min_y > c.max_y) & !c.bad;
  c.clip = c.clip & !c.bad;
  c.code = any;
  return c;
}

// Group [i, i + W) into the batch, for the caller to take triangle by triangle.
template <int W>
inline void store_lanes(const CullLanes<W>& c, std::size_t i, raster::CullBatch& out) {
  for (int k = 0; k < 3; ++k) {
    simd::store(out.x[k] + i, c.x[k]);
    simd::store(out.y[k] + i, c.y[k]);
  }
  simd::store(out.min_x + i, c.min_x);
  simd::store(out.min_y + i, c.min_y);
  simd::store(out.max_x + i, c.max_x);
  simd::store(out.max_y + i, c.max_y);
  simd::store(out.code + i, c.code);
  out.draw[i / 64] |= std::uint64_t(simd::bits(c.draw)) << (i % 64);
  out.clip[i / 64] |= std::uint64_t(simd::bits(c.clip)) << (i % 64);
}

// The group's drawn triangles (none for the clipper) appended to `b` as pieces, in order;
// lane l is triangle `id` + l. (b has room for W more.)
template <int W>
inline void append_pieces(const CullLanes<W>& c, std::int32_t id, raster::PieceBatch& b) {
  using vi = simd::vint<W>;
  const simd::Compress<W> pack(c.draw);
  const std::size_t at = b.count;
  pack.store(b.id + at, vi::broadcast(id) + vi::lanes());
  for (int k = 0; k < 3; ++k) {
    pack.store(reinterpret_cast<std::int32_t*>(b.vertex[k]) + at, c.vertex[k]);
    pack.store(b.x[k] + at, c.x[k]);
    pack.store(b.y[k] + at, c.y[k]);
  }
  pack.store(b.min_x + at, c.min_x);
  pack.store(b.min_y + at, c.min_y);
  pack.store(b.max_x + at, c.max_x);
  pack.store(b.max_y + at, c.max_y);
  b.count += std::size_t(pack.count());
}

// Triangles [begin, n) of `tris` (n <= kSetupBatch), W at a time, the tail one at a
// time: each group's drawn triangles become pieces of `pieces` (triangle t gets id
// id_base + t), until the end (returns n), a group for which `pieces` lacks room for W
// more (returns its start, group_end = the same: flush and call again), or a group holding
// a triangle for the clipper (returns its start; group_end is its end, and its lanes
// and bits are in `out`: the caller takes it triangle by triangle). out.draw and
// out.clip are cleared by the caller at the start of each batch.
template <int W>
inline std::size_t cull_pieces(const raster::VertexSnap* snaps, std::size_t vertex_count, const Triangle* tris,
                               std::size_t begin, std::size_t n, const raster::SetupParams& p,
                               std::int32_t id_base, raster::CullBatch& out, raster::PieceBatch& pieces,
                               std::size_t& group_end) {
  std::size_t i = begin;
  // The gathers take a vertex index as a signed 32-bit lane.
  if (W > 1 && vertex_count <= (std::size_t(1) << 31))
    for (; i + W <= n; i += W) {
      group_end = i;
      if (pieces.count + W > raster::kPieceBatch) return i;
      const CullLanes<W> c = cull_lanes<W>(snaps, tris, i, p);
      if (simd::any(c.bad)) out.bad_index = true;
      if (simd::any(c.clip)) {
        store_lanes<W>(c, i, out);
        group_end = i + W;
        return i;
      }
      if (simd::any(c.draw)) append_pieces<W>(c, static_cast<std::int32_t>(id_base + std::int64_t(i)), pieces);
    }
  for (; i < n; ++i) {
    group_end = i;
    if (pieces.count + 1 > raster::kPieceBatch) return i;
    const CullLanes<1> c = cull_lanes<1>(snaps, tris, i, p);
    if (simd::any(c.bad)) out.bad_index = true;
    if (simd::any(c.clip)) {
      store_lanes<1>(c, i, out);
      group_end = i + 1;
      return i;
    }
    append_pieces<1>(c, static_cast<std::int32_t>(id_base + std::int64_t(i)), pieces);
  }
  group_end = n;
  return n;
}

// Pieces [i, i + W) of the batch: the adjugate of M = [X; Y; W] (rows: the original
// vertices), without dividing by any w: e_n(p) = a_n px + b_n py + c_n is proportional
// to the perspective-correct barycentric b_n, the depth D / W is sum_n e_n D_n / det(M),
// and s = e_0 + e_1 + e_2. Every operation is one rounded double operation, in the same
// order in every width (so the variants agree bit for bit).
template <int W>
inline void plane_lanes(const raster::Xydw* verts, raster::PieceBatch& b, std::size_t i) {
  using vd = simd::vdouble<W>;
  static_assert(sizeof(raster::Xydw) == 4 * sizeof(float));
  const auto* words = reinterpret_cast<const float*>(verts);
  vd X[3], Y[3], Wc[3], D[3];
  for (int k = 0; k < 3; ++k) simd::load4_indexed(words, b.vertex[k] + i, X[k], Y[k], D[k], Wc[k]);
  vd a[3], bb[3], c[3];
  for (int n = 0; n < 3; ++n) {
    const int j = (n + 1) % 3, k = (n + 2) % 3;
    a[n] = Y[j] * Wc[k] - Y[k] * Wc[j];
    bb[n] = X[k] * Wc[j] - X[j] * Wc[k];
    c[n] = X[j] * Y[k] - X[k] * Y[j];
  }
  const vd det = Wc[0] * c[0] + Wc[1] * c[1] + Wc[2] * c[2];
  const vd zx = (a[0] * D[0] + a[1] * D[1] + a[2] * D[2]) / det;
  const vd zy = (bb[0] * D[0] + bb[1] * D[1] + bb[2] * D[2]) / det;
  const vd zc = (c[0] * D[0] + c[1] * D[1] + c[2] * D[2]) / det;
  unsigned ok = simd::finite_nonzero_bits(det) & simd::finite_bits(zx) & simd::finite_bits(zy) & simd::finite_bits(zc);
  // Planes relative to the first pixel's center (px, py): f = (fx px + fy py + fc) scale.
  const vd half = vd::broadcast(0.5);
  const vd px = vd::load_int(b.min_x + i) + half, py = vd::load_int(b.min_y + i) + half;
  auto store = [&](int row, vd fx, vd fy, vd fc, vd scale) {
    simd::store_float(b.plane[row] + i, (fx * px + fy * py + fc) * scale);
    simd::store_float(b.plane[row + 1] + i, fx * scale);
    simd::store_float(b.plane[row + 2] + i, fy * scale);
  };
  simd::store_float(b.plane[0] + i, zx * px + zy * py + zc);
  simd::store_float(b.plane[1] + i, zx);
  simd::store_float(b.plane[2] + i, zy);
  const vd sa = a[0] + a[1] + a[2], sb = bb[0] + bb[1] + bb[2], sc = c[0] + c[1] + c[2];
  // Scale by 1 / s at the piece's centroid: inside the visible triangle, where
  // s = det(M) / w is finite and non-zero (at a bounding-box corner it might not be).
  const vd unit3 = vd::broadcast(3.0 * (1 << kSubpixelBits));
  // (The vertex sums are exact in double, as in int32: |x|, |y| < 2^23.)
  const vd sum_x = vd::load_int(b.x[0] + i) + vd::load_int(b.x[1] + i) + vd::load_int(b.x[2] + i);
  const vd sum_y = vd::load_int(b.y[0] + i) + vd::load_int(b.y[1] + i) + vd::load_int(b.y[2] + i);
  const vd s_mid = sa * (sum_x / unit3) + sb * (sum_y / unit3) + sc;
  ok &= simd::finite_nonzero_bits(s_mid);
  const vd k = vd::broadcast(1.0) / s_mid;
  store(3, a[1], bb[1], c[1], k);
  store(6, a[2], bb[2], c[2], k);
  store(9, sa, sb, sc, k);
  b.valid[i / 64] |= std::uint64_t(ok) << (i % 64);
}

// The edge equations of pieces [i, i + W) (setup.h), in double lanes: exact, since
// |dx|, |dy| < 2^24 and |c - v| < 2^24 for a pixel center c and a vertex v (guard band,
// viewport), so every product and sum is an integer below 2^49; floor(f / 256) is the
// int64 code's arithmetic shift.
template <int W>
inline void edge_lanes(raster::PieceBatch& b, std::size_t i) {
  using vd = simd::vdouble<W>;
  constexpr int kUnit = 1 << kSubpixelBits;
  const vd zero = vd::broadcast(0.0), one = vd::broadcast(1.0);
  const vd cx = vd::load_int(b.min_x + i) * vd::broadcast(kUnit) + vd::broadcast(kUnit / 2);
  const vd cy = vd::load_int(b.min_y + i) * vd::broadcast(kUnit) + vd::broadcast(kUnit / 2);
  vd x[3], y[3];
  for (int k = 0; k < 3; ++k) {
    x[k] = vd::load_int(b.x[k] + i);
    y[k] = vd::load_int(b.y[k] + i);
  }
  for (int e = 0; e < 3; ++e) {
    // Edge e runs from vertex e + 1 to vertex e + 2 (it is opposite vertex e).
    const int a = (e + 1) % 3, c = (e + 2) % 3;
    const vd dx = x[c] - x[a], dy = y[c] - y[a];
    // Top-left bias: 1 when dy < 0, or dy = 0 and dx > 0 (integers, so clamps to [0, 1]).
    const vd up = simd::min(simd::max(zero - dy, zero), one), down = simd::min(simd::max(dy, zero), one);
    const vd top_left = up + (one - up - down) * simd::min(simd::max(dx, zero), one);
    const vd f = dx * (cy - y[a]) - dy * (cx - x[a]) - one + top_left;
    simd::store_int64(b.q0[e] + i, simd::floor(f * vd::broadcast(1.0 / kUnit)));
    simd::store_int(b.qx[e] + i, zero - dy);
    simd::store_int(b.qy[e] + i, dx);
  }
}

template <int W>
inline void plane_batch(const raster::Xydw* verts, raster::PieceBatch& b) {
  for (auto& m : b.valid) m = 0;
  std::size_t i = 0;
  for (; i + W <= b.count; i += W) {
    plane_lanes<W>(verts, b, i);
    edge_lanes<W>(b, i);
  }
  for (; i < b.count; ++i) {
    plane_lanes<1>(verts, b, i);
    edge_lanes<1>(b, i);
  }
}

}  // namespace gfxcore::GFXCORE_ISA

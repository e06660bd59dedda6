// Triangle setup (see setup.h for the fixed-point derivation).
#include "raster/setup.h"

#include "build_config.h"

#include <gfxcore/clip.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>
#include <type_traits>

namespace gfxcore::raster {
namespace {

constexpr int kUnit = 1 << kSubpixelBits;  // fixed-point units per pixel
constexpr int kHalf = kUnit / 2;           // pixel center offset

// Planes in homogeneous screen coordinates (X, Y, D, W); a point is inside when
// a X + b Y + c D + d W >= 0. Bit k of an outcode is set when plane k excludes a vertex.
constexpr ClipPlane kPlanes[6] = {
    {0, 0, 1, 0},                                    // near:   D >= 0   (z_ndc >= -1)
    {0, 0, -1, 1},                                   // far:    D <= W   (z_ndc <= 1)
    {1, 0, 0, kGuardBandPixels},                     // left:   x_s >= -G
    {-1, 0, 0, kGuardBandPixels},                    // right:  x_s <= G
    {0, 1, 0, kGuardBandPixels},                     // top:    y_s >= -G
    {0, -1, 0, kGuardBandPixels},                    // bottom: y_s <= G
};

std::int32_t snap_d(double pixels) { return static_cast<std::int32_t>(std::nearbyint(pixels * kUnit)); }

// Smallest i with 256 i + 128 >= v (the first pixel whose center is at or after v), and
// largest i with 256 i + 128 <= v.
std::int32_t first_center_at_or_after(std::int32_t v) { return -((kHalf - v) >> kSubpixelBits); }
std::int32_t last_center_at_or_before(std::int32_t v) { return (v - kHalf) >> kSubpixelBits; }

// A snapped triangle that survived culling: oriented (positive area) and with its covered
// pixel range in the viewport.
struct Snapped {
  std::int32_t x[3], y[3];
  std::int32_t min_x, min_y, max_x, max_y;
};

// Orients and bounds the snapped triangle (x[i], y[i]); false when it is culled (facing,
// zero area) or covers no pixel center of the viewport. Integer work only.
bool prepare(const std::int32_t x_in[3], const std::int32_t y_in[3], const SetupParams& p, Snapped& s) {
  for (int i = 0; i < 3; ++i) {
    s.x[i] = x_in[i];
    s.y[i] = y_in[i];
  }
  const std::int64_t area =
      std::int64_t(s.x[1] - s.x[0]) * (s.y[2] - s.y[0]) - std::int64_t(s.y[1] - s.y[0]) * (s.x[2] - s.x[0]);
  if (area == 0) return false;
  // Counter-clockwise in NDC (y up) is clockwise on screen (y down): negative area.
  const bool front = area < 0;
  if ((p.cull == CullMode::back && !front) || (p.cull == CullMode::front && front)) return false;
  if (area < 0) {
    std::swap(s.x[1], s.x[2]);
    std::swap(s.y[1], s.y[2]);
  }
  s.min_x = std::max(first_center_at_or_after(std::min({s.x[0], s.x[1], s.x[2]})), 0);
  s.min_y = std::max(first_center_at_or_after(std::min({s.y[0], s.y[1], s.y[2]})), 0);
  s.max_x = std::min(last_center_at_or_before(std::max({s.x[0], s.x[1], s.x[2]})), p.width - 1);
  s.max_y = std::min(last_center_at_or_before(std::max({s.y[0], s.y[1], s.y[2]})), p.height - 1);
  return s.min_x <= s.max_x && s.min_y <= s.max_y;
}

// Appends piece `s` of triangle `id`, whose original vertices are `vertex`, to the batch.
void add_piece(PieceBatch& b, const Snapped& s, const std::uint32_t vertex[3], std::int32_t id) {
  const std::size_t i = b.count++;
  b.id[i] = id;
  for (int k = 0; k < 3; ++k) {
    b.vertex[k][i] = vertex[k];
    b.x[k][i] = s.x[k];
    b.y[k][i] = s.y[k];
  }
  b.min_x[i] = s.min_x;
  b.min_y[i] = s.min_y;
  b.max_x[i] = s.max_x;
  b.max_y[i] = s.max_y;
}

// Piece i of the batch, with its edge equations and planes (plane_batch), into t.
void write_record(const PieceBatch& b, std::size_t i, RasterTriangle& t) {
  t.min_x = b.min_x[i];
  t.min_y = b.min_y[i];
  t.max_x = b.max_x[i];
  t.max_y = b.max_y[i];
  for (int e = 0; e < 3; ++e) {
    t.q0[e] = b.q0[e][i];
    t.qx[e] = b.qx[e][i];
    t.qy[e] = b.qy[e][i];
  }
  Plane* planes[4] = {&t.z, &t.e1, &t.e2, &t.s};
  for (int k = 0; k < 4; ++k) *planes[k] = {b.plane[3 * k][i], b.plane[3 * k + 1][i], b.plane[3 * k + 2][i]};
  t.triangle_id = b.id[i];
}

// Clips the triangle with vertices v against the planes in `code`, then adds the
// polygon's fan to the batch, piece by piece (the caller leaves room for kMaxFan). A
// clipped triangle is convex (at most 9 vertices) but for rounding, which can leave it
// very slightly non-convex so that a later plane adds more than one vertex: the buffers
// take any polygon clip_polygon can return (max_clipped_vertices_any), so no draw fails.
constexpr std::size_t kMaxClipped = max_clipped_vertices_any(3, 6);
constexpr std::size_t kMaxFan = kMaxClipped - 2;
void clip_pieces(const Xydw v[3], const std::uint32_t vertex[3], unsigned code, std::int32_t id, const SetupParams& p,
                 PieceBatch& b) {
  ClipPlane planes[6];
  std::size_t count = 0;
  for (int k = 0; k < 6; ++k)
    if (code & (1u << k)) planes[count++] = kPlanes[k];
  const Vec4d in[3] = {{v[0].X, v[0].Y, v[0].D, v[0].W}, {v[1].X, v[1].Y, v[1].D, v[1].W},
                       {v[2].X, v[2].Y, v[2].D, v[2].W}};
  Vec4d poly[kMaxClipped];
  int original[kMaxClipped];
  const std::size_t n = clip_polygon(in, 3, planes, count, poly, kMaxClipped, original);
  std::int32_t x[kMaxClipped], y[kMaxClipped];
  for (std::size_t i = 0; i < n; ++i) {
    if (!(poly[i].w > 0.0)) return;  // only the degenerate point w = 0 can remain
    if (original[i] >= 0) {
      // An input vertex snaps exactly as in the unclipped path, so edges shared with
      // unclipped neighbours stay watertight.
      const Xydw& o = v[original[i]];
      x[i] = snap(o.X / o.W);
      y[i] = snap(o.Y / o.W);
    } else {
      x[i] = snap_d(poly[i].x / poly[i].w);
      y[i] = snap_d(poly[i].y / poly[i].w);
    }
  }
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const std::int32_t fx[3] = {x[0], x[i], x[i + 1]}, fy[3] = {y[0], y[i], y[i + 1]};
    Snapped s;
    if (prepare(fx, fy, p, s)) add_piece(b, s, vertex, id);
  }
}

}  // namespace

TileBin& TileBin::operator=(TileBin&& o) noexcept {
  if (this != &o) {
    std::free(m_data);
    m_data = o.m_data;
    m_size = o.m_size;
    m_capacity = o.m_capacity;
    o.m_data = nullptr;
    o.m_size = o.m_capacity = 0;
  }
  return *this;
}

TileBin::~TileBin() { std::free(m_data); }

void TileBin::grow() {
  static_assert(std::is_trivially_copyable_v<RasterTriangle>);
  const std::size_t capacity = std::max<std::size_t>(64, 2 * m_capacity);
  void* p = std::realloc(m_data, capacity * sizeof(RasterTriangle));
  if (p == nullptr) throw std::bad_alloc();
  m_data = static_cast<RasterTriangle*>(p);
  m_capacity = capacity;
}

namespace {
// Prefetches, for writing, the memory of the bin's next record (see Bins). (Past the
// capacity this prefetches memory the bin does not own: harmless, never a fault.)
void prefetch_next(const TileBin& bin) {
  const char* next = reinterpret_cast<const char*>(bin.next());
  __builtin_prefetch(next, 1);
  __builtin_prefetch(next + 64, 1);
  __builtin_prefetch(next + sizeof(RasterTriangle) - 1, 1);
}

// Piece i of `b` into its tiles' bins.
[[gnu::always_inline]] inline void bin_piece(const Bins& bins, const PieceBatch& b, std::size_t i) {
  TileBin* const tile = bins.tile;
  const int tiles_x = bins.tiles_x;
  // The pixel range lies in the viewport (non-negative), so unsigned division: a shift.
  constexpr unsigned kT = kTileSize;
  const unsigned tx0 = unsigned(b.min_x[i]) / kT, tx1 = unsigned(b.max_x[i]) / kT;
  const unsigned ty0 = unsigned(b.min_y[i]) / kT, ty1 = unsigned(b.max_y[i]) / kT;
  TileBin& first_bin = tile[std::size_t(ty0) * std::size_t(tiles_x) + std::size_t(tx0)];
  RasterTriangle* first = first_bin.append();
  write_record(b, i, *first);
  prefetch_next(first_bin);
  if (tx0 == tx1 && ty0 == ty1) return;  // most small triangles
  // The other tiles get copies, in the same row-major order.
  for (unsigned ty = ty0; ty <= ty1; ++ty)
    for (unsigned tx = ty == ty0 ? tx0 + 1 : tx0; tx <= tx1; ++tx) {
      TileBin& bin = tile[std::size_t(ty) * std::size_t(tiles_x) + std::size_t(tx)];
      *bin.append() = *first;
      prefetch_next(bin);
    }
}

}  // namespace

void Bins::add(const PieceBatch& b) const {
  for (std::size_t w = 0; w < kPieceBatch / 64; ++w)
    for (std::uint64_t m = b.valid[w]; m != 0; m &= m - 1)
      bin_piece(*this, b, w * 64 + std::size_t(__builtin_ctzll(m)));
}

std::int32_t snap(float pixels) { return static_cast<std::int32_t>(std::nearbyint(pixels * float(kUnit))); }

namespace {

std::size_t cull_pieces(const VertexSnap* snaps, std::size_t vertex_count, const Triangle* tris, std::size_t begin,
                        std::size_t n, const SetupParams& p, std::int32_t id_base, CullBatch& out, PieceBatch& pieces,
                        std::size_t& group_end) {
#if GFXCORE_HAVE_AVX2
  if (p.isa >= Isa::avx2)
    return avx2::cull_pieces(snaps, vertex_count, tris, begin, n, p, id_base, out, pieces, group_end);
#endif
  return scalar::cull_pieces(snaps, vertex_count, tris, begin, n, p, id_base, out, pieces, group_end);
}

// The planes of the batch's pieces; the valid ones are binned, in order. `drawn` counts
// the triangles with a valid piece (a triangle's pieces are consecutive, ids increase).
void flush(const Xydw* verts, PieceBatch& b, const SetupParams& p, Bins& out, std::int32_t& last_drawn,
           std::size_t& drawn) {
#if GFXCORE_HAVE_AVX2
  if (p.isa >= Isa::avx2) avx2::plane_batch(verts, b);
  else scalar::plane_batch(verts, b);
#else
  scalar::plane_batch(verts, b);
#endif
  out.add(b);
  for (std::size_t w = 0; w < kPieceBatch / 64; ++w)
    for (std::uint64_t m = b.valid[w]; m != 0; m &= m - 1) {
      const std::size_t i = w * 64 + std::size_t(__builtin_ctzll(m));
      if (b.id[i] != last_drawn) {
        last_drawn = b.id[i];
        ++drawn;
      }
    }
  b.count = 0;
}

}  // namespace

void setup_triangles(const Xydw* verts, const VertexSnap* snaps, std::size_t vertex_count,
                     StridedView<const Triangle> rows, Triangle* copy, std::size_t begin, std::size_t end,
                     const SetupParams& params, std::int32_t id_base, Bins& out, PieceBatch& pieces,
                     SetupCounts& counts, const CancelToken* cancel) {
  CullBatch batch;
  pieces.count = 0;
  std::int32_t last_drawn = -1;
  std::size_t drawn = 0;
  const Triangle* tris = copy;
  for (std::size_t b0 = begin; b0 < end; b0 += kSetupBatch) {
    const std::size_t n = std::min(end - b0, kSetupBatch);
    check_cancel(cancel, "draw");
    if (rows.packed()) std::memcpy(copy + b0, rows.data() + b0, n * sizeof(Triangle));
    else
      for (std::size_t t = b0; t < b0 + n; ++t) copy[t] = rows[t];
    const auto batch_id = static_cast<std::int32_t>(id_base + std::int64_t(b0));
    for (auto& m : batch.draw) m = 0;
    for (auto& m : batch.clip) m = 0;
    std::size_t i = 0;
    while (i < n) {
      std::size_t group_end;
      i = cull_pieces(snaps, vertex_count, tris + b0, i, n, params, batch_id, batch, pieces, group_end);
      if (i == group_end) {
        if (i < n) flush(verts, pieces, params, out, last_drawn, drawn);  // no room for the next group
        continue;
      }
      // A group with a triangle for the clipper: triangle by triangle, in order.
      for (; i < group_end; ++i) {
        const bool draw = batch.draw[i / 64] >> (i % 64) & 1, clip = batch.clip[i / 64] >> (i % 64) & 1;
        if (!draw && !clip) continue;
        const Triangle& tri = tris[b0 + i];
        const auto id = static_cast<std::int32_t>(id_base + std::int64_t(b0 + i));
        if (pieces.count + kMaxFan > kPieceBatch) flush(verts, pieces, params, out, last_drawn, drawn);
        if (clip) {
          ++counts.clipped;
          const Xydw v[3] = {verts[tri.v[0]], verts[tri.v[1]], verts[tri.v[2]]};
          clip_pieces(v, tri.v, std::uint32_t(batch.code[i]) & ~kBehindEye, id, params, pieces);
        } else {
          const Snapped sn{{batch.x[0][i], batch.x[1][i], batch.x[2][i]},
                           {batch.y[0][i], batch.y[1][i], batch.y[2][i]},
                           batch.min_x[i], batch.min_y[i], batch.max_x[i], batch.max_y[i]};
          add_piece(pieces, sn, tri.v, id);
        }
      }
    }
  }
  flush(verts, pieces, params, out, last_drawn, drawn);
  counts.culled += (end - begin) - drawn;
  counts.bad_index = counts.bad_index || batch.bad_index;
}

}  // namespace gfxcore::raster

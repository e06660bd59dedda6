// Triangle setup: clipping, snapping, edge equations and the depth plane.
//
// Edge functions, exactly. With snapped vertices a, b (integers, 1/256 px) and a pixel
// center p = (256 i + 128, 256 j + 128),
//   E(p) = (b.x - a.x)(p.y - a.y) - (b.y - a.y)(p.x - a.x)          (int64, exact)
// is > 0 inside a triangle oriented so that its area is positive. The top-left rule
// covers a center with E = 0 when the edge is top-left (bias tl = 1), so the pixel is
// covered iff F = E - 1 + tl >= 0. Moving one pixel changes E by a multiple of 256, so
// F = 256 Q + r with r = F mod 256 the same at every center, and F >= 0 <=> Q >= 0.
// Q = floor(F / 256) is an integer affine function of the pixel indices (i, j) with
// steps qx = -(b.y - a.y) and qy = b.x - a.x: the factor 256 is gone, which is what
// keeps the per-pixel values small.
//
// Ranges. The guard band keeps |x|, |y| <= 2^14 px = 2^22 units, so |qx|, |qy| < 2^23.
// In an 8 x 8 block that an edge crosses (its Q takes both signs there), every value is
// within 7 (|qx| + |qy|) < 2^27 of zero: 32-bit lanes are exact. Blocks an edge does not
// cross are accepted or rejected whole from int64 corner values.
#pragma once

#include <gfxcore/cpu.h>
#include <gfxcore/raster.h>

#include <cstdint>

namespace gfxcore::raster {

// The vertex stage's output: homogeneous screen coordinates (see math/screen_transform.h):
// x_s = X / W, y_s = Y / W, depth = D / W.
struct Xydw {
  float X, Y, D, W;
};

// Per-vertex setup, done once per vertex by the vertex stage: the outcode (bit k set when
// clip plane k of kOutcodePlanes excludes the vertex; kBehindEye when no plane excludes it
// but w <= 0, which only the degenerate w = 0 point can be) and, for a vertex with
// outcode 0, its snapped screen position (1/256 px; 0 otherwise). Packed in 8 bytes, so
// that the cull pass's gathers (random in the vertex array) touch half the lines: x_code
// = 256 x + outcode (|x| <= 2^22 in the guard band, the outcode below 128), so x =
// x_code >> 8 (arithmetic) and outcode = x_code & 255.
struct VertexSnap {
  std::int32_t x_code, y;
};
inline constexpr std::uint32_t kOutNear = 1, kOutFar = 2, kOutLeft = 4, kOutRight = 8, kOutTop = 16,
                               kOutBottom = 32, kBehindEye = 64;

// Screen tiles: the unit of binning and of parallel work. Blocks of kBlockSize^2 pixels
// are the unit of trivial accept / reject inside a tile; a block row is one 8-lane vector.
// The tile size is measured (benchmarks/RESULTS.md, "Rasterizer"): 128 px halves the
// records that large triangles copy into bins and the per-tile work they repeat (W4:
// 15% less time than 64 px), and with the block walk's depth test done first, smaller
// triangles no longer lose by it (W2 6% faster); 32 px loses on every large-triangle load.
inline constexpr int kTileSize = 128;
inline constexpr int kBlockSize = 8;
static_assert(kTileSize % kBlockSize == 0);

// One triangle (or clipped piece of one) ready for the tile kernel. Plain data, the
// same layout in every ISA variant.
//
// Affine functions of the pixel (i, j) are stored as a Plane {c, cx, cy} relative to the
// first pixel, f = (c + cy * (j - min_y)) + cx * (i - min_x), evaluated in float in that
// order. Depth is one. The perspective-correct barycentrics are b1 = e1 / s and
// b2 = e2 / s, where e1, e2 and s = e0 + e1 + e2 are the homogeneous 2D edge functions
// of the original triangle (Olano and Greer 1997): affine in screen space, so three more
// planes, scaled so that s = 1 at the first pixel.
struct Plane {
  float c, cx, cy;
};

struct RasterTriangle {
  std::int32_t min_x, min_y, max_x, max_y;  // covered pixel range, inclusive, in the viewport
  std::int64_t q0[3];                       // Q of each edge at pixel (min_x, min_y)
  std::int32_t qx[3], qy[3];                // Q steps per pixel in x and y
  Plane z;                                  // stored depth
  Plane e1, e2, s;                          // barycentrics b1 = e1 / s, b2 = e2 / s
  std::int32_t triangle_id;                 // index of the original triangle in the draw
};

struct SetupParams {
  int width = 0, height = 0;
  CullMode cull = CullMode::back;
  Isa isa = Isa::scalar;  // of the first and last passes (cull_pieces, plane_batch)
  // The vertex count when the cull pass checks the indices (it loads them anyway): a
  // triangle with an index outside [0, vertices) is neither drawn nor clipped, its
  // gathers read vertex 0, and SetupCounts::bad_index is set. 0: the draw checked them
  // before setup (a vertex count beyond the int32 lanes' range).
  std::int32_t vertices = 0;
};

// Setup's last pass (plane_batch in setup_kernel.h) over up to kPieceBatch pieces, each
// an oriented snapped triangle (x, y) covering the pixel range min / max, from the
// original triangle with vertices `vertex` (indices into the vertex stage's output, in
// the triangle's input order: the same for every piece of a clipped triangle). The depth
// plane and the barycentric planes come from the adjugate of M = [X; Y; W] in double
// precision (setup_kernel.h) and are stored as floats, relative to pixel (min_x, min_y)
// and scaled so that s = 1 at the piece's centroid: in `plane`, rows z.c, z.cx, z.cy,
// e1.c, ..., s.cy. The same pass computes the edge equations q0, qx, qy of the record.
// Bit i of `valid` is set when piece i's planes are finite (det(M) and s at the centroid
// non-zero and finite); the rest are not drawn.
inline constexpr std::size_t kPieceBatch = 256;
struct PieceBatch {
  std::size_t count = 0;
  std::int32_t id[kPieceBatch];
  std::uint32_t vertex[3][kPieceBatch];
  std::int32_t x[3][kPieceBatch], y[3][kPieceBatch];
  std::int32_t min_x[kPieceBatch], min_y[kPieceBatch], max_x[kPieceBatch], max_y[kPieceBatch];
  float plane[12][kPieceBatch];
  std::int64_t q0[3][kPieceBatch];  // the record's edge equations (RasterTriangle)
  std::int32_t qx[3][kPieceBatch], qy[3][kPieceBatch];
  std::uint64_t valid[kPieceBatch / 64];
};

// Setup's first pass (cull_pieces, setup_kernel.h) over up to kSetupBatch triangles
// appends the drawn ones to the piece batch; a group of lanes holding a triangle for
// the clipper is left here instead, for the rest of setup to take triangle by triangle:
// bit i of `draw` marks triangle i as unclipped, kept by culling and covering a
// pixel-center range of the viewport, with its oriented snapped vertices (x, y) and that
// range; bit i of `clip` marks one for the clipper, `code` holding the union of its
// vertices' outcodes. Triangles in neither set are dropped.
inline constexpr std::size_t kSetupBatch = 256;
struct CullBatch {
  std::uint64_t draw[kSetupBatch / 64], clip[kSetupBatch / 64];
  std::int32_t x[3][kSetupBatch], y[3][kSetupBatch];
  std::int32_t min_x[kSetupBatch], min_y[kSetupBatch], max_x[kSetupBatch], max_y[kSetupBatch];
  std::int32_t code[kSetupBatch];
  bool bad_index = false;  // a triangle of the batch has an index out of range
};

// One tile's records in draw order: a growable array that setup writes in place (a
// std::vector would zero a new record or copy one built elsewhere). Capacity is kept
// across clear(), so steady-state draws allocate nothing. (Used by setup.cpp and
// rasterizer.cpp only: no ISA variant file may emit a copy of its inline members.)
class TileBin {
 public:
  TileBin() = default;
  TileBin(TileBin&& o) noexcept : m_data(o.m_data), m_size(o.m_size), m_capacity(o.m_capacity) {
    o.m_data = nullptr;
    o.m_size = o.m_capacity = 0;
  }
  TileBin& operator=(TileBin&& o) noexcept;
  TileBin(const TileBin&) = delete;
  TileBin& operator=(const TileBin&) = delete;
  ~TileBin();

  const RasterTriangle* data() const { return m_data; }
  std::size_t size() const { return m_size; }
  bool empty() const { return m_size == 0; }
  void clear() { m_size = 0; }
  // A new record at the end, uninitialized (the caller writes every field).
  RasterTriangle* append() {
    if (m_size == m_capacity) grow();
    return m_data + m_size++;
  }
  // The memory the next record will take (possibly past the capacity: only for prefetch).
  const RasterTriangle* next() const { return m_data + m_size; }

 private:
  void grow();
  RasterTriangle* m_data = nullptr;
  std::size_t m_size = 0, m_capacity = 0;
};

// Where setup puts its pieces: per-tile bins (tiles_x per row of tiles); each piece is
// written, in order, into the bin of every tile its pixel range touches. Appends to the
// bins land all over memory (small triangles: a random bin each time), so each one
// prefetches, for writing, the memory the bin's next record will take: it is written
// hundreds of records later, by when the lines are in cache, and the stores need not
// wait for them (without this, W1's setup stalled on a full store buffer).
struct Bins {
  TileBin* tile = nullptr;
  int tiles_x = 0;
  // The valid pieces of `b`, in order, into their tiles' bins. (Defined in setup.cpp,
  // the only caller: no ISA variant file may emit a copy.)
  void add(const PieceBatch& b) const;
};

struct SetupCounts {
  std::uint64_t culled = 0;
  std::uint64_t clipped = 0;
  bool bad_index = false;  // see SetupParams::vertices
};

// Sets up triangles [begin, end) of `rows` (vertex indices into `verts`, `vertex_count`
// vertices), binning the pieces into `out` in triangle order; triangle t gets the id
// id_base + t. Each batch of rows is read from `rows` once, into copy[t] (same indexing),
// and set up from there: the caller's array may change meanwhile, so the later stages
// read `copy`, whose values are the ones set up. Checks `cancel` before each batch.
// `pieces` is scratch.
void setup_triangles(const Xydw* verts, const VertexSnap* snaps, std::size_t vertex_count,
                     StridedView<const Triangle> rows, Triangle* copy, std::size_t begin, std::size_t end,
                     const SetupParams& params, std::int32_t id_base, Bins& out, PieceBatch& pieces,
                     SetupCounts& counts, const CancelToken* cancel);

// Snapping: pixels to 1/256 px, round to nearest, ties to even.
std::int32_t snap(float pixels);

}  // namespace gfxcore::raster

namespace gfxcore {
namespace scalar {
void plane_batch(const raster::Xydw* verts, raster::PieceBatch& b);
std::size_t cull_pieces(const raster::VertexSnap* snaps, std::size_t vertex_count, const Triangle* tris,
                        std::size_t begin, std::size_t n, const raster::SetupParams& p, std::int32_t id_base,
                        raster::CullBatch& out, raster::PieceBatch& pieces, std::size_t& group_end);
}
namespace avx2 {
void plane_batch(const raster::Xydw* verts, raster::PieceBatch& b);
std::size_t cull_pieces(const raster::VertexSnap* snaps, std::size_t vertex_count, const Triangle* tris,
                        std::size_t begin, std::size_t n, const raster::SetupParams& p, std::int32_t id_base,
                        raster::CullBatch& out, raster::PieceBatch& pieces, std::size_t& group_end);
}
}  // namespace gfxcore

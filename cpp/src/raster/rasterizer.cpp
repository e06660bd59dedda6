// Rasterizer: validation, the vertex stage, setup and binning, the tile pass and the
// resolve pass, on the rasterizer's own oneTBB arena.
#include <gfxcore/cpu.h>
#include <gfxcore/raster.h>

#include "build_config.h"
#include "core/aligned_buffer.h"
#include "core/huge_pages.h"
#include "core/thread_pool.h"
#include "math/screen_transform.h"
#include "raster/resolve.h"
#include "raster/setup.h"
#include "raster/tile.h"
#include "raster/vertex.h"
#include "shading/shade.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/task_arena.h>

#include <emmintrin.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace gfxcore {

using raster::kTileSize;
// The shading pass's widest span (32 lanes) lies in one tile: quad partners are looked up
// in the span's tile (ShadeJob::tile).
static_assert(kTileSize % 32 == 0);
using raster::RasterTriangle;
using raster::Xydw;

namespace {

// Triangles are set up and binned in chunks; each chunk's bins hold copies of its pieces
// in triangle order (contiguous per tile, so the tile pass streams them), and tiles walk
// the chunks in order, so the draw order survives any split.
struct Chunk {
  std::vector<raster::TileBin> bins;           // per tile
  std::unique_ptr<raster::PieceBatch> pieces;     // setup's scratch
  raster::SetupCounts counts;
};

[[noreturn]] void invalid(const std::string& what) { throw std::invalid_argument("draw: " + what); }

// Whether setup's cull pass checks the indices of a draw with this many vertices
// (raster::SetupParams::vertices).
bool indices_checked_in_setup(std::size_t vertices) {
  return vertices > 0 && vertices <= std::size_t(std::numeric_limits<std::int32_t>::max());
}

// A tile's visibility buffer in one pool thread's memory (kTileSize x kTileSize pixels,
// 320 KB: it stays in L2). Tiles with many triangles are drawn into it and written to the
// framebuffer once, whole rows with streaming stores; drawing into the framebuffer
// directly takes a cache miss at the first touch of each of its lines, in the triangles'
// order, and then writes the lines back anyway. After a clear the local copy starts
// from the clear values (the framebuffer is not read at all); after earlier draws it is
// read in once, row by row.
struct LocalTile {
  static constexpr std::size_t kPixels = std::size_t(kTileSize) * kTileSize;
  std::unique_ptr<float[]> depth, barycentrics;
  std::unique_ptr<std::int32_t[]> triangle_id, draw_id;

  // A shaded draw's attributes of the tile's pixels (DrawCall::shade), kPixels rows of
  // `channels`, resolved here and read by its shading of the tile.
  std::unique_ptr<float[]> attributes;
  std::size_t attribute_channels = 0;

  float* attribute_rows(std::size_t channels) {
    if (channels > attribute_channels) {
      attributes.reset(new float[kPixels * channels + shading::detail::kAttributePad]());
      attribute_channels = channels;
    }
    return attributes.get();
  }

  raster::VisibilityView view(int x0, int y0) {
    if (!depth) {
      depth.reset(new float[kPixels]);
      barycentrics.reset(new float[2 * kPixels]);
      triangle_id.reset(new std::int32_t[kPixels]);
      draw_id.reset(new std::int32_t[kPixels]);
    }
    return {depth.get(), triangle_id.get(), draw_id.get(), barycentrics.get(), std::size_t(kTileSize), x0, y0};
  }
};

// Draws a tile with at least this many triangle pieces into a LocalTile. The copy costs
// the tile's 5,120 lines (four buffers, barycentrics twice); a small triangle touches ~5
// rows, so ~25 lines, of which drawing in place misses on those not yet touched. From
// about 64 triangles on, the copy costs less (and larger triangles reach it sooner).
constexpr std::size_t kLocalTilePieces = 64;

}  // namespace

struct Rasterizer::Impl {
  int width, height, threads;
  int tiles_x, tiles_y;
  detail::ThreadPool arena;
  // The visibility buffer, on huge pages (core/huge_pages.h). Its elements are not
  // zeroed when allocated: the constructor's clear() leaves every tile pending, and a
  // pending tile's values are written before any is read (clear_in_place, the tile
  // pass's local copy, complete_clear).
  template <class T>
  using FrameVector = std::vector<T, detail::HugePageAllocator<T>>;
  FrameVector<float> depth;
  FrameVector<std::int32_t> triangle_id, draw_id;
  FrameVector<float> barycentrics;
  int blocks_x, blocks_y;
  std::vector<float> block_min, block_max;  // hierarchical depth, per 8 x 8 block
  std::vector<std::uint8_t> block_dirty, tile_dirty;  // (raster::TileJob) per block, per tile
  std::shared_ptr<float[]> attributes;
  std::size_t attribute_channels = 0;
  // The previous frame's attribute buffer when clear() found no view of it: reused by the
  // next draw with as many channels (no fresh pages to fault in and zero, which cost more
  // than the resolve). Its tiles stay stale (old values) until the resolve of a draw
  // zeroes them or attributes() is called.
  std::shared_ptr<float[]> spare_attributes;
  std::size_t spare_channels = 0;
  std::vector<std::uint8_t> attribute_stale;  // per tile
  detail::AlignedBuffer<float> hdr;           // (H, W, 3) after the first shade() or shaded draw
  detail::AlignedBuffer<std::uint8_t> color;  // (H, W, 4) after the first shade() or shaded draw
  int draws = 0;
  // The last clear's depth, and per tile what its pixels hold: the draws' output, the
  // clear values, or stale values that stand for the clear values (a deferred clear).
  enum class TileState : std::uint8_t { drawn, cleared, pending };
  float clear_depth = 1.0f;
  std::vector<TileState> tile_state;
  // Whether the draws since clear() were shaded as they were drawn (DrawCall::shade; all
  // of them or none), and per tile whether a shaded draw has written the background to
  // its pixels that no draw covered.
  bool frame_shaded = false;
  std::vector<std::uint8_t> background_written;
  // The output settings of the frame's first shaded draw, which the others must repeat:
  // they apply to every pixel, the uncovered ones too.
  ShadeParams frame_output;
  bool clear_pending = false;  // some tile is TileState::pending
  std::shared_ptr<const int> views = std::make_shared<const int>(0);
  std::vector<LocalTile> local_tiles;  // per pool thread
  std::mutex mutex;
  // Scratch kept between draws.
  // The draw's index rows, copied from the caller's array by setup as it reads them: the
  // later stages (the bad-index check, the resolve) read them again, and the caller's
  // array may change meanwhile (another thread), so every stage sees the values checked.
  detail::UninitArray<Triangle> indices;
  std::vector<Xydw> verts;
  std::vector<raster::VertexSnap> snaps;
  std::vector<Chunk> chunks;

  Impl(int w, int h, int t)
      : width(w), height(h), threads(t > 0 ? t : tbb::this_task_arena::max_concurrency()),
        tiles_x((w + kTileSize - 1) / kTileSize), tiles_y((h + kTileSize - 1) / kTileSize),
        arena(threads), depth(std::size_t(w) * h), triangle_id(depth.size()), draw_id(depth.size()),
        barycentrics(depth.size() * 2), blocks_x((w + raster::kBlockSize - 1) / raster::kBlockSize),
        blocks_y((h + raster::kBlockSize - 1) / raster::kBlockSize), block_min(std::size_t(blocks_x) * blocks_y),
        block_max(block_min.size()), block_dirty(block_min.size()), tile_dirty(std::size_t(tiles_x) * tiles_y),
        tile_state(std::size_t(tiles_x) * tiles_y), background_written(tile_state.size()), local_tiles(std::size_t(threads)) {}

  void validate(const DrawCall& c);
  // The element-by-element checks, which throw on the first bad value.
  static void validate_vertices(const DrawCall& c, bool object, std::size_t n);
  static void validate_indices(const DrawCall& c, std::size_t n);
  // Indices too large for setup's int32 lanes to check (indices_checked_in_setup): here,
  // on the copy setup made.
  void check_large_indices(const DrawCall& c);
  // Returns whether every position was finite.
  bool vertex_stage(const DrawCall& c);
  // Also copies the indices into `indices`.
  void setup(const DrawCall& c);
  std::uint64_t tile_pass(const DrawCall& c, std::int32_t draw, const shading::detail::ShadeJob* shading);
  void resolve_tile(const DrawCall& c, const raster::TileJob& job);
  // A shaded draw's pass over one tile after its rasterization (DrawCall::shade).
  void shade_tile(const DrawCall& c, const raster::TileJob& job, int slot, const shading::detail::ShadeJob& base);
  void shade_background(int tile, const shading::detail::ShadeJob& base);
  void zero_attributes(int tile);
  // Writes the clear values to the pending tiles (the mutex held).
  void complete_clear();
  // One of the buffers, for an accessor: the deferred clear completed first.
  template <class T>
  const T* handed_out(const FrameVector<T>& buffer) {
    std::lock_guard<std::mutex> lock(mutex);
    complete_clear();
    return buffer.data();
  }
  void clear_in_place(int tile);
  // The pixel rectangle of a tile.
  void tile_rect(int tile, int& x0, int& y0, int& x1, int& y1) const {
    x0 = (tile % tiles_x) * kTileSize;
    y0 = (tile / tiles_x) * kTileSize;
    x1 = std::min(x0 + kTileSize, width);
    y1 = std::min(y0 + kTileSize, height);
  }
  void zero_stale_attributes() {
    for (std::size_t t = 0; t < attribute_stale.size(); ++t)
      if (attribute_stale[t]) zero_attributes(int(t));
  }
};

Rasterizer::Rasterizer(int width, int height, int threads) {
  if (width < 1 || height < 1 || width > kMaxFramebufferSize || height > kMaxFramebufferSize)
    throw std::invalid_argument("Rasterizer: width and height must be in 1.." + std::to_string(kMaxFramebufferSize) +
                                ", got " + std::to_string(width) + "x" + std::to_string(height));
  m_impl = std::make_unique<Impl>(width, height, detail::check_threads(threads, "Rasterizer"));
  clear();
}
Rasterizer::~Rasterizer() = default;
Rasterizer::Rasterizer(Rasterizer&&) noexcept = default;
Rasterizer& Rasterizer::operator=(Rasterizer&&) noexcept = default;

int Rasterizer::width() const { return m_impl->width; }
int Rasterizer::height() const { return m_impl->height; }
int Rasterizer::threads() const { return m_impl->threads; }
int Rasterizer::draw_count() const {
  std::lock_guard<std::mutex> lock(m_impl->mutex);
  return m_impl->draws;
}
std::size_t Rasterizer::attribute_channels() const {
  std::lock_guard<std::mutex> lock(m_impl->mutex);
  return m_impl->attribute_channels;
}
const float* Rasterizer::depth() const { return m_impl->handed_out(m_impl->depth); }
const std::int32_t* Rasterizer::draw_id() const { return m_impl->handed_out(m_impl->draw_id); }
const std::int32_t* Rasterizer::triangle_id() const { return m_impl->handed_out(m_impl->triangle_id); }
const float* Rasterizer::barycentrics() const { return m_impl->handed_out(m_impl->barycentrics); }
std::shared_ptr<const void> Rasterizer::view_token() const { return m_impl->views; }
std::shared_ptr<const float[]> Rasterizer::attributes(std::size_t* channels) const {
  Impl& s = *m_impl;
  std::lock_guard<std::mutex> lock(s.mutex);
  s.zero_stale_attributes();
  if (channels) *channels = s.attribute_channels;
  return s.attributes;
}
const float* Rasterizer::hdr() const {
  std::lock_guard<std::mutex> lock(m_impl->mutex);
  return m_impl->hdr.empty() ? nullptr : m_impl->hdr.data();
}
const std::uint8_t* Rasterizer::color() const {
  std::lock_guard<std::mutex> lock(m_impl->mutex);
  return m_impl->color.empty() ? nullptr : m_impl->color.data();
}

namespace {
// Throws std::invalid_argument (message starting with `who`) unless p's channels lie
// within `k` attribute channels (`had`: where they came from) and its lights exist.
void check_shade_params(const ShadeParams& p, std::size_t k, const char* who, const std::string& had) {
  auto need = [&](int first, int count, const char* what) {
    if (first < 0 || long(first) + count > long(k))
      throw std::invalid_argument(std::string(who) + what + " needs attribute channels [" + std::to_string(first) +
                                  ", " + std::to_string(first + count) + ") but " + had + " " + std::to_string(k));
  };
  need(p.normal_channel, 3, "normal_channel");
  need(p.position_channel, 3, "position_channel");
  const TextureRef refs[2] = {p.material.base_color_texture, p.material.metallic_roughness_texture};
  for (const TextureRef& r : refs) {
    if (!r.valid()) continue;
    if (std::size_t(r.texture) >= p.texture_count || p.textures[r.texture] == nullptr)
      throw std::invalid_argument(std::string(who) + "material texture " + std::to_string(r.texture) +
                                  " is not in textures (texture_count " + std::to_string(p.texture_count) + ")");
    need(p.uv_channel, 2, "uv_channel (textures)");
  }
  if (p.light_count > 0 && p.lights == nullptr) throw std::invalid_argument(std::string(who) + "light_count > 0 but no lights");
  for (std::size_t i = 0; i < p.light_count; ++i) {
    const Light& l = p.lights[i];
    if (l.type == Light::Type::spot || (l.type == Light::Type::point && l.falloff != Light::Falloff::none))
      throw std::invalid_argument(std::string(who) + "lights[" + std::to_string(i) + "] is a " +
                                  light_type_name(l.type) + " light" +
                                  (l.type == Light::Type::point ? " falling off as 1 / d^2" : "") +
                                  "; the shading pass shades unattenuated point lights (Light::Falloff::none) and "
                                  "directional lights");
  }
}
}  // namespace

void Rasterizer::shade(const ShadeParams& p) {
  Impl& s = *m_impl;
  std::lock_guard<std::mutex> lock(s.mutex);
  if (s.frame_shaded)
    throw std::invalid_argument("shade: the draws since clear() were shaded as they were drawn (DrawCall::shade), "
                                "and their attributes were not kept; clear() first");
  check_shade_params(p, s.attribute_channels, "shade: ", "the draws since clear() had");
  const shading::detail::ShadeTextures textures(p);
  s.zero_stale_attributes();  // pixels of draws without attributes read 0
  s.complete_clear();
  const std::size_t n = s.depth.size();
  s.hdr.resize(3 * n);
  s.color.resize(4 * n);
  const Encoder encoder(p.tone_map, p.transfer);
  const shading::detail::PixelPlane frame{std::size_t(s.width), 0, 0};
  const shading::detail::ShadeJob job{s.width,  s.height,  s.draw_id.data(), frame,         s.attributes.get(),
                                      frame,    s.attribute_channels, kTileSize, -1,  &p,
                                      s.hdr.data(), s.color.data(), &encoder, &textures};
  s.arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, s.height, 8), [&](const tbb::blocked_range<int>& r) {
      shading::detail::shade_rect(job, 0, r.begin(), s.width, r.end());
    });
  });
}

namespace {
// p[0, n) = the 32-bit pattern `bits`, with non-temporal stores where 16-byte aligned.
// The caller fences (_mm_sfence) before its results are read.
void stream_fill(void* p, std::size_t n, std::uint32_t bits) {
  auto* w = static_cast<std::uint32_t*>(p);
  std::size_t i = 0;
  for (; i < n && (reinterpret_cast<std::uintptr_t>(w + i) & 15) != 0; ++i) w[i] = bits;
  const __m128i v = _mm_set1_epi32(static_cast<int>(bits));
  for (; i + 4 <= n; i += 4) _mm_stream_si128(reinterpret_cast<__m128i*>(w + i), v);
  for (; i < n; ++i) w[i] = bits;
}
// dst[0, n) = src[0, n), 32-bit words, with non-temporal stores where dst is 16-byte
// aligned (unaligned loads). The caller fences (_mm_sfence) before its results are read.
void stream_copy(void* dst, const void* src, std::size_t n) {
  auto* d = static_cast<std::uint32_t*>(dst);
  const auto* s = static_cast<const std::uint32_t*>(src);
  std::size_t i = 0;
  for (; i < n && (reinterpret_cast<std::uintptr_t>(d + i) & 15) != 0; ++i) d[i] = s[i];
  for (; i + 4 <= n; i += 4)
    _mm_stream_si128(reinterpret_cast<__m128i*>(d + i), _mm_loadu_si128(reinterpret_cast<const __m128i*>(s + i)));
  for (; i < n; ++i) d[i] = s[i];
}
std::uint32_t bits_of(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
}
}  // namespace

void Rasterizer::clear(float depth) {
  Impl& s = *m_impl;
  std::lock_guard<std::mutex> lock(s.mutex);
  s.clear_depth = depth;
  std::fill(s.tile_state.begin(), s.tile_state.end(), Impl::TileState::pending);
  s.clear_pending = true;
  if (s.views.use_count() > 1) s.complete_clear();  // someone may read the buffers directly
  std::fill(s.block_min.begin(), s.block_min.end(), depth);
  std::fill(s.block_max.begin(), s.block_max.end(), depth);
  std::fill(s.block_dirty.begin(), s.block_dirty.end(), 0);
  std::fill(s.tile_dirty.begin(), s.tile_dirty.end(), 0);
  // A new attribute buffer: views of the old one keep it alive, unchanged; without views
  // it is kept for reuse.
  if (s.attributes && s.attributes.use_count() == 1) {
    s.spare_attributes = std::move(s.attributes);
    s.spare_channels = s.attribute_channels;
  }
  s.attributes.reset();
  s.attribute_stale.clear();
  s.attribute_channels = 0;
  s.draws = 0;
  s.frame_shaded = false;
  std::fill(s.background_written.begin(), s.background_written.end(), std::uint8_t(0));
}

// The clear values into a tile of the framebuffer, streamed (a clear writes and reads
// nothing else, so its lines need not be fetched first: half the traffic of ordinary
// stores).
void Rasterizer::Impl::clear_in_place(int tile) {
  int x0, y0, x1, y1;
  tile_rect(tile, x0, y0, x1, y1);
  const std::size_t n = std::size_t(x1 - x0);
  for (int y = y0; y < y1; ++y) {
    const std::size_t p = std::size_t(y) * std::size_t(width) + std::size_t(x0);
    stream_fill(depth.data() + p, n, bits_of(clear_depth));
    stream_fill(triangle_id.data() + p, n, 0xffffffffu);
    stream_fill(draw_id.data() + p, n, 0xffffffffu);
    stream_fill(barycentrics.data() + 2 * p, 2 * n, 0u);
  }
  _mm_sfence();  // the streamed stores are visible before the caller's join
  tile_state[std::size_t(tile)] = TileState::cleared;
}

void Rasterizer::Impl::complete_clear() {
  if (!clear_pending) return;
  arena.execute([&] {
    tbb::parallel_for(0, tiles_x * tiles_y, [&](int tile) {
      if (tile_state[std::size_t(tile)] == TileState::pending) clear_in_place(tile);
    });
  });
  clear_pending = false;
}

namespace {
// Bit 31 of the result is set when one of `count` packed floats is not finite (its
// exponent field is all ones, so adding one to the field carries into bit 31); and the
// largest of `count` packed words (loops the compiler vectorizes).
std::uint32_t nonfinite_bits(const void* p, std::size_t count) {
  const auto* b = static_cast<const unsigned char*>(p);
  std::uint32_t bad = 0;
  for (std::size_t i = 0; i < count; ++i) {
    std::uint32_t u;
    std::memcpy(&u, b + 4 * i, sizeof u);
    bad |= (u & 0x7f800000u) + 0x00800000u;
  }
  return bad;
}
std::uint32_t largest_word(const void* p, std::size_t count) {
  const auto* b = static_cast<const unsigned char*>(p);
  std::uint32_t m = 0;
  for (std::size_t i = 0; i < count; ++i) {
    std::uint32_t u;
    std::memcpy(&u, b + 4 * i, sizeof u);
    m = u > m ? u : m;
  }
  return m;
}
}  // namespace

namespace {
// `combine` over f(begin, end) of chunks of [0, n), on the pool's threads.
template <class F, class C>
std::uint32_t reduce_chunks(detail::ThreadPool& pool, std::size_t n, F f, C combine) {
  std::uint32_t r = 0;
  pool.execute([&] {
    r = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, n, std::size_t(1) << 16), 0u,
        [&](const tbb::blocked_range<std::size_t>& b, std::uint32_t acc) { return combine(acc, f(b.begin(), b.end())); },
        combine);
  });
  return r;
}
}  // namespace

// Fast checks first (branch-free reductions over the inputs, in parallel); only when one
// fails does the element-by-element pass run, to name the first bad value.
void Rasterizer::Impl::validate(const DrawCall& c) {
  const bool object = !c.positions.empty(), homogeneous = !c.clip_positions.empty();
  if (object && homogeneous) invalid("give positions or clip_positions, not both");
  if (object && c.mvp == nullptr) invalid("object-space positions need an mvp");
  const std::size_t n = object ? c.positions.size() : c.clip_positions.size();
  if (!c.triangles.empty() && n == 0) invalid("triangles given but no vertices");
  std::uint32_t bad = 0;
  const auto bit_or = [](std::uint32_t a, std::uint32_t b) { return a | b; };
  // A draw with triangles has its positions checked by the vertex stage, which loads
  // them anyway (draw()); one without is checked here, element by element.
  if (c.triangles.empty()) validate_vertices(c, object, n);
  if (c.mvp)
    for (double m : c.mvp->m)
      if (!std::isfinite(m)) invalid("mvp has a non-finite entry");
  if (draws > 0 && (c.shade != nullptr) != frame_shaded)
    invalid(c.shade ? "a shaded draw (DrawCall::shade) cannot follow draws without shading since clear()"
                    : "a draw without shading cannot follow shaded draws (DrawCall::shade) since clear()");
  if (c.shade) {
    check_shade_params(*c.shade, c.attribute_count, "draw: shade.", "the draw has attribute_count");
    const ShadeParams& a = *c.shade;
    const ShadeParams& f = frame_output;
    if (draws > 0 && (a.background.x != f.background.x || a.background.y != f.background.y ||
                      a.background.z != f.background.z || a.exposure != f.exposure || a.tone_map != f.tone_map ||
                      a.transfer != f.transfer))
      invalid("a shaded draw's background, exposure, tone_map and transfer apply to the whole frame: they must be "
              "those of the first shaded draw since clear()");
  }
  if (c.attribute_count > 0) {
    if (c.attributes == nullptr) invalid("attribute_count > 0 but no attribute data");
    if (c.attribute_stride < c.attribute_count) invalid("attribute_stride < attribute_count");
    if (!c.shade && attribute_channels != 0 && c.attribute_count != attribute_channels)
      invalid("this draw has " + std::to_string(c.attribute_count) + " attribute channels, earlier draws since clear() had " +
              std::to_string(attribute_channels));
    const std::size_t k = c.attribute_count, stride = c.attribute_stride;
    bad = reduce_chunks(
        arena, n,
        [&](std::size_t b, std::size_t e) {
          if (stride == k) return nonfinite_bits(c.attributes + b * k, (e - b) * k);
          std::uint32_t r = 0;
          for (std::size_t i = b; i < e; ++i) r |= nonfinite_bits(c.attributes + i * stride, k);
          return r;
        },
        bit_or);
    if (bad >> 31)
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t ch = 0; ch < k; ++ch)
          if (!std::isfinite(c.attributes[i * stride + ch]))
            invalid("attribute " + std::to_string(ch) + " of vertex " + std::to_string(i) + " is not finite");
  }
}

void Rasterizer::Impl::check_large_indices(const DrawCall& c) {
  const std::size_t n = c.positions.empty() ? c.clip_positions.size() : c.positions.size();
  if (c.triangles.empty() || indices_checked_in_setup(n)) return;
  const auto bit_max = [](std::uint32_t a, std::uint32_t b) { return std::max(a, b); };
  const std::uint32_t largest = reduce_chunks(
      arena, c.triangles.size(),
      [&](std::size_t b, std::size_t e) { return largest_word(c.triangles.data() + b, 3 * (e - b)); }, bit_max);
  if (largest >= n) validate_indices(c, n);
}

void Rasterizer::Impl::validate_vertices(const DrawCall& c, bool object, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    bool finite;
    if (object) {
      const Point3f& p = c.positions[i];
      finite = std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
    } else {
      const ClipPoint& p = c.clip_positions[i];
      finite = std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && std::isfinite(p.w);
    }
    if (!finite) invalid("vertex " + std::to_string(i) + " is not finite (NaN or infinity)");
  }
}

void Rasterizer::Impl::validate_indices(const DrawCall& c, std::size_t n) {
  for (std::size_t t = 0; t < c.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = c.triangles[t].v[k];
      if (v >= n)
        throw std::out_of_range("draw: triangle " + std::to_string(t) + " has vertex index " +
                                std::to_string(v) + (v > 0x7fffffffu ? " (" + std::to_string(std::int32_t(v)) + " as int32)" : "") +
                                ", but there are " + std::to_string(n) + " vertices");
    }
}

bool Rasterizer::Impl::vertex_stage(const DrawCall& c) {
  const bool homogeneous = c.positions.empty();
  const std::size_t n = homogeneous ? c.clip_positions.size() : c.positions.size();
  const void* src = homogeneous ? static_cast<const void*>(c.clip_positions.data()) : c.positions.data();
  const std::size_t stride = homogeneous ? c.clip_positions.stride_bytes() : c.positions.stride_bytes();
  const detail::ScreenTransform st = detail::make_screen_transform(c.mvp ? *c.mvp : Mat4::identity(), width, height);
  verts.resize(n);
  snaps.resize(n);
  const Isa isa = active_isa();
  constexpr std::size_t kGrain = 1 << 14;
  std::atomic<bool> finite{true};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain), [&](const tbb::blocked_range<std::size_t>& r) {
    const void* from = static_cast<const std::byte*>(src) + r.begin() * stride;
    bool ok;
#if GFXCORE_HAVE_AVX2
    if (isa >= Isa::avx2)
      ok = avx2::transform_vertices(st, from, stride, r.size(), homogeneous, verts.data() + r.begin(),
                                    snaps.data() + r.begin());
    else
#endif
      ok = scalar::transform_vertices(st, from, stride, r.size(), homogeneous, verts.data() + r.begin(),
                                      snaps.data() + r.begin());
    (void)isa;
    if (!ok) finite.store(false, std::memory_order_relaxed);
  });
  return finite.load();
}

void Rasterizer::Impl::setup(const DrawCall& c) {
  const std::size_t m = c.triangles.size();
  // Enough chunks to balance the threads; each big enough to amortize its bins.
  const std::size_t want = std::size_t(threads) * 4;
  const std::size_t per = std::max<std::size_t>(2048, (m + want - 1) / want);
  const std::size_t count = (m + per - 1) / per;
  const std::size_t tiles = std::size_t(tiles_x) * tiles_y;
  if (chunks.size() < count) chunks.resize(count);
  const std::size_t vertices = c.positions.empty() ? c.clip_positions.size() : c.positions.size();
  const raster::SetupParams params{width, height, c.cull, active_isa(), indices_checked_in_setup(vertices)
                                                                            ? static_cast<std::int32_t>(vertices)
                                                                            : 0};
  // Each chunk copies its index rows a batch at a time as it sets them up (one read of the
  // caller's array; setup reads the copy in cache) and bins each piece as it is made.
  if (indices.size() < m) indices = detail::UninitArray<Triangle>(m);
  tbb::parallel_for(std::size_t(0), count, [&](std::size_t k) {
    Chunk& ch = chunks[k];
    ch.counts = {};
    ch.bins.resize(tiles);
    for (auto& b : ch.bins) b.clear();
    raster::Bins bins{ch.bins.data(), tiles_x};
    if (!ch.pieces) ch.pieces = std::make_unique<raster::PieceBatch>();
    const std::size_t begin = k * per, end = std::min(m, begin + per);
    raster::setup_triangles(verts.data(), snaps.data(), verts.size(), c.triangles, indices.data(), begin, end, params,
                            0, bins, *ch.pieces, ch.counts, c.cancel);
  });
  for (std::size_t k = count; k < chunks.size(); ++k) {
    for (auto& b : chunks[k].bins) b.clear();
    chunks[k].counts = {};
  }
}

// Zeroes the attributes of a stale tile (a reused buffer's old values).
void Rasterizer::Impl::zero_attributes(int tile) {
  const std::size_t k = attribute_channels;
  int x0, y0, x1, y1;
  tile_rect(tile, x0, y0, x1, y1);
  for (int y = y0; y < y1; ++y)
    std::fill_n(attributes.get() + (std::size_t(y) * width + x0) * k, std::size_t(x1 - x0) * k, 0.0f);
  attribute_stale[std::size_t(tile)] = 0;
}

namespace {
// Attributes of the pixels this draw won, from the barycentrics the tile kernel wrote,
// into `out` (pixel (x, y) at (y - oy) * stride + (x - ox)): raster/resolve_kernel.h;
// draws too large for its int32 offsets take the loop below, which rounds identically.
// zero_others: zeros to the other pixels (the kernel only; the caller does it otherwise).
void resolve_into(const DrawCall& c, const raster::TileJob& job, float* out, std::size_t stride, int ox, int oy,
                  bool zero_others) {
  const std::size_t k = c.attribute_count;
  const std::size_t vertices = c.positions.empty() ? c.clip_positions.size() : c.positions.size();
  const std::size_t tri_stride = c.triangles.stride_bytes() / sizeof(std::int32_t);
  if (raster::resolve_fits(c.triangles.size(), tri_stride, vertices, c.attribute_stride)) {
    const raster::ResolveJob r{job.pixels, out, stride, ox, oy, k,
                               reinterpret_cast<const std::int32_t*>(c.triangles.data()), tri_stride, c.attributes,
                               c.attribute_stride, job.x0, job.y0, job.x1, job.y1, job.draw, zero_others};
#if GFXCORE_HAVE_AVX2
    if (active_isa() >= Isa::avx2) return avx2::resolve_tile(r);
#endif
    return scalar::resolve_tile(r);
  }
  const raster::VisibilityView& v = job.pixels;
  for (int y = job.y0; y < job.y1; ++y)
    for (int x = job.x0; x < job.x1; ++x) {
      const std::size_t p = std::size_t(y - oy) * stride + std::size_t(x - ox), i = v.index(x, y);
      if (v.draw_id[i] != job.draw) continue;
      const Triangle& tri = c.triangles[std::size_t(v.triangle_id[i])];
      const float b1 = v.barycentrics[2 * i], b2 = v.barycentrics[2 * i + 1], b0 = 1.0f - b1 - b2;
      const float* a0 = c.attributes + std::size_t(tri.v[0]) * c.attribute_stride;
      const float* a1 = c.attributes + std::size_t(tri.v[1]) * c.attribute_stride;
      const float* a2 = c.attributes + std::size_t(tri.v[2]) * c.attribute_stride;
      for (std::size_t ch = 0; ch < k; ++ch) out[p * k + ch] = b0 * a0[ch] + b1 * a1[ch] + b2 * a2[ch];
    }
}
}  // namespace

// The draw's attributes into the framebuffer's buffer. In a stale tile the other pixels
// are zeroed.
void Rasterizer::Impl::resolve_tile(const DrawCall& c, const raster::TileJob& job) {
  if (c.attribute_count == 0) return;
  const int tile = (job.y0 / kTileSize) * tiles_x + job.x0 / kTileSize;
  const bool stale = attribute_stale[std::size_t(tile)] != 0;
  const std::size_t vertices = c.positions.empty() ? c.clip_positions.size() : c.positions.size();
  const bool kernel = raster::resolve_fits(c.triangles.size(), c.triangles.stride_bytes() / sizeof(std::int32_t),
                                           vertices, c.attribute_stride);
  if (stale && !kernel) zero_attributes(tile);
  attribute_stale[std::size_t(tile)] = 0;
  resolve_into(c, job, attributes.get(), std::size_t(width), 0, 0, stale && kernel);
}

// A shaded draw after rasterizing a tile: its pixels' attributes into the thread's tile
// copy (in cache; the framebuffer's attribute buffer is not written), then the tile's
// shading, which lights this draw's pixels and writes the background to those no draw
// covered.
void Rasterizer::Impl::shade_tile(const DrawCall& c, const raster::TileJob& job, int slot,
                                  const shading::detail::ShadeJob& base) {
  const std::size_t k = c.attribute_count;
  std::unique_ptr<float[]> spare;
  float* rows = nullptr;
  if (slot >= 0 && std::size_t(slot) < local_tiles.size()) {
    rows = local_tiles[std::size_t(slot)].attribute_rows(k);
  } else {  // (not a pool thread: not expected, but correct)
    spare.reset(new float[LocalTile::kPixels * k + shading::detail::kAttributePad]());
    rows = spare.get();
  }
  resolve_into(c, job, rows, std::size_t(kTileSize), job.x0, job.y0, false);
  shading::detail::ShadeJob j = base;
  j.draw_id = job.pixels.draw_id;
  j.ids = {job.pixels.stride, job.pixels.ox, job.pixels.oy};
  j.attributes = rows;
  j.attrs = {std::size_t(kTileSize), job.x0, job.y0};
  shading::detail::shade_rect(j, job.x0, job.y0, job.x1, job.y1);
  background_written[std::size_t((job.y0 / kTileSize) * tiles_x + job.x0 / kTileSize)] = 1;
}

// A shaded draw's pass over a tile it did not reach: the background to the pixels no
// draw covered, once per clear(). A tile whose clear is pending or done has no covered
// pixel: its draw ids are read as a row of -1 (and a pending clear stays deferred).
void Rasterizer::Impl::shade_background(int tile, const shading::detail::ShadeJob& base) {
  if (background_written[std::size_t(tile)]) return;
  static const std::vector<std::int32_t> nothing(std::size_t(kTileSize), -1);
  int x0, y0, x1, y1;
  tile_rect(tile, x0, y0, x1, y1);
  shading::detail::ShadeJob j = base;
  if (tile_state[std::size_t(tile)] == TileState::drawn) {
    j.draw_id = draw_id.data();
    j.ids = {std::size_t(width), 0, 0};
  } else {
    j.draw_id = nothing.data();
    j.ids = {0, x0, y0};  // every row is the same row
  }
  j.attributes = nullptr;  // nothing is lit: no pixel is the draw's
  shading::detail::shade_rect(j, x0, y0, x1, y1);
  background_written[std::size_t(tile)] = 1;
}

// Copies between a tile of the framebuffer and its local copy (LocalTile): h rows of n
// elements, `stride` elements apart in the framebuffer and n_local in the copy.
namespace {
template <class T>
void fill_rows(T* local, std::size_t n_local, std::size_t n, int h, T value) {
  for (int y = 0; y < h; ++y) std::fill_n(local + std::size_t(y) * n_local, n, value);
}
template <class T>
void load_rows(T* local, std::size_t n_local, const T* frame, std::size_t stride, std::size_t n, int h) {
  for (int y = 0; y < h; ++y) std::copy_n(frame + std::size_t(y) * stride, n, local + std::size_t(y) * n_local);
}
template <class T>
void stream_rows(T* frame, std::size_t stride, const T* local, std::size_t n_local, std::size_t n, int h) {
  for (int y = 0; y < h; ++y) stream_copy(frame + std::size_t(y) * stride, local + std::size_t(y) * n_local, n);
}
}  // namespace

std::uint64_t Rasterizer::Impl::tile_pass(const DrawCall& c, std::int32_t draw,
                                          const shading::detail::ShadeJob* shading) {
  std::atomic<std::uint64_t> fragments{0};
  const Isa isa = active_isa();
  const raster::VisibilityView frame{depth.data(), triangle_id.data(), draw_id.data(), barycentrics.data(),
                                     std::size_t(width), 0, 0};
  tbb::parallel_for(0, tiles_x * tiles_y, [&](int tile) {
    check_cancel(c.cancel, "draw");  // a tile is drawn whole or not at all
    std::size_t pieces = 0;
    for (const Chunk& ch : chunks)
      if (!ch.bins.empty()) pieces += ch.bins[std::size_t(tile)].size();
    if (pieces == 0) {
      if (shading) shade_background(tile, *shading);
      return;
    }
    raster::TileJob job{frame, block_min.data(), block_max.data(), block_dirty.data(), &tile_dirty[std::size_t(tile)],
                        std::size_t(blocks_x), 0, 0, 0, 0, c.depth_test, draw};
    tile_rect(tile, job.x0, job.y0, job.x1, job.y1);
    const int w = job.x1 - job.x0, h = job.y1 - job.y0;
    const std::size_t corner = frame.index(job.x0, job.y0);
    const int slot = tbb::this_task_arena::current_thread_index();
    // A tile whose clear is pending is drawn locally whatever its count: its clear values
    // must be written anyway.
    const Impl::TileState state = tile_state[std::size_t(tile)];
    const bool local = (pieces >= kLocalTilePieces || state == TileState::pending) && slot >= 0 &&
                       std::size_t(slot) < local_tiles.size();
    if (!local && state == TileState::pending) clear_in_place(tile);
    if (local) {
      job.pixels = local_tiles[std::size_t(slot)].view(job.x0, job.y0);
      const raster::VisibilityView& l = job.pixels;
      const std::size_t n = std::size_t(w), ln = l.stride, fs = std::size_t(width);
      if (state != TileState::drawn) {
        fill_rows(l.depth, ln, n, h, clear_depth);
        fill_rows(l.triangle_id, ln, n, h, std::int32_t(-1));
        fill_rows(l.draw_id, ln, n, h, std::int32_t(-1));
        fill_rows(l.barycentrics, 2 * ln, 2 * n, h, 0.0f);
      } else {
        load_rows(l.depth, ln, depth.data() + corner, fs, n, h);
        load_rows(l.triangle_id, ln, triangle_id.data() + corner, fs, n, h);
        load_rows(l.draw_id, ln, draw_id.data() + corner, fs, n, h);
        load_rows(l.barycentrics, 2 * ln, barycentrics.data() + 2 * corner, 2 * fs, 2 * n, h);
      }
    }
    // The resolve reads, per pixel the draw won, its triangle's index row and three vertex
    // rows: the caller's arrays, at random (out of cache and TLB for a large mesh). So
    // the index rows of the tile's triangles are prefetched before its rasterization, and
    // their vertex rows (the index rows by then in cache) after it. (The two walks over
    // the bins are written out: through one generic lambda taking the prefetch, GCC 12
    // emitted no prefetch at all.)
    const auto* index_rows = reinterpret_cast<const std::int32_t*>(c.triangles.data());
    const std::size_t index_stride = c.triangles.stride_bytes() / sizeof(std::int32_t);
    const bool resolves = c.attribute_count > 0;
    if (resolves)
      for (const Chunk& ch : chunks) {
        if (ch.bins.empty()) continue;
        const raster::TileBin& bin = ch.bins[std::size_t(tile)];
        for (std::size_t i = 0; i < bin.size(); ++i)
          __builtin_prefetch(index_rows + std::size_t(bin.data()[i].triangle_id) * index_stride);
      }
    std::uint64_t f = 0;
    for (const Chunk& ch : chunks) {
      if (ch.bins.empty() || ch.bins[std::size_t(tile)].empty()) continue;
      const raster::TileBin& bin = ch.bins[std::size_t(tile)];
#if GFXCORE_HAVE_AVX2
      if (isa >= Isa::avx2) {
        f += avx2::raster_tile(job, bin.data(), bin.size());
        continue;
      }
#endif
      f += scalar::raster_tile(job, bin.data(), bin.size());
    }
    (void)isa;
    fragments += f;
    if (resolves)
      for (const Chunk& ch : chunks) {
        if (ch.bins.empty()) continue;
        const raster::TileBin& bin = ch.bins[std::size_t(tile)];
        for (std::size_t i = 0; i < bin.size(); ++i) {
          const std::int32_t* t = index_rows + std::size_t(bin.data()[i].triangle_id) * index_stride;
          for (int k = 0; k < 3; ++k) __builtin_prefetch(c.attributes + std::size_t(t[k]) * c.attribute_stride);
        }
      }
    if (shading) shade_tile(c, job, slot, *shading);
    else resolve_tile(c, job);
    if (local) {
      const raster::VisibilityView& l = job.pixels;
      const std::size_t n = std::size_t(w), ln = l.stride, fs = std::size_t(width);
      stream_rows(depth.data() + corner, fs, l.depth, ln, n, h);
      stream_rows(triangle_id.data() + corner, fs, l.triangle_id, ln, n, h);
      stream_rows(draw_id.data() + corner, fs, l.draw_id, ln, n, h);
      stream_rows(barycentrics.data() + 2 * corner, 2 * fs, l.barycentrics, 2 * ln, 2 * n, h);
      _mm_sfence();  // the streamed rows are visible before the pass's join
    }
    tile_state[std::size_t(tile)] = TileState::drawn;
  });
  return fragments.load();
}

DrawStats Rasterizer::draw(const DrawCall& call) {
  Impl& s = *m_impl;
  std::lock_guard<std::mutex> lock(s.mutex);
  s.validate(call);
  // The positions' finiteness is checked by the vertex stage; until it has passed,
  // nothing of the rasterizer's state changes.
  bool finite = true;
  if (!call.triangles.empty()) s.arena.execute([&] { finite = s.vertex_stage(call); });
  if (!finite) {
    const bool object = !call.positions.empty();
    s.validate_vertices(call, object, object ? call.positions.size() : call.clip_positions.size());
  }
  // So are the indices, by setup (its bins are scratch until the tile pass), which copies
  // them: from here on the draw reads the copy.
  DrawCall copied = call;
  if (!call.triangles.empty()) {
    s.arena.execute([&] { s.setup(call); });
    copied.triangles = {s.indices.data(), call.triangles.size()};
    for (const Chunk& ch : s.chunks)
      if (ch.counts.bad_index) s.validate_indices(copied, s.verts.size());  // (verts: one per vertex)
    s.check_large_indices(copied);
  }
  // A shaded draw's textures are checked (ShadeTextures throws) before anything changes.
  std::optional<shading::detail::ShadeTextures> textures;
  std::optional<Encoder> encoder;
  if (call.shade) {
    textures.emplace(*call.shade);
    encoder.emplace(call.shade->tone_map, call.shade->transfer);
  }
  if (call.attribute_count > 0 && s.attribute_channels == 0 && !call.shade) {
    const std::size_t n = s.depth.size() * call.attribute_count, tiles = std::size_t(s.tiles_x) * s.tiles_y;
    const bool reuse = s.spare_attributes && s.spare_channels == call.attribute_count;
    s.attributes = reuse ? std::move(s.spare_attributes) : std::shared_ptr<float[]>(new float[n + shading::detail::kAttributePad]());
    s.attribute_stale.assign(tiles, reuse ? 1 : 0);
    s.spare_attributes.reset();
    s.attribute_channels = call.attribute_count;
  }
  if (call.shade) {  // what the shaded draw writes into, before any state changes
    const std::size_t n = s.depth.size();
    s.hdr.resize(3 * n);
    s.color.resize(4 * n);
    if (!call.triangles.empty())
      for (LocalTile& t : s.local_tiles) t.attribute_rows(call.attribute_count);
  }
  check_cancel(call.cancel, "draw");
  DrawStats stats;
  stats.triangles_in = call.triangles.size();
  const std::int32_t draw = s.draws++;
  if (call.shade && !s.frame_shaded) s.frame_output = *call.shade;
  s.frame_shaded = call.shade != nullptr;
  std::optional<shading::detail::ShadeJob> shading;
  if (call.shade)  // (the planes are the tile's, filled in per tile: Impl::shade_tile, shade_background)
    shading = shading::detail::ShadeJob{s.width, s.height, nullptr, {}, nullptr, {}, call.attribute_count, kTileSize,
                                        draw, call.shade, s.hdr.data(), s.color.data(), &*encoder, &*textures};
  if (call.triangles.empty()) {  // (setup did not run: its bins are an earlier draw's)
    if (shading)
      s.arena.execute([&] {
        tbb::parallel_for(0, s.tiles_x * s.tiles_y, [&](int tile) { s.shade_background(tile, *shading); });
      });
    return stats;
  }
  s.arena.execute([&] { stats.fragments = s.tile_pass(copied, draw, shading ? &*shading : nullptr); });
  for (const Chunk& ch : s.chunks) {
    stats.triangles_culled += ch.counts.culled;
    stats.triangles_clipped += ch.counts.clipped;
  }
  return stats;
}

}  // namespace gfxcore

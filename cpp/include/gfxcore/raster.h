// gfxcore/raster.h: the tiled edge-function rasterizer and its visibility buffer.
//
// Conventions (see gfxcore/math.h for the coordinate systems):
// - Input: positions in object space with an MVP, or homogeneous clip coordinates
//   (x, y, z, w) as a vertex shader outputs them. OpenGL clip space, -w <= x, y, z <= w.
// - Winding: counter-clockwise in NDC (y up) is front-facing. In gfxcore's screen space
//   (origin top-left, y down) a front face is therefore clockwise.
// - Snapping: screen positions are rounded to fixed point with kSubpixelBits = 8
//   fractional bits (1/256 px), to nearest with ties to even.
// - Coverage: a pixel is covered when its center (x + 0.5, y + 0.5) is inside the
//   snapped triangle. Edge functions are evaluated exactly in integers. A center exactly
//   on an edge is covered only if the edge is a top edge (horizontal, interior below it)
//   or a left edge (interior to its right): the top-left rule of Direct3D, in this
//   y-down screen space. Shared edges are therefore covered exactly once. Triangles
//   whose snapped area is zero draw nothing.
// - Depth: the stored depth (z_ndc + 1) / 2 is affine in screen space. Each triangle's
//   plane is derived in double precision from its three homogeneous vertices (no
//   division by w), rounded to float once as depth(px, py) = z0 + zy * fy + zx * fx with
//   fx, fy the pixel's offsets from the triangle's first covered pixel, evaluated in float
//   in exactly that order, then clamped to [0, 1]. DepthTest::less passes when the new
//   depth is < the stored one (greater: >, reversed-Z); passing fragments write depth,
//   triangle id and draw id. DepthTest::off passes every fragment and still writes.
//   Within a draw, triangles are drawn in index order, so ties go to the earlier one.
// - Clipping: triangles crossing the near or far plane, or leaving the guard band
//   (|x|, |y| <= kGuardBandPixels in screen space), are clipped in homogeneous
//   coordinates (Sutherland-Hodgman) and drawn as a fan. No vertex with w <= 0 is divided.
// - Barycentrics and attributes are perspective-correct and refer to the original
//   triangle, also where it was clipped: (b1, b2) are the weights of its second and third
//   vertex (b0 = 1 - b1 - b2), as in ray tracing's (u, v).
// Thread safety (gfxcore/threads.h): every method may be called from any thread; calls
// are serialized by an internal lock (a second caller waits; width, height and threads
// are constant and never wait). The buffer pointers alias the live buffers: what is read
// through them while another thread draws or clears is that draw's work in progress. Work
// inside a call runs on the rasterizer's own thread pool (threads: 0 for every core, at
// most kMaxThreads); results are identical for any thread count. A draw reads the
// caller's arrays during the call; it copies the indices as it first reads them, so a
// caller rewriting its arrays meanwhile gets an error or some mix of old and new
// triangles, never an access outside the arrays.
#pragma once

#include <gfxcore/export.h>
#include <gfxcore/material.h>
#include <gfxcore/math.h>
#include <gfxcore/shading.h>
#include <gfxcore/threads.h>
#include <gfxcore/view.h>

#include <cstddef>
#include <cstdint>
#include <memory>

namespace gfxcore {

class Texture;
struct ShadeParams;

// Fixed-point precision of snapped screen positions: 1/256 pixel.
inline constexpr int kSubpixelBits = 8;
// Screen positions (pixels) beyond this magnitude are clipped away before snapping. With
// 8 subpixel bits, edge deltas then stay below 2^23 and every in-block edge value fits
// in 32 bits (see cpp/src/raster/setup.h for the derivation).
inline constexpr int kGuardBandPixels = 1 << 14;
// Largest framebuffer side.
inline constexpr int kMaxFramebufferSize = 8192;

enum class CullMode { none, back, front };
enum class DepthTest { less, greater, off };

// Homogeneous clip-space position, as a vertex shader outputs it.
struct ClipPoint {
  float x, y, z, w;
};

struct Triangle {
  std::uint32_t v[3];
};

// One draw call. Exactly one of `positions` (object space, needs `mvp`) and
// `clip_positions` (homogeneous; `mvp` optional, applied when given) is non-empty.
// Every index must be < the number of vertices; positions must be finite. `attributes`
// holds `attribute_count` floats per vertex (row stride `attribute_stride` floats), or is
// null. All views are read during the call only.
struct DrawCall {
  StridedView<const Point3f> positions;
  StridedView<const ClipPoint> clip_positions;
  const Mat4* mvp = nullptr;
  StridedView<const Triangle> triangles;
  const float* attributes = nullptr;
  std::size_t attribute_count = 0;
  std::size_t attribute_stride = 0;
  CullMode cull = CullMode::back;
  DepthTest depth_test = DepthTest::less;
  // Optional: shade as the draw goes (read during the call only). Each tile is shaded
  // right after it is rasterized, from this draw's attributes interpolated in cache: the
  // pixels this draw won are lit as shade() lights them, the pixels no draw has covered
  // get the background, and the others keep their hdr and color, so that after several
  // shaded draws (each with its own material) every pixel holds its visible draw's
  // shading. The attribute buffer is not written. Either every draw since clear() is
  // shaded or none is (and shade() then is not called); the background, exposure,
  // tone_map and transfer, which reach every uncovered pixel, are the frame's: those of
  // its first shaded draw, which the others must repeat. hdr and color are bit for bit
  // those of the same draws without shading followed by shade() with the same parameters,
  // except for textured pixels whose quad neighbour a later draw covered (the texture
  // derivatives see the neighbour as it was when the pixel was shaded).
  const ShadeParams* shade = nullptr;
  // Optional: checked between batches of setup and before each tile. Cancelled before the
  // tile pass, the draw changes nothing; during it, the tiles already drawn keep this
  // draw's pixels (and draw_count counts it), the others do not: clear() before relying
  // on the buffers.
  const CancelToken* cancel = nullptr;
};

// What a draw did, for statistics and benchmarks.
struct DrawStats {
  std::uint64_t triangles_in = 0;      // triangles submitted
  std::uint64_t triangles_culled = 0;  // back/front-face culled, zero-area or outside
  std::uint64_t triangles_clipped = 0; // triangles that went through the clipper
  std::uint64_t fragments = 0;         // fragments that passed the depth test
};

// How the shading pass lights a pixel: the seed's Lambert, or the metal-rough BRDF.
enum class ShadingModel { lambert, metal_rough };

// The shading pass over the visibility buffer: which attribute channels hold what, the
// camera, lights and output encoding. normal_channel and position_channel are required
// (3 channels each); uv_channel (2 channels) only with textures.
struct ShadeParams {
  int normal_channel = -1, position_channel = -1, uv_channel = -1;
  Point3f eye{0, 0, 0};
  ShadingModel model = ShadingModel::metal_rough;
  // The one material description (gfxcore/material.h), of which this pass reads the RGB of
  // base_color, metallic, roughness and the base color and metallic-roughness textures
  // (sampled trilinearly at uv_channel, whatever their texcoord; values multiply the
  // factors); the other fields are for the renderers. Defaults to the seed's material
  // (base 0.8, metallic 0, roughness 0.5), not glTF's.
  Material material = [] {
    Material m;
    m.base_color = {0.8f, 0.8f, 0.8f, 1.0f};
    m.metallic = 0.0f;
    m.roughness = 0.5f;
    return m;
  }();
  // The table the material's TextureRefs index (read during the call only).
  const Texture* const* textures = nullptr;
  std::size_t texture_count = 0;
  // Point lights with Light::Falloff::none, and directional lights: their radiance
  // color * intensity arrives unattenuated, as in the seed's shader; range is not read.
  // Spot lights and point lights falling off as 1 / d^2 throw std::invalid_argument.
  const Light* lights = nullptr;
  std::size_t light_count = 0;
  Vector3f ambient{0, 0, 0};      // ambient radiance, times the base color
  Vector3f background{0, 0, 0};   // linear RGB where nothing was drawn (alpha 0 there)
  float exposure = 0.0f;          // EV: hdr is scaled by 2^exposure before tone mapping
  ToneMap tone_map = ToneMap::reinhard;
  Transfer transfer = Transfer::srgb;
};

// A framebuffer with a visibility buffer: depth, draw id and triangle id per pixel, and
// the perspective-correct barycentrics and attributes resolved from them. Buffers are
// row-major (height, width[, channels]), contiguous, owned by the rasterizer; pointers
// stay valid for its lifetime (the attribute buffer until its channel count changes).
class GFXCORE_API Rasterizer {
 public:
  // 1 <= width, height <= kMaxFramebufferSize; threads = 0 uses every core, otherwise
  // 1..kMaxThreads (std::invalid_argument).
  Rasterizer(int width, int height, int threads = 0);
  ~Rasterizer();
  Rasterizer(Rasterizer&&) noexcept;
  Rasterizer& operator=(Rasterizer&&) noexcept;
  Rasterizer(const Rasterizer&) = delete;
  Rasterizer& operator=(const Rasterizer&) = delete;

  // Resets depth to `depth`, ids to -1, barycentrics and attributes to 0, and the draw
  // counter to 0. The attribute channel count is fixed again by the next draw with
  // attributes. The writes are deferred (a fast clear): the next draw writes the clear
  // values of the tiles it reaches along with its own pixels, and the next call of an
  // accessor below or of shade() writes the rest. A pointer taken before clear() thus
  // reads the cleared values only after such a call; while a view_token() is held,
  // clear() writes every buffer at once instead (the Python binding's arrays hold one).
  void clear(float depth = 1.0f);
  // Rasterizes one draw; draws accumulate until clear(). Throws std::invalid_argument
  // (bad sizes, non-finite positions, a channel count that differs from earlier unshaded
  // draws since clear, shade parameters that do not fit the draw's attributes, a shaded
  // and an unshaded draw since clear, a shaded draw whose background, exposure, tone map
  // or transfer differ from the first shaded draw's since clear) or std::out_of_range (an
  // index >= the vertex count); nothing is drawn then. Throws Cancelled (DrawCall::cancel).
  DrawStats draw(const DrawCall& call);

  int width() const;
  int height() const;
  int threads() const;
  int draw_count() const;               // draws since clear()
  std::size_t attribute_channels() const;

  const float* depth() const;           // (H, W)
  const std::int32_t* draw_id() const;  // (H, W), -1 where nothing was drawn
  const std::int32_t* triangle_id() const;  // (H, W), -1 where nothing was drawn
  const float* barycentrics() const;    // (H, W, 2)
  // (H, W, attribute_channels()); shared so that a view can keep an old buffer alive.
  // `channels`, when given, receives attribute_channels() as of the same moment (another
  // thread's draw or clear may change it between two calls).
  std::shared_ptr<const float[]> attributes(std::size_t* channels = nullptr) const;
  // While a copy of this token lives, clear() writes the buffers at once (see clear()).
  std::shared_ptr<const void> view_token() const;

  // Shades every pixel once from the visibility buffer (per covered pixel: the seed's
  // metal-rough shader, (diffuse + specular) * radiance * n.l summed over the lights, plus
  // ambient * base color; or Lambert), into hdr (linear, after exposure) and color
  // (tone-mapped, encoded, alpha 255 where covered). Quad neighbours for texture
  // derivatives are looked up inside the pixel's 128 x 128 tile. Throws
  // std::invalid_argument when a channel is missing or out of range, or when the draws
  // since clear() were shaded draws (DrawCall::shade).
  void shade(const ShadeParams& params);
  const float* hdr() const;            // (H, W, 3), null before the first shade() or shaded draw
  const std::uint8_t* color() const;   // (H, W, 4), null before the first shade() or shaded draw

  struct Impl;

 private:
  std::unique_ptr<Impl> m_impl;
};

}  // namespace gfxcore

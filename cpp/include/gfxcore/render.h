// gfxcore/render.h: the three renderers of a RenderScene (gfxcore/scene_desc.h): raster,
// raytrace (Whitted) and hybrid.
//
// Conventions: those of gfxcore/scene_desc.h (world space right-handed and y-up, cameras
// looking down their -z axis, glTF materials, KHR_lights_punctual lights) and of the
// output encoding (gfxcore/shading.h: linear radiance, tone map, transfer, 8-bit codes).
// The renderers shade point lights with 1 / d^2 falloff (Light::Falloff::inverse_square)
// and directional lights; range is not applied yet; RenderScene::validate rejects the
// other lights.
// Thread safety (gfxcore/threads.h): see Renderer below; the scene is copied in.
#pragma once

#include <gfxcore/export.h>
#include <gfxcore/math.h>
#include <gfxcore/raster.h>
#include <gfxcore/scene.h>
#include <gfxcore/scene_desc.h>
#include <gfxcore/shading.h>

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace gfxcore {

// ---------------------------------------------------------------------------------------
// Renderers. All three shade with the same function (the metal-rough BRDF of gfxcore/shading.h
// per light, plus emission and an ambient term times base color and occlusion), so their
// images differ only where light transport does:
// - raster: primary visibility from the Rasterizer's visibility buffer, direct light without
//   shadows, no secondary rays. Alpha MASK and BLEND draw as opaque (the rasterizer has no
//   alpha test).
// - raytrace (Whitted): camera rays through pixel centers; a shadow ray per light (materials
//   with alpha or transmission attenuate it, opaque ones block it); a mirror reflection
//   for smooth surfaces (roughness <= kMirrorRoughness), weighted by Fresnel-Schlick; a
//   refraction for transmissive ones (Snell's law, total internal reflection, the exact
//   dielectric Fresnel weight); alpha MASK and BLEND continue the ray; up to max_depth
//   bounces, and paths whose throughput falls below kMinPathWeight are not traced.
//   Camera rays skip back faces of single-sided materials, as rasterization culls them;
//   secondary and shadow rays see both sides (a culled surface still casts shadows).
// - hybrid: primary visibility rasterized, then everything else ray traced from the hit
//   points reconstructed from the visibility buffer (triangle, barycentrics).
// Secondary ray origins are offset along the geometric normal by a few float ulps of the
// hit point's coordinates (so no surface shadows or reflects itself at any scale).
// Texture level of detail: camera-ray hits use ray differentials to the neighbouring
// pixels (the same derivatives rasterization would give), secondary hits a ray cone.
enum class RenderMode { raster, raytrace, hybrid };
GFXCORE_API const char* render_mode_name(RenderMode m) noexcept;
// Inverse of render_mode_name; throws std::invalid_argument naming the accepted values.
GFXCORE_API RenderMode parse_render_mode(const char* name);

inline constexpr float kMirrorRoughness = 0.1f;
inline constexpr float kMinPathWeight = 1e-3f;

struct RenderOptions {
  int width = 1280, height = 720;         // 1 .. kMaxFramebufferSize
  RenderMode mode = RenderMode::hybrid;
  int max_depth = 6;                      // secondary bounces (reflection, refraction) per path
  bool shadows = true;                    // ray-traced modes
  int anisotropy = 8;                     // texture filtering: 1 trilinear, up to 16 anisotropic
  int supersample = 1;                    // 1..4: s x s samples per pixel (box-filtered)
  std::array<float, 3> background{0.02f, 0.02f, 0.025f};  // radiance of rays leaving the scene
  std::array<float, 3> ambient{0.03f, 0.03f, 0.03f};      // irradiance-like term times base color
  float exposure = 0.0f;                  // EV
  ToneMap tone_map = ToneMap::reinhard;
  Transfer transfer = Transfer::srgb;
  // Called on the calling thread with the fraction done (0..1), between bands of rows.
  std::function<void(double)> progress;
  // Optional: checked by the draws, the ray queries and the shading between chunks of
  // work; render() then throws Cancelled (the renderer stays usable).
  const CancelToken* cancel = nullptr;
};

struct RenderStats {
  double seconds = 0;          // the whole frame
  double raster_seconds = 0;   // rasterization (raster, hybrid)
  double trace_seconds = 0;    // inside intersect / occluded
  double shade_seconds = 0;    // surface reconstruction, shading, ray generation, encoding
  std::uint64_t primary_rays = 0, shadow_rays = 0, secondary_rays = 0;
  std::uint64_t triangles_drawn = 0;   // rasterized (instances times triangles)
  std::uint64_t pixels_covered = 0;    // pixels whose camera ray / fragment hit a surface
  std::uint64_t rays() const { return primary_rays + shadow_rays + secondary_rays; }
};

struct Frame {
  int width = 0, height = 0;
  std::vector<std::uint8_t> color;  // (H, W, 3) tone-mapped and encoded
  std::vector<float> hdr;           // (H, W, 3) linear radiance after exposure
  std::vector<std::int32_t> instance;  // (H, W) instance seen by the camera, -1: none
  std::vector<std::int32_t> triangle;  // (H, W) its triangle, -1: none
  RenderStats stats;
};

// A camera that frames the scene's bounds from the front (+z), slightly above, with a 45
// degree vertical field of view.
GFXCORE_API Camera default_camera(const RenderScene& scene);

class RendererImpl;

// Builds the acceleration structure of a scene once and renders frames of it. The renderer
// keeps its own copy of the scene (pass an rvalue to move it in instead), so later changes
// to the caller's scene do not reach it. Thread safety: render() calls are serialized (a
// second caller waits); the other accessors are constant.
class GFXCORE_API Renderer {
 public:
  // Throws std::invalid_argument when the scene is inconsistent (RenderScene::validate)
  // or draws nothing, for threads outside 0..kMaxThreads, and what Scene throws for the
  // backend. The copy of `scene` is made by the caller, on its thread, before anything
  // else: no other thread may mutate the scene during that copy.
  explicit Renderer(RenderScene scene, Backend backend = Backend::native, int threads = 0);
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Throws std::invalid_argument for bad options or a bad camera.
  Frame render(const Camera& camera, const RenderOptions& options) const;

  double build_seconds() const;        // building the acceleration structure
  std::uint64_t triangle_count() const;  // triangles drawn per frame (over all instances)
  Backend backend() const;
  int threads() const;

 private:
  std::unique_ptr<RendererImpl> m_impl;
};

}  // namespace gfxcore

// gfxcore/render.h: renderable scenes (meshes, materials, textures, instances, lights,
// cameras) and the three renderers that draw them: raster, raytrace (Whitted) and hybrid.
//
// Conventions:
// - World space is right-handed and y-up (glTF, OpenGL); a camera looks down its -z axis.
// - A RenderScene is plain data. Meshes hold triangles with per-vertex attributes and one
//   material; an Instance places a mesh by an affine object-to-world matrix (row-major,
//   column vectors, gfxcore/math.h), and many instances may share one mesh. A mesh with
//   no instance is not drawn (unlike gfxcore::Scene, the render scene says explicitly what
//   is drawn; load_gltf makes one instance per node that references a mesh).
// - Materials follow glTF 2.0's metallic-roughness model: factors multiply textures;
//   base color and emissive textures are sRGB-encoded (decoded to linear when the texture
//   is made), metallic-roughness textures hold roughness in G and metalness in B, normal
//   maps are tangent space. Texture coordinates: v = 0 is the image's first row (glTF).
// - Lights follow KHR_lights_punctual: a point light's intensity is in candela, so its
//   irradiance falls off as 1 / d^2; a directional light's is in lux. Colors are linear.
// - Cameras: camera_to_world places the camera; perspective (vertical field of view) or
//   orthographic (half extents xmag, ymag). aspect 0 means "the image's aspect ratio".
// Thread safety (gfxcore/threads.h): a RenderScene is plain data, not synchronized: it must
// not be mutated while another thread reads it (copies it into a Renderer, say). In Python
// its mutators hold the GIL, and gfxcore.Renderer copies it under the GIL.
#pragma once

#include <gfxcore/export.h>
#include <gfxcore/math.h>
#include <gfxcore/raster.h>
#include <gfxcore/scene.h>
#include <gfxcore/texture.h>

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace gfxcore {

// A texture as a material uses it: which texture of the scene, which uv set, and how a
// sampler filters it (glTF's magFilter NEAREST gives `nearest`; mipmapped minification
// otherwise gives trilinear).
struct TextureRef {
  std::int32_t texture = -1;  // index into RenderScene::textures, -1: none
  std::int32_t texcoord = 0;  // 0: Mesh::uv0, 1: Mesh::uv1
  bool valid() const { return texture >= 0; }
};

enum class AlphaMode { opaque, mask, blend };

struct SurfaceMaterial {
  std::string name;
  std::array<float, 4> base_color{1, 1, 1, 1};  // linear RGBA factor
  TextureRef base_color_texture;                // sRGB RGB(A)
  float metallic = 1.0f, roughness = 1.0f;      // glTF's defaults
  TextureRef metallic_roughness_texture;        // G roughness, B metalness
  std::array<float, 3> emissive{0, 0, 0};       // linear RGB factor
  TextureRef emissive_texture;                  // sRGB RGB
  TextureRef normal_texture;                    // tangent space, linear
  float normal_scale = 1.0f;
  TextureRef occlusion_texture;                 // R channel, linear
  float occlusion_strength = 1.0f;
  AlphaMode alpha_mode = AlphaMode::opaque;
  float alpha_cutoff = 0.5f;
  bool double_sided = false;
  bool unlit = false;             // KHR_materials_unlit: base color only
  float transmission = 0.0f;      // KHR_materials_transmission: 1 is clear glass
  float ior = 1.5f;               // KHR_materials_ior
};

// The ranges of a material's factors, glTF's and the same for every way in (loaders,
// add_material, validate): base color, metallic, roughness, transmission and occlusion
// strength in [0, 1]; emissive finite and >= 0; ior finite and >= 1; normal scale and alpha
// cutoff finite. Returns the first factor out of range with its value, or "" when none is.
GFXCORE_API std::string material_problem(const SurfaceMaterial& m);

struct SceneTexture {
  std::string name;
  std::shared_ptr<const Texture> texture;
  bool nearest = false;  // magnification filter NEAREST (sampled without filtering)
};

// One triangle mesh with one material. Attribute arrays are empty or hold one entry per
// position. Missing normals are computed by the renderers (flat, per triangle).
struct Mesh {
  std::string name;
  std::vector<Point3f> positions;
  std::vector<Vector3f> normals;
  std::vector<std::array<float, 4>> tangents;  // xyz tangent, w = bitangent sign
  std::vector<Vec2f> uv0, uv1;
  std::vector<std::array<float, 4>> colors;    // COLOR_0, linear RGBA (multiplies base color)
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::int32_t material = -1;  // index into RenderScene::materials, -1: the default material
};

struct Instance {
  std::uint32_t mesh = 0;
  Mat4 transform = Mat4::identity();  // object to world
  std::string name;
};

struct SceneLight {
  enum class Type { point, directional };
  Type type = Type::directional;
  Point3f position{0, 0, 0};         // point lights
  Vector3f direction{0, 0, -1};      // directional lights: the direction light travels
  std::array<float, 3> color{1, 1, 1};
  float intensity = 1.0f;            // candela (point) or lux (directional)
  std::string name;
};

struct Camera {
  enum class Type { perspective, orthographic };
  Type type = Type::perspective;
  Mat4 camera_to_world = Mat4::identity();
  double yfov_deg = 45.0;                 // perspective
  double xmag = 1.0, ymag = 1.0;          // orthographic half extents
  double aspect = 0.0;                    // width / height; 0: the image's
  double znear = 0.01;
  double zfar = std::numeric_limits<double>::infinity();  // perspective may be infinite
  std::string name;
};

struct RenderScene {
  std::vector<Mesh> meshes;
  std::vector<SurfaceMaterial> materials;
  std::vector<SceneTexture> textures;
  std::vector<Instance> instances;
  std::vector<SceneLight> lights;
  std::vector<Camera> cameras;
  std::string source;  // the file it was loaded from, if any
  // What a loader skipped or approximated (e.g. glTF point and line primitives, spot lights
  // loaded as point lights), one message each; collected, never printed.
  std::vector<std::string> warnings;

  // Axis-aligned world bounds of every instanced mesh: {min, max}; empty scenes give
  // min > max (+inf, -inf).
  GFXCORE_API std::array<Point3f, 2> bounds() const;
  // Throws std::invalid_argument naming the first inconsistency (attribute sizes, indices,
  // material / texture / mesh references out of range, non-finite data).
  GFXCORE_API void validate() const;
  // Appends every mesh, material, texture, instance, light and camera of `other`, placed
  // by `transform` (instances, lights and cameras are moved; indices are renumbered).
  // Returns the index of the first appended instance.
  GFXCORE_API std::uint32_t append(const RenderScene& other, const Mat4& transform = Mat4::identity());
};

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

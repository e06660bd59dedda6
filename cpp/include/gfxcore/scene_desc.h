// gfxcore/scene_desc.h: the scene description every path reads: meshes, materials,
// textures, instances, lights and cameras, as data, with the builder that checks them.
// io (load_gltf) fills it, raster and the renderers (gfxcore/render.h) draw it.
//
// Conventions:
// - World space is right-handed and y-up (glTF, OpenGL); a camera looks down its -z axis.
// - Meshes hold triangles with per-vertex attributes and one material; an Instance places
//   a mesh by an affine object-to-world matrix (row-major, column vectors, gfxcore/math.h),
//   and many instances may share one mesh. A mesh with no instance is not drawn (unlike
//   gfxcore::Scene, the render scene says explicitly what is drawn; load_gltf makes one
//   instance per node that references a mesh).
// - Materials and lights are gfxcore/material.h's (glTF metallic-roughness,
//   KHR_lights_punctual); materials index RenderScene::textures.
// - Cameras: camera_to_world places the camera; perspective (vertical field of view) or
//   orthographic (half extents xmag, ymag). aspect 0 means "the image's aspect ratio".
// - Building: the add_* methods check what they add against the scene so far and append
//   it, or throw and leave the scene unchanged. validate() checks a scene assembled by
//   hand (the vectors are public) with the same rules, except the ranges of material
//   factors, which only add_material enforces (files may hold slightly out-of-range ones).
// Thread safety (gfxcore/threads.h): a RenderScene is plain data, not synchronized: it must
// not be mutated while another thread reads it (copies it into a Renderer, say). In Python
// its mutators hold the GIL, and gfxcore.Renderer copies it under the GIL.
#pragma once

#include <gfxcore/export.h>
#include <gfxcore/material.h>
#include <gfxcore/math.h>
#include <gfxcore/texture.h>

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace gfxcore {

// A texture of a scene and how a sampler filters it (glTF's magFilter NEAREST gives
// `nearest`; mipmapped minification otherwise gives trilinear).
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

  // Throws std::invalid_argument naming the bad parameter: perspective needs
  // 0 < yfov < 180 degrees and znear > 0; both need znear < zfar and a finite aspect >= 0;
  // orthographic needs finite non-zero xmag and ymag and a finite zfar.
  GFXCORE_API void check() const;
};
// "perspective", "orthographic"; parse_camera_type throws std::invalid_argument.
GFXCORE_API const char* camera_type_name(Camera::Type t) noexcept;
GFXCORE_API Camera::Type parse_camera_type(const char* name);

// The ranges glTF gives a material's factors, the same for every way in (loaders,
// add_material): base color, metallic, roughness, transmission and occlusion strength in
// [0, 1]; emissive finite and >= 0; ior finite and >= 1; normal scale and alpha cutoff
// finite. Returns the first factor out of range with its value, or "" when none is.
GFXCORE_API std::string material_problem(const Material& m);

struct RenderScene {
  std::vector<Mesh> meshes;
  std::vector<Material> materials;
  std::vector<SceneTexture> textures;
  std::vector<Instance> instances;
  std::vector<Light> lights;
  std::vector<Camera> cameras;
  std::string source;  // the file it was loaded from, if any
  // What a loader skipped or approximated (e.g. glTF point and line primitives, spot lights
  // loaded as point lights), one message each; collected, never printed.
  std::vector<std::string> warnings;

  // Builder: each checks its argument against the scene so far (the indices it refers to
  // exist, sizes agree, data is finite and in range) and returns the new element's index;
  // on error it throws and the scene is unchanged. Messages start with the method's name
  // and name the bad value. std::out_of_range for an index that does not exist (a
  // triangle's vertex, a mesh's material, a material's texture, an instance's mesh),
  // std::invalid_argument for everything else. Cost: linear in the added element.
  // - add_mesh: positions and triangles non-empty, attribute sizes equal to positions'.
  // - add_material: metallic, roughness, transmission, occlusion_strength and base_color
  //   in [0, 1], emissive >= 0, ior >= 1, everything finite.
  // - add_texture: a non-null texture.
  // - add_instance: an affine, invertible, finite transform.
  // - add_light: point or directional, falling off as 1 / d^2 (what the renderers shade),
  //   color and intensity finite and >= 0, a non-zero direction (stored as given: the
  //   renderers normalize it).
  // - add_camera: Camera::check().
  GFXCORE_API std::uint32_t add_mesh(Mesh mesh);
  GFXCORE_API std::uint32_t add_material(Material material);
  GFXCORE_API std::uint32_t add_texture(SceneTexture texture);
  GFXCORE_API std::uint32_t add_instance(Instance instance);
  GFXCORE_API std::uint32_t add_light(Light light);
  GFXCORE_API std::uint32_t add_camera(Camera camera);

  // Axis-aligned world bounds of every instanced mesh: {min, max}; empty scenes give
  // min > max (+inf, -inf).
  GFXCORE_API std::array<Point3f, 2> bounds() const;
  // Throws std::invalid_argument naming the first inconsistency (attribute sizes, indices,
  // material / texture / mesh references out of range, non-finite data, lights the
  // renderers cannot shade).
  GFXCORE_API void validate() const;
  // Appends every mesh, material, texture, instance, light and camera of `other`, placed
  // by `transform` (instances, lights and cameras are moved; indices are renumbered).
  // Returns the index of the first appended instance.
  GFXCORE_API std::uint32_t append(const RenderScene& other, const Mat4& transform = Mat4::identity());
};

}  // namespace gfxcore

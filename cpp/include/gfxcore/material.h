// gfxcore/material.h: what shading reads: the glTF metallic-roughness material and the
// KHR_lights_punctual light (data only; the shading module owns them, raster and the
// renderers read them, gfxcore/scene_desc.h collects them into scenes).
//
// Conventions:
// - Colors are linear RGB(A). Materials follow glTF 2.0's metallic-roughness model:
//   factors multiply textures; base color and emissive textures are sRGB-encoded (decoded
//   to linear when the Texture is made), metallic-roughness textures hold roughness in G
//   and metalness in B, normal maps are tangent space, occlusion is in R. A material names
//   its textures by index (TextureRef) into a table its user supplies (RenderScene::textures,
//   ShadeParams::textures). Texture coordinates: v = 0 is the image's first row (glTF).
// - Lights follow KHR_lights_punctual: positions and directions in world space (the space
//   of the shaded points); a point or spot light's intensity is in candela, so that its
//   irradiance falls off as 1 / d^2; a directional light's is in lux. `falloff` none gives
//   the unattenuated radiance color * intensity instead (the raster shading pass's model,
//   ShadeParams). Not every path reads every field yet: each path's header says which, and
//   a path rejects the lights it cannot shade (std::invalid_argument) rather than
//   approximating them silently.
// Thread safety: plain data, not synchronized (gfxcore/threads.h).
#pragma once

#include <gfxcore/export.h>
#include <gfxcore/math.h>

#include <array>
#include <cstdint>
#include <limits>
#include <string>

namespace gfxcore {

// A texture as a material uses it: which texture of the table, which uv set.
struct TextureRef {
  std::int32_t texture = -1;  // index into the texture table, -1: none
  std::int32_t texcoord = 0;  // 0: Mesh::uv0, 1: Mesh::uv1
  bool valid() const { return texture >= 0; }
};

enum class AlphaMode { opaque, mask, blend };
// "opaque", "mask", "blend"; parse_alpha_mode throws std::invalid_argument naming the
// accepted values and the bad one.
GFXCORE_API const char* alpha_mode_name(AlphaMode m) noexcept;
GFXCORE_API AlphaMode parse_alpha_mode(const char* name);

// The glTF 2.0 metallic-roughness material with KHR_materials_unlit, _transmission, _ior
// and _emissive_strength (folded into emissive). Defaults are glTF's.
struct Material {
  std::string name;
  std::array<float, 4> base_color{1, 1, 1, 1};  // linear RGBA factor
  TextureRef base_color_texture;                // sRGB RGB(A)
  float metallic = 1.0f, roughness = 1.0f;      // perceptual roughness (alpha = roughness^2)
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

// A KHR_lights_punctual light.
struct Light {
  enum class Type { point, spot, directional };
  enum class Falloff { inverse_square, none };
  Type type = Type::directional;
  Point3f position{0, 0, 0};       // point and spot lights
  Vector3f direction{0, 0, -1};    // spot and directional lights: the direction light travels
  std::array<float, 3> color{1, 1, 1};
  float intensity = 1.0f;          // candela (point, spot) or lux (directional)
  // Distance beyond which a point or spot light is off (KHR_lights_punctual's range);
  // infinity: no cutoff.
  float range = std::numeric_limits<float>::infinity();
  float inner_cone_angle = 0.0f;          // spot: radians from the axis, full intensity inside
  float outer_cone_angle = float(kPi / 4);  // spot: no light outside (glTF's default)
  Falloff falloff = Falloff::inverse_square;
  std::string name;

  static Light point(Point3f position, std::array<float, 3> color, float intensity = 1.0f,
                     Falloff falloff = Falloff::inverse_square) {
    Light l;
    l.type = Type::point;
    l.position = position;
    l.color = color;
    l.intensity = intensity;
    l.falloff = falloff;
    return l;
  }
  static Light directional(Vector3f direction, std::array<float, 3> color, float intensity = 1.0f) {
    Light l;
    l.type = Type::directional;
    l.direction = direction;
    l.color = color;
    l.intensity = intensity;
    return l;
  }
};
// "point", "spot", "directional"; parse_light_type throws std::invalid_argument.
GFXCORE_API const char* light_type_name(Light::Type t) noexcept;
GFXCORE_API Light::Type parse_light_type(const char* name);

}  // namespace gfxcore

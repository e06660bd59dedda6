// The names of the material and light enums (gfxcore/material.h), parsed in this one place.
#include <gfxcore/material.h>

#include <stdexcept>
#include <string>

namespace gfxcore {

const char* alpha_mode_name(AlphaMode m) noexcept {
  return m == AlphaMode::opaque ? "opaque" : m == AlphaMode::mask ? "mask" : "blend";
}

AlphaMode parse_alpha_mode(const char* name) {
  const std::string s = name ? name : "";
  if (s == "opaque") return AlphaMode::opaque;
  if (s == "mask") return AlphaMode::mask;
  if (s == "blend") return AlphaMode::blend;
  throw std::invalid_argument("alpha_mode must be 'opaque', 'mask' or 'blend', got '" + s + "'");
}

const char* light_type_name(Light::Type t) noexcept {
  return t == Light::Type::point ? "point" : t == Light::Type::spot ? "spot" : "directional";
}

Light::Type parse_light_type(const char* name) {
  const std::string s = name ? name : "";
  if (s == "point") return Light::Type::point;
  if (s == "spot") return Light::Type::spot;
  if (s == "directional") return Light::Type::directional;
  throw std::invalid_argument("light type must be 'point', 'spot' or 'directional', got '" + s + "'");
}

}  // namespace gfxcore

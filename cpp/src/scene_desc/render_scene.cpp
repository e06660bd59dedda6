// RenderScene: the builder, the consistency check and world bounds (gfxcore/scene_desc.h).
// add_* and validate() share the per-element checks below, so a scene built either way
// obeys the same rules.
#include <gfxcore/scene_desc.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace gfxcore {
namespace {

// The caller's name ("RenderScene::validate", "RenderScene::add_mesh", ...) prefixes every
// message; add_* pass the index the element will get. A reference to something that does
// not exist is std::out_of_range from add_* and std::invalid_argument from validate(),
// whose callers (Renderer, load_gltf) report one kind of inconsistency.
struct Checker {
  const char* who;
  bool out_of_range = true;
  [[noreturn]] void invalid(const std::string& what) const { throw std::invalid_argument(std::string(who) + ": " + what); }
  [[noreturn]] void missing(const std::string& what) const {
    if (out_of_range) throw std::out_of_range(std::string(who) + ": " + what);
    invalid(what);
  }
};

bool finite(float x) { return std::isfinite(x); }
template <std::size_t N>
bool finite(const std::array<float, N>& a) {
  return std::all_of(a.begin(), a.end(), [](float x) { return std::isfinite(x); });
}
bool finite(const Mat4& m) {
  return std::all_of(m.m.begin(), m.m.end(), [](double x) { return std::isfinite(x); });
}

std::string mesh_label(std::size_t i, const Mesh& m) {
  return "mesh " + std::to_string(i) + (m.name.empty() ? std::string() : " '" + m.name + "'");
}

template <class T>
void check_attribute(const Checker& c, std::size_t i, const Mesh& m, const std::vector<T>& a, const char* name) {
  if (!a.empty() && a.size() != m.positions.size())
    c.invalid(mesh_label(i, m) + ": " + name + " has " + std::to_string(a.size()) + " entries for " +
            std::to_string(m.positions.size()) + " positions");
}

void check_mesh(const Checker& c, std::size_t i, const Mesh& m, std::size_t materials) {
  if (m.positions.empty() || m.triangles.empty()) c.invalid(mesh_label(i, m) + " has no positions or no triangles");
  check_attribute(c, i, m, m.normals, "normals");
  check_attribute(c, i, m, m.tangents, "tangents");
  check_attribute(c, i, m, m.uv0, "uv0");
  check_attribute(c, i, m, m.uv1, "uv1");
  check_attribute(c, i, m, m.colors, "colors");
  if (m.material < -1 || (m.material >= 0 && std::size_t(m.material) >= materials))
    c.missing(mesh_label(i, m) + ": material " + std::to_string(m.material) + " does not exist (the scene has " +
              std::to_string(materials) + "; -1 is the default material)");
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      if (m.triangles[t][k] >= m.positions.size())
        c.missing(mesh_label(i, m) + ": triangles[" + std::to_string(t) + ", " + std::to_string(k) + "] = " +
                  std::to_string(m.triangles[t][k]) + " is not a vertex index (there are " +
                  std::to_string(m.positions.size()) + " positions)");
  for (const Point3f& p : m.positions)
    if (!finite(p.x) || !finite(p.y) || !finite(p.z)) c.invalid(mesh_label(i, m) + ": non-finite position");
  for (const Vector3f& n : m.normals)
    if (!finite(n.x) || !finite(n.y) || !finite(n.z)) c.invalid(mesh_label(i, m) + ": non-finite normal");
  for (const auto& t : m.tangents)
    if (!finite(t)) c.invalid(mesh_label(i, m) + ": non-finite tangent");
  for (const auto* uv : {&m.uv0, &m.uv1})
    for (const Vec2f& p : *uv)
      if (!finite(p.x) || !finite(p.y)) c.invalid(mesh_label(i, m) + ": non-finite texture coordinate");
  for (const auto& col : m.colors)
    if (!finite(col)) c.invalid(mesh_label(i, m) + ": non-finite color");
}

std::string label(const char* what, std::size_t i, const std::string& name) {
  return std::string(what) + " " + std::to_string(i) + (name.empty() ? std::string() : " '" + name + "'");
}

void check_ref(const Checker& c, std::size_t i, const Material& m, const TextureRef& r, const char* slot,
               std::size_t textures) {
  if (r.texture < -1 || (r.texture >= 0 && std::size_t(r.texture) >= textures))
    c.missing(label("material", i, m.name) + ": " + slot + " = " + std::to_string(r.texture) +
              " is not a texture of the scene (it has " + std::to_string(textures) + ")");
  if (r.texture >= 0 && r.texcoord != 0 && r.texcoord != 1)
    c.invalid(label("material", i, m.name) + ": " + slot + " texcoord must be 0 or 1, got " +
              std::to_string(r.texcoord));
}

void check_material(const Checker& c, std::size_t i, const Material& m, std::size_t textures) {
  check_ref(c, i, m, m.base_color_texture, "base_color_texture", textures);
  check_ref(c, i, m, m.metallic_roughness_texture, "metallic_roughness_texture", textures);
  check_ref(c, i, m, m.emissive_texture, "emissive_texture", textures);
  check_ref(c, i, m, m.normal_texture, "normal_texture", textures);
  check_ref(c, i, m, m.occlusion_texture, "occlusion_texture", textures);
  const bool ok = finite(m.base_color) && finite(m.emissive) && finite(m.metallic) && finite(m.roughness) &&
                  finite(m.normal_scale) && finite(m.occlusion_strength) && finite(m.alpha_cutoff) &&
                  finite(m.transmission) && finite(m.ior);
  if (!ok) c.invalid(label("material", i, m.name) + ": non-finite factor");
}

// The ranges glTF gives the factors (add_material only: see gfxcore/scene_desc.h).
void check_material_ranges(const Checker& c, std::size_t i, const Material& m) {
  if (const std::string why = material_problem(m); !why.empty()) c.invalid(label("material", i, m.name) + ": " + why);
}

void check_instance(const Checker& c, std::size_t i, const Instance& inst, std::size_t meshes) {
  if (inst.mesh >= meshes)
    c.missing(label("instance", i, inst.name) + ": mesh " + std::to_string(inst.mesh) +
              " does not exist (the scene has " + std::to_string(meshes) + ")");
  if (!finite(inst.transform)) c.invalid(label("instance", i, inst.name) + ": non-finite transform");
  const Mat4& t = inst.transform;
  if (t(3, 0) != 0.0 || t(3, 1) != 0.0 || t(3, 2) != 0.0 || t(3, 3) != 1.0)
    c.invalid(label("instance", i, inst.name) + ": the transform is not affine (last row must be 0 0 0 1)");
  const double det = affine_determinant(t);
  if (det == 0.0 || !std::isfinite(det)) c.invalid(label("instance", i, inst.name) + ": the transform is singular");
}

void check_light(const Checker& c, std::size_t i, const Light& l) {
  const bool ok = finite(l.position.x) && finite(l.position.y) && finite(l.position.z) && finite(l.direction.x) &&
                  finite(l.direction.y) && finite(l.direction.z) && finite(l.color) && finite(l.intensity);
  if (!ok) c.invalid(label("light", i, l.name) + ": non-finite data");
  if (l.type == Light::Type::spot)
    c.invalid(label("light", i, l.name) + ": light type 'spot' is not rendered yet (point or directional)");
  if (l.type == Light::Type::point && l.falloff != Light::Falloff::inverse_square)
    c.invalid(label("light", i, l.name) + ": the renderers' point lights fall off as 1 / d^2 (Falloff::inverse_square)");
}

// add_light's stricter rules: no negative light, a usable direction.
void check_light_ranges(const Checker& c, std::size_t i, const Light& l) {
  for (float v : l.color)
    if (!(v >= 0.0f)) c.invalid(label("light", i, l.name) + ": color must be >= 0, got " + std::to_string(v));
  if (!(l.intensity >= 0.0f))
    c.invalid(label("light", i, l.name) + ": intensity must be >= 0, got " + std::to_string(l.intensity));
  if (l.type == Light::Type::directional && !(length(l.direction) > 0.0f))
    c.invalid(label("light", i, l.name) + ": direction must be non-zero");
}

}  // namespace

std::array<Point3f, 2> RenderScene::bounds() const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double lo[3] = {kInf, kInf, kInf}, hi[3] = {-kInf, -kInf, -kInf};
  for (const Instance& inst : instances) {
    if (inst.mesh >= meshes.size()) continue;  // validate() reports it
    const Mat4& t = inst.transform;
    for (const Point3f& p : meshes[inst.mesh].positions)
      for (int r = 0; r < 3; ++r) {
        const double w = t(r, 0) * p.x + t(r, 1) * p.y + t(r, 2) * p.z + t(r, 3);
        lo[r] = std::min(lo[r], w);
        hi[r] = std::max(hi[r], w);
      }
  }
  // Rounded outwards, so the float box contains every double-precision world point.
  auto down = [](double x) {
    const float f = float(x);
    return double(f) > x ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
  };
  auto up = [](double x) {
    const float f = float(x);
    return double(f) < x ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
  };
  return {Point3f{down(lo[0]), down(lo[1]), down(lo[2])}, Point3f{up(hi[0]), up(hi[1]), up(hi[2])}};
}

void Camera::check() const {
  const Checker c{"Camera"};
  if (!finite(camera_to_world)) c.invalid("non-finite camera_to_world");
  if (type == Type::perspective && !(yfov_deg > 0 && yfov_deg < 180))
    c.invalid("yfov must be in (0, 180) degrees, got " + std::to_string(yfov_deg));
  if (type == Type::perspective && !(znear > 0))
    c.invalid("a perspective camera needs znear > 0, got znear " + std::to_string(znear));
  if (!(znear < zfar) || std::isnan(znear))
    c.invalid("need znear < zfar, got znear " + std::to_string(znear) + ", zfar " + std::to_string(zfar));
  if (!std::isfinite(aspect) || aspect < 0)
    c.invalid("aspect must be finite and >= 0 (0: the image's), got " + std::to_string(aspect));
  if (type == Type::orthographic &&
      (!(xmag != 0 && std::isfinite(xmag)) || !(ymag != 0 && std::isfinite(ymag)) || !std::isfinite(zfar)))
    c.invalid("an orthographic camera needs finite non-zero xmag and ymag and a finite zfar");
}

const char* camera_type_name(Camera::Type t) noexcept {
  return t == Camera::Type::perspective ? "perspective" : "orthographic";
}

Camera::Type parse_camera_type(const char* name) {
  const std::string s = name ? name : "";
  if (s == "perspective") return Camera::Type::perspective;
  if (s == "orthographic") return Camera::Type::orthographic;
  throw std::invalid_argument("camera type must be 'perspective' or 'orthographic', got '" + s + "'");
}

std::string material_problem(const Material& m) {
  auto unit = [](float v) { return v >= 0.0f && v <= 1.0f; };
  auto named = [](const char* name, const char* rule, float v) {
    return std::string(name) + " must be " + rule + ", got " + std::to_string(v);
  };
  for (float c : m.base_color)
    if (!unit(c)) return named("base_color", "in [0, 1]", c);
  if (!unit(m.metallic)) return named("metallic", "in [0, 1]", m.metallic);
  if (!unit(m.roughness)) return named("roughness", "in [0, 1]", m.roughness);
  if (!unit(m.transmission)) return named("transmission", "in [0, 1]", m.transmission);
  if (!unit(m.occlusion_strength)) return named("occlusion_strength", "in [0, 1]", m.occlusion_strength);
  for (float e : m.emissive)
    if (!(e >= 0.0f) || !std::isfinite(e)) return named("emissive", "finite and >= 0", e);
  if (!(m.ior >= 1.0f) || !std::isfinite(m.ior)) return named("ior", "finite and >= 1", m.ior);
  if (!std::isfinite(m.normal_scale)) return named("normal_scale", "finite", m.normal_scale);
  if (!std::isfinite(m.alpha_cutoff)) return named("alpha_cutoff", "finite", m.alpha_cutoff);
  return "";
}

void RenderScene::validate() const {
  const Checker c{"RenderScene::validate", false};
  for (std::size_t i = 0; i < meshes.size(); ++i) check_mesh(c, i, meshes[i], materials.size());
  for (std::size_t i = 0; i < materials.size(); ++i) check_material(c, i, materials[i], textures.size());
  for (std::size_t i = 0; i < textures.size(); ++i)
    if (!textures[i].texture) c.invalid(label("texture", i, textures[i].name) + " is null");
  for (std::size_t i = 0; i < instances.size(); ++i) check_instance(c, i, instances[i], meshes.size());
  for (std::size_t i = 0; i < lights.size(); ++i) check_light(c, i, lights[i]);
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    try {
      cameras[i].check();
    } catch (const std::invalid_argument& e) {
      c.invalid(label("camera", i, cameras[i].name) + ": " + e.what());
    }
  }
}

std::uint32_t RenderScene::add_mesh(Mesh mesh) {
  check_mesh({"RenderScene::add_mesh"}, meshes.size(), mesh, materials.size());
  meshes.push_back(std::move(mesh));
  return static_cast<std::uint32_t>(meshes.size() - 1);
}

std::uint32_t RenderScene::add_material(Material material) {
  const Checker c{"RenderScene::add_material"};
  check_material(c, materials.size(), material, textures.size());
  check_material_ranges(c, materials.size(), material);
  materials.push_back(std::move(material));
  return static_cast<std::uint32_t>(materials.size() - 1);
}

std::uint32_t RenderScene::add_texture(SceneTexture texture) {
  if (!texture.texture) Checker{"RenderScene::add_texture"}.invalid(label("texture", textures.size(), texture.name) + " is null");
  textures.push_back(std::move(texture));
  return static_cast<std::uint32_t>(textures.size() - 1);
}

std::uint32_t RenderScene::add_instance(Instance instance) {
  check_instance({"RenderScene::add_instance"}, instances.size(), instance, meshes.size());
  instances.push_back(std::move(instance));
  return static_cast<std::uint32_t>(instances.size() - 1);
}

std::uint32_t RenderScene::add_light(Light light) {
  const Checker c{"RenderScene::add_light"};
  check_light(c, lights.size(), light);
  check_light_ranges(c, lights.size(), light);
  lights.push_back(std::move(light));
  return static_cast<std::uint32_t>(lights.size() - 1);
}

std::uint32_t RenderScene::add_camera(Camera camera) {
  camera.check();
  cameras.push_back(std::move(camera));
  return static_cast<std::uint32_t>(cameras.size() - 1);
}

std::uint32_t RenderScene::append(const RenderScene& other, const Mat4& transform) {
  const auto mesh0 = static_cast<std::uint32_t>(meshes.size());
  const auto material0 = static_cast<std::int32_t>(materials.size());
  const auto texture0 = static_cast<std::int32_t>(textures.size());
  const auto instance0 = static_cast<std::uint32_t>(instances.size());
  auto shift = [&](TextureRef r) {
    if (r.valid()) r.texture += texture0;
    return r;
  };
  for (const SceneTexture& t : other.textures) textures.push_back(t);
  for (Material m : other.materials) {
    m.base_color_texture = shift(m.base_color_texture);
    m.metallic_roughness_texture = shift(m.metallic_roughness_texture);
    m.emissive_texture = shift(m.emissive_texture);
    m.normal_texture = shift(m.normal_texture);
    m.occlusion_texture = shift(m.occlusion_texture);
    materials.push_back(std::move(m));
  }
  for (Mesh m : other.meshes) {
    if (m.material >= 0) m.material += material0;
    meshes.push_back(std::move(m));
  }
  for (Instance inst : other.instances) {
    inst.mesh += mesh0;
    inst.transform = transform * inst.transform;
    instances.push_back(std::move(inst));
  }
  for (Light l : other.lights) {
    const Mat4& t = transform;
    const double p[3] = {l.position.x, l.position.y, l.position.z}, d[3] = {l.direction.x, l.direction.y, l.direction.z};
    float pw[3], dw[3];
    for (int r = 0; r < 3; ++r) {
      pw[r] = static_cast<float>(t(r, 0) * p[0] + t(r, 1) * p[1] + t(r, 2) * p[2] + t(r, 3));
      dw[r] = static_cast<float>(t(r, 0) * d[0] + t(r, 1) * d[1] + t(r, 2) * d[2]);
    }
    l.position = {pw[0], pw[1], pw[2]};
    const float len = std::sqrt(dw[0] * dw[0] + dw[1] * dw[1] + dw[2] * dw[2]);
    if (len > 0.0f) l.direction = {dw[0] / len, dw[1] / len, dw[2] / len};
    lights.push_back(std::move(l));
  }
  for (Camera c : other.cameras) {
    c.camera_to_world = transform * c.camera_to_world;
    cameras.push_back(std::move(c));
  }
  return instance0;
}

}  // namespace gfxcore

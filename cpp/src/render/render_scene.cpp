// RenderScene: world bounds and the consistency check (gfxcore/render.h).
#include <gfxcore/render.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace gfxcore {
namespace {

[[noreturn]] void invalid(const std::string& what) { throw std::invalid_argument("RenderScene::validate: " + what); }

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
void check_attribute(std::size_t i, const Mesh& m, const std::vector<T>& a, const char* name) {
  if (!a.empty() && a.size() != m.positions.size())
    invalid(mesh_label(i, m) + ": " + name + " has " + std::to_string(a.size()) + " entries for " +
            std::to_string(m.positions.size()) + " positions");
}

void check_mesh(std::size_t i, const Mesh& m, std::size_t materials) {
  if (m.positions.empty() || m.triangles.empty()) invalid(mesh_label(i, m) + " has no positions or no triangles");
  check_attribute(i, m, m.normals, "normals");
  check_attribute(i, m, m.tangents, "tangents");
  check_attribute(i, m, m.uv0, "uv0");
  check_attribute(i, m, m.uv1, "uv1");
  check_attribute(i, m, m.colors, "colors");
  if (m.material < -1 || (m.material >= 0 && std::size_t(m.material) >= materials))
    invalid(mesh_label(i, m) + ": material " + std::to_string(m.material) + " out of range (" +
            std::to_string(materials) + " materials)");
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    for (std::uint32_t v : m.triangles[t])
      if (v >= m.positions.size())
        invalid(mesh_label(i, m) + ": triangle " + std::to_string(t) + " has index " + std::to_string(v) + " >= " +
                std::to_string(m.positions.size()) + " positions");
  for (const Point3f& p : m.positions)
    if (!finite(p.x) || !finite(p.y) || !finite(p.z)) invalid(mesh_label(i, m) + ": non-finite position");
  for (const Vector3f& n : m.normals)
    if (!finite(n.x) || !finite(n.y) || !finite(n.z)) invalid(mesh_label(i, m) + ": non-finite normal");
  for (const auto& t : m.tangents)
    if (!finite(t)) invalid(mesh_label(i, m) + ": non-finite tangent");
  for (const auto* uv : {&m.uv0, &m.uv1})
    for (const Vec2f& p : *uv)
      if (!finite(p.x) || !finite(p.y)) invalid(mesh_label(i, m) + ": non-finite texture coordinate");
  for (const auto& c : m.colors)
    if (!finite(c)) invalid(mesh_label(i, m) + ": non-finite color");
}

void check_ref(std::size_t i, const TextureRef& r, const char* slot, std::size_t textures) {
  if (r.texture < -1 || (r.texture >= 0 && std::size_t(r.texture) >= textures))
    invalid("material " + std::to_string(i) + ": " + slot + " texture " + std::to_string(r.texture) +
            " out of range (" + std::to_string(textures) + " textures)");
  if (r.texture >= 0 && r.texcoord != 0 && r.texcoord != 1)
    invalid("material " + std::to_string(i) + ": " + slot + " texcoord must be 0 or 1, got " +
            std::to_string(r.texcoord));
}

void check_material(std::size_t i, const SurfaceMaterial& m, std::size_t textures) {
  check_ref(i, m.base_color_texture, "base color", textures);
  check_ref(i, m.metallic_roughness_texture, "metallic-roughness", textures);
  check_ref(i, m.emissive_texture, "emissive", textures);
  check_ref(i, m.normal_texture, "normal", textures);
  check_ref(i, m.occlusion_texture, "occlusion", textures);
  if (const std::string why = material_problem(m); !why.empty())
    invalid("material " + std::to_string(i) + " '" + m.name + "': " + why);
}

void check_camera(std::size_t i, const Camera& c) {
  const std::string label = "camera " + std::to_string(i) + " '" + c.name + "': ";
  if (!finite(c.camera_to_world)) invalid(label + "non-finite camera_to_world");
  if (!(c.znear < c.zfar) || std::isnan(c.znear) || !std::isfinite(c.aspect) || c.aspect < 0)
    invalid(label + "needs znear < zfar and aspect >= 0, got znear " + std::to_string(c.znear) + ", zfar " +
            std::to_string(c.zfar) + ", aspect " + std::to_string(c.aspect));
  if (c.type == Camera::Type::perspective && (!(c.yfov_deg > 0 && c.yfov_deg < 180) || !(c.znear > 0)))
    invalid(label + "perspective needs 0 < yfov < 180 degrees and znear > 0, got yfov " +
            std::to_string(c.yfov_deg) + ", znear " + std::to_string(c.znear));
  if (c.type == Camera::Type::orthographic &&
      (!(c.xmag != 0 && std::isfinite(c.xmag)) || !(c.ymag != 0 && std::isfinite(c.ymag)) || !std::isfinite(c.zfar)))
    invalid(label + "orthographic needs finite non-zero xmag, ymag and a finite zfar");
}

}  // namespace

std::string material_problem(const SurfaceMaterial& m) {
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

void RenderScene::validate() const {
  for (std::size_t i = 0; i < meshes.size(); ++i) check_mesh(i, meshes[i], materials.size());
  for (std::size_t i = 0; i < materials.size(); ++i) check_material(i, materials[i], textures.size());
  for (std::size_t i = 0; i < textures.size(); ++i)
    if (!textures[i].texture) invalid("texture " + std::to_string(i) + " '" + textures[i].name + "' is null");
  for (std::size_t i = 0; i < instances.size(); ++i) {
    const Instance& inst = instances[i];
    if (inst.mesh >= meshes.size())
      invalid("instance " + std::to_string(i) + " '" + inst.name + "': mesh " + std::to_string(inst.mesh) +
              " out of range (" + std::to_string(meshes.size()) + " meshes)");
    if (!finite(inst.transform)) invalid("instance " + std::to_string(i) + " '" + inst.name + "': non-finite transform");
    const Mat4& t = inst.transform;
    if (t(3, 0) != 0.0 || t(3, 1) != 0.0 || t(3, 2) != 0.0 || t(3, 3) != 1.0)
      invalid("instance " + std::to_string(i) + " '" + inst.name + "': the transform is not affine (last row must be 0 0 0 1)");
    const double det = t(0, 0) * (t(1, 1) * t(2, 2) - t(1, 2) * t(2, 1)) -
                       t(0, 1) * (t(1, 0) * t(2, 2) - t(1, 2) * t(2, 0)) +
                       t(0, 2) * (t(1, 0) * t(2, 1) - t(1, 1) * t(2, 0));
    if (det == 0.0 || !std::isfinite(det)) invalid("instance " + std::to_string(i) + " '" + inst.name + "': the transform is singular");
  }
  for (std::size_t i = 0; i < lights.size(); ++i) {
    const SceneLight& l = lights[i];
    const bool ok = finite(l.position.x) && finite(l.position.y) && finite(l.position.z) && finite(l.direction.x) &&
                    finite(l.direction.y) && finite(l.direction.z) && finite(l.color) && finite(l.intensity);
    if (!ok) invalid("light " + std::to_string(i) + " '" + l.name + "': non-finite data");
  }
  for (std::size_t i = 0; i < cameras.size(); ++i) check_camera(i, cameras[i]);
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
  for (SurfaceMaterial m : other.materials) {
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
  for (SceneLight l : other.lights) {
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

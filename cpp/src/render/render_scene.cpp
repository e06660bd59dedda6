// RenderScene's bounds and consistency checks (gfxcore/render.h).
#include <gfxcore/render.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace gfxcore {

namespace {

bool finite(float v) { return std::isfinite(v); }

std::string mesh_name(const RenderScene& s, std::size_t i) {
  return "mesh " + std::to_string(i) + (s.meshes[i].name.empty() ? "" : " ('" + s.meshes[i].name + "')");
}

template <class T>
void check_size(const RenderScene& s, std::size_t i, const std::vector<T>& v, const char* what) {
  const std::size_t n = s.meshes[i].positions.size();
  if (!v.empty() && v.size() != n)
    throw std::invalid_argument(mesh_name(s, i) + ": " + what + " has " + std::to_string(v.size()) +
                                " entries for " + std::to_string(n) + " positions");
}

void check_texture(const RenderScene& s, const TextureRef& r, std::size_t material, const char* what) {
  if (r.texture < -1 || r.texture >= static_cast<std::int32_t>(s.textures.size()))
    throw std::invalid_argument("material " + std::to_string(material) + ": " + what + " refers to texture " +
                                std::to_string(r.texture) + " of " + std::to_string(s.textures.size()));
  if (r.valid() && (r.texcoord < 0 || r.texcoord > 1))
    throw std::invalid_argument("material " + std::to_string(material) + ": " + what + " reads texcoord " +
                                std::to_string(r.texcoord) + " (0 or 1)");
}

}  // namespace

std::array<Point3f, 2> RenderScene::bounds() const {
  constexpr float inf = std::numeric_limits<float>::infinity();
  std::vector<std::array<float, 6>> object(meshes.size());
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    std::array<float, 6> b{inf, inf, inf, -inf, -inf, -inf};
    for (const Point3f& p : meshes[i].positions) {
      b[0] = std::min(b[0], p.x), b[1] = std::min(b[1], p.y), b[2] = std::min(b[2], p.z);
      b[3] = std::max(b[3], p.x), b[4] = std::max(b[4], p.y), b[5] = std::max(b[5], p.z);
    }
    object[i] = b;
  }
  std::array<Point3f, 2> r{Point3f{inf, inf, inf}, Point3f{-inf, -inf, -inf}};
  for (const Instance& inst : instances) {
    const auto& b = object[inst.mesh];
    if (!(b[0] <= b[3])) continue;
    // The world box of the object box: per row, the center plus the absolute extents.
    const double c[3] = {0.5 * (double(b[0]) + b[3]), 0.5 * (double(b[1]) + b[4]), 0.5 * (double(b[2]) + b[5])};
    const double e[3] = {0.5 * (double(b[3]) - b[0]), 0.5 * (double(b[4]) - b[1]), 0.5 * (double(b[5]) - b[2])};
    const Mat4& m = inst.transform;
    for (int row = 0; row < 3; ++row) {
      double center = m(row, 3), extent = 0.0;
      for (int k = 0; k < 3; ++k) {
        center += m(row, k) * c[k];
        extent += std::abs(m(row, k)) * e[k];
      }
      // Round outward so that the float box contains the double one.
      const float lo = std::nextafter(static_cast<float>(center - extent), -inf);
      const float hi = std::nextafter(static_cast<float>(center + extent), inf);
      float* rmin = row == 0 ? &r[0].x : row == 1 ? &r[0].y : &r[0].z;
      float* rmax = row == 0 ? &r[1].x : row == 1 ? &r[1].y : &r[1].z;
      *rmin = std::min(*rmin, lo);
      *rmax = std::max(*rmax, hi);
    }
  }
  return r;
}

void RenderScene::validate() const {
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    const Mesh& m = meshes[i];
    if (m.positions.empty() || m.triangles.empty())
      throw std::invalid_argument(mesh_name(*this, i) + " has no positions or no triangles");
    for (const Point3f& p : m.positions)
      if (!finite(p.x) || !finite(p.y) || !finite(p.z))
        throw std::invalid_argument(mesh_name(*this, i) + " has a non-finite position");
    check_size(*this, i, m.normals, "normals");
    check_size(*this, i, m.tangents, "tangents");
    check_size(*this, i, m.uv0, "uv0");
    check_size(*this, i, m.uv1, "uv1");
    check_size(*this, i, m.colors, "colors");
    for (std::size_t t = 0; t < m.triangles.size(); ++t)
      for (std::uint32_t v : m.triangles[t])
        if (v >= m.positions.size())
          throw std::invalid_argument(mesh_name(*this, i) + ": triangle " + std::to_string(t) + " uses vertex " +
                                      std::to_string(v) + " of " + std::to_string(m.positions.size()));
    if (m.material < -1 || m.material >= static_cast<std::int32_t>(materials.size()))
      throw std::invalid_argument(mesh_name(*this, i) + " uses material " + std::to_string(m.material) + " of " +
                                  std::to_string(materials.size()));
  }
  for (std::size_t i = 0; i < materials.size(); ++i) {
    const SurfaceMaterial& m = materials[i];
    check_texture(*this, m.base_color_texture, i, "base_color_texture");
    check_texture(*this, m.metallic_roughness_texture, i, "metallic_roughness_texture");
    check_texture(*this, m.emissive_texture, i, "emissive_texture");
    check_texture(*this, m.normal_texture, i, "normal_texture");
    check_texture(*this, m.occlusion_texture, i, "occlusion_texture");
  }
  for (std::size_t i = 0; i < textures.size(); ++i)
    if (!textures[i].texture) throw std::invalid_argument("texture " + std::to_string(i) + " is empty");
  for (std::size_t i = 0; i < instances.size(); ++i) {
    const Instance& inst = instances[i];
    if (inst.mesh >= meshes.size())
      throw std::invalid_argument("instance " + std::to_string(i) + " places mesh " + std::to_string(inst.mesh) +
                                  " of " + std::to_string(meshes.size()));
    const Mat4& t = inst.transform;
    for (double v : t.m)
      if (!std::isfinite(v)) throw std::invalid_argument("instance " + std::to_string(i) + " has a non-finite transform");
    if (t(3, 0) != 0.0 || t(3, 1) != 0.0 || t(3, 2) != 0.0 || t(3, 3) != 1.0)
      throw std::invalid_argument("instance " + std::to_string(i) + ": the transform is not affine (last row must be 0 0 0 1)");
    const double det = t(0, 0) * (t(1, 1) * t(2, 2) - t(1, 2) * t(2, 1)) -
                       t(0, 1) * (t(1, 0) * t(2, 2) - t(1, 2) * t(2, 0)) +
                       t(0, 2) * (t(1, 0) * t(2, 1) - t(1, 1) * t(2, 0));
    if (det == 0.0 || !std::isfinite(det))
      throw std::invalid_argument("instance " + std::to_string(i) + ": the transform is singular");
  }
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

// The renderers (gfxcore/render.h) from C++: closed-form pixels, agreement between modes
// and thread counts, and argument errors. Built into the sanitizer tree too.
#include <gfxcore/render.h>

#include <gtest/gtest.h>

#include "icosphere.h"

#include <cmath>
#include <stdexcept>

namespace {

using namespace gfxcore;

Mesh quad(float half, std::int32_t material) {
  Mesh m;
  m.positions = {{-half, -half, 0}, {half, -half, 0}, {half, half, 0}, {-half, half, 0}};
  m.normals.assign(4, Vector3f{0, 0, 1});
  m.uv0 = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.material = material;
  return m;
}

std::int32_t add_material(RenderScene& s, const Material& m) {
  s.materials.push_back(m);
  return std::int32_t(s.materials.size() - 1);
}

Material emitter(float r, float g, float b) {
  Material m;
  m.base_color = {0, 0, 0, 1};
  m.emissive = {r, g, b};
  return m;
}

RenderOptions options(RenderMode mode, int size) {
  RenderOptions o;
  o.width = o.height = size;
  o.mode = mode;
  o.ambient = {0, 0, 0};
  o.background = {0, 0, 0};
  o.tone_map = ToneMap::none;
  return o;
}

Camera looking_down_z(double z) {
  Camera c;
  c.camera_to_world = translate(0, 0, z);
  c.yfov_deg = 5.0;
  return c;
}

const float* center(const Frame& f) {
  return &f.hdr[(std::size_t(f.height / 2) * f.width + f.width / 2) * 3];
}

TEST(Render, EmitterSeenIdenticallyInEveryMode) {
  RenderScene s;
  s.meshes.push_back(quad(1, add_material(s, emitter(0.25f, 0.5f, 1.0f))));
  s.instances.push_back({0, Mat4::identity(), "quad"});
  const Renderer r(s);
  for (RenderMode mode : {RenderMode::raster, RenderMode::raytrace, RenderMode::hybrid}) {
    const Frame f = r.render(looking_down_z(3), options(mode, 9));
    EXPECT_FLOAT_EQ(center(f)[0], 0.25f) << render_mode_name(mode);
    EXPECT_FLOAT_EQ(center(f)[1], 0.5f);
    EXPECT_FLOAT_EQ(center(f)[2], 1.0f);
    EXPECT_EQ(f.instance[4 * 9 + 4], 0);
  }
}

TEST(Render, GlassSlabTransmitsTheFresnelShare) {
  // Normal incidence through two faces of a clear cube of ior 1.5: (1 - R)^2 with R = 0.04,
  // plus one internal round trip (1 - R)^2 R^2 when max_depth allows 4 bounces.
  RenderScene s;
  Material glass;
  glass.base_color = {1, 1, 1, 1};
  glass.roughness = 0.0f;
  glass.metallic = 0.0f;
  glass.transmission = 1.0f;
  glass.ior = 1.5f;
  const auto g = add_material(s, glass);
  Mesh cube;
  for (float z : {-0.5f, 0.5f})
    for (float y : {-0.5f, 0.5f})
      for (float x : {-0.5f, 0.5f}) cube.positions.push_back({x, y, z});
  const std::uint32_t q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    cube.triangles.push_back({f[0], f[1], f[2]});
    cube.triangles.push_back({f[0], f[2], f[3]});
  }
  cube.material = g;
  s.meshes.push_back(cube);
  s.instances.push_back({0, Mat4::identity(), "glass"});
  s.meshes.push_back(quad(10, add_material(s, emitter(1, 1, 1))));
  s.instances.push_back({1, translate(0, 0, -3), "emitter"});
  const Renderer r(s);
  RenderOptions o = options(RenderMode::raytrace, 9);
  const double R = 0.04, T = 1 - R;
  o.max_depth = 2;
  EXPECT_NEAR(center(r.render(looking_down_z(3), o))[0], T * T, 2e-6);
  o.max_depth = 4;
  EXPECT_NEAR(center(r.render(looking_down_z(3), o))[0], T * T * (1 + R * R), 2e-6);
}

// A lit, shadowed, textured scene: an icosphere over a floor with an alpha-masked panel.
RenderScene busy_scene() {
  RenderScene s;
  Material floor_mat;
  floor_mat.base_color = {0.8f, 0.7f, 0.6f, 1};
  floor_mat.metallic = 0;
  floor_mat.roughness = 0.5f;
  std::vector<float> checker(16 * 16 * 4);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x)
      for (int c = 0; c < 4; ++c) checker[(y * 16 + x) * 4 + c] = c == 3 ? float((x / 4 + y / 4) % 2) : 0.9f;
  s.textures.push_back({"checker", std::make_shared<Texture>(checker.data(), 16, 16, 4), false});
  floor_mat.base_color_texture.texture = 0;
  s.meshes.push_back(quad(4, add_material(s, floor_mat)));
  s.instances.push_back({0, rotate(-90, {1, 0, 0}), "floor"});
  Material cut = floor_mat;
  cut.alpha_mode = AlphaMode::mask;
  cut.double_sided = true;
  s.meshes.push_back(quad(0.6f, add_material(s, cut)));
  s.instances.push_back({1, translate(-0.8, 0.7, 0.3), "panel"});
  Material metal;
  metal.base_color = {0.9f, 0.9f, 0.9f, 1};
  metal.metallic = 1;
  metal.roughness = 0.0f;
  const auto ico = gfxcore::testing::make_icosphere(3);
  Mesh sphere;
  sphere.positions = ico.vertices;
  for (const Point3f& p : ico.vertices) sphere.normals.push_back({p.x, p.y, p.z});
  sphere.triangles = ico.triangles;
  sphere.material = add_material(s, metal);
  s.meshes.push_back(sphere);
  s.instances.push_back({2, translate(0.6, 0.5, 0) * scale(0.5, 0.5, 0.5), "sphere"});
  Light sun;
  sun.type = Light::Type::directional;
  sun.direction = {0.3f, -0.8f, -0.5f};
  sun.intensity = 2;
  s.lights.push_back(sun);
  Light bulb;
  bulb.type = Light::Type::point;
  bulb.position = {1, 2, 2};
  bulb.intensity = 5;
  s.lights.push_back(bulb);
  return s;
}

Camera busy_camera() {
  Camera c;
  c.camera_to_world = translate(0, 1.2, 3.5) * rotate(-15, {1, 0, 0});
  c.yfov_deg = 50;
  return c;
}

TEST(Render, ImagesDoNotDependOnTheThreadCount) {
  const RenderScene s = busy_scene();
  RenderOptions o = options(RenderMode::raytrace, 48);
  o.ambient = {0.05f, 0.05f, 0.05f};
  const Frame one = Renderer(s, Backend::native, 1).render(busy_camera(), o);
  const Frame two = Renderer(s, Backend::native, 2).render(busy_camera(), o);
  EXPECT_EQ(one.hdr, two.hdr);
  EXPECT_EQ(one.color, two.color);
  EXPECT_GT(one.stats.shadow_rays, 0u);
  EXPECT_GT(one.stats.secondary_rays, 0u);
}

TEST(Render, HybridAndRaytraceSeeTheSameSurfacesAwayFromEdges) {
  const RenderScene s = busy_scene();
  const Renderer r(s);
  const Frame hy = r.render(busy_camera(), options(RenderMode::hybrid, 64));
  const Frame rt = r.render(busy_camera(), options(RenderMode::raytrace, 64));
  int compared = 0, differ = 0;
  for (int y = 1; y < 63; ++y)
    for (int x = 1; x < 63; ++x) {
      bool interior = true;
      const std::size_t i = std::size_t(y) * 64 + x;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const std::size_t j = std::size_t(y + dy) * 64 + (x + dx);
          interior &= hy.instance[j] == hy.instance[i] && hy.triangle[j] == hy.triangle[i];
        }
      if (!interior) continue;
      ++compared;
      differ += hy.instance[i] != rt.instance[i] || hy.triangle[i] != rt.triangle[i];
    }
  EXPECT_GT(compared, 1000);
  EXPECT_EQ(differ, 0);
}

TEST(Render, BadArgumentsThrow) {
  const RenderScene s = busy_scene();
  const Renderer r(s);
  RenderOptions o = options(RenderMode::hybrid, 8);
  o.width = 0;
  EXPECT_THROW(r.render(busy_camera(), o), std::invalid_argument);
  o = options(RenderMode::hybrid, 8);
  o.anisotropy = 17;
  EXPECT_THROW(r.render(busy_camera(), o), std::invalid_argument);
  Camera c = busy_camera();
  c.znear = 0;
  EXPECT_THROW(r.render(c, options(RenderMode::raytrace, 8)), std::invalid_argument);
  EXPECT_THROW(Renderer(RenderScene{}), std::invalid_argument);
  RenderScene bad = busy_scene();
  bad.instances.push_back({7, Mat4::identity(), "dangling"});
  EXPECT_THROW(Renderer{bad}, std::invalid_argument);
  EXPECT_THROW(parse_render_mode("pathtrace"), std::invalid_argument);
}

}  // namespace

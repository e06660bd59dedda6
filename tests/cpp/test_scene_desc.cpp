// The scene description's builder (gfxcore/scene_desc.h), the enum names of the shading
// types, and the math vocabulary the renderers use (gfxcore/math.h).
#include <gfxcore/raster.h>
#include <gfxcore/scene_desc.h>

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace {

using namespace gfxcore;

Mesh triangle(std::int32_t material = -1) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}};
  m.material = material;
  return m;
}

// Runs f, which must throw E with every one of `words` in its message.
template <class E, class F>
void expect_error(F f, std::initializer_list<const char*> words) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const E& e) {
    for (const char* w : words) EXPECT_NE(std::string(e.what()).find(w), std::string::npos) << e.what() << " / " << w;
  }
}

TEST(SceneDesc, BuilderReturnsIndicesAndTheSceneValidates) {
  RenderScene s;
  EXPECT_EQ(s.add_material(Material{}), 0u);
  EXPECT_EQ(s.add_mesh(triangle(0)), 0u);
  EXPECT_EQ(s.add_mesh(triangle(-1)), 1u);
  EXPECT_EQ(s.add_instance({1, translate(1, 2, 3), "b"}), 0u);
  EXPECT_EQ(s.add_light(Light::point({0, 2, 0}, {1, 1, 1}, 5.0f)), 0u);
  EXPECT_EQ(s.add_camera(Camera{}), 0u);
  EXPECT_NO_THROW(s.validate());
  EXPECT_EQ(s.lights[0].intensity, 5.0f);
}

TEST(SceneDesc, BadElementsThrowNamingTheValueAndLeaveTheSceneUnchanged) {
  RenderScene s;
  Mesh bad = triangle();
  bad.triangles = {{0, 1, 3}};
  expect_error<std::out_of_range>([&] { s.add_mesh(bad); }, {"add_mesh", "triangles[0, 2] = 3", "3 positions"});
  bad = triangle();
  bad.normals = {{0, 0, 1}, {0, 0, 1}};
  expect_error<std::invalid_argument>([&] { s.add_mesh(bad); }, {"normals has 2 entries"});
  bad = triangle();
  bad.positions[1].y = NAN;
  expect_error<std::invalid_argument>([&] { s.add_mesh(bad); }, {"non-finite position"});
  expect_error<std::out_of_range>([&] { s.add_mesh(triangle(0)); }, {"material 0 does not exist"});
  Material m;
  m.roughness = 1.5f;
  expect_error<std::invalid_argument>([&] { s.add_material(m); }, {"roughness", "1.5"});
  m = Material{};
  m.normal_texture.texture = 2;
  expect_error<std::out_of_range>([&] { s.add_material(m); }, {"normal_texture = 2"});
  expect_error<std::invalid_argument>([&] { s.add_texture(SceneTexture{"t", nullptr, false}); }, {"null"});
  expect_error<std::out_of_range>([&] { s.add_instance({0, Mat4::identity(), ""}); }, {"mesh 0 does not exist"});
  EXPECT_TRUE(s.meshes.empty() && s.materials.empty() && s.textures.empty() && s.instances.empty());

  s.add_mesh(triangle());
  expect_error<std::invalid_argument>([&] { s.add_instance({0, scale(1, 0, 1), ""}); }, {"singular"});
  Mat4 projective = Mat4::identity();
  projective(3, 2) = -1;
  expect_error<std::invalid_argument>([&] { s.add_instance({0, projective, ""}); }, {"not affine"});
  Light spot = Light::point({0, 0, 0}, {1, 1, 1});
  spot.type = Light::Type::spot;
  expect_error<std::invalid_argument>([&] { s.add_light(spot); }, {"'spot'"});
  expect_error<std::invalid_argument>([&] { s.add_light(Light::point({0, 0, 0}, {1, 1, 1}, -2.0f)); },
                                      {"intensity", "-2"});
  expect_error<std::invalid_argument>(
      [&] { s.add_light(Light::point({0, 0, 0}, {1, 1, 1}, 1.0f, Light::Falloff::none)); }, {"1 / d^2"});
  expect_error<std::invalid_argument>([&] { s.add_light(Light::directional({0, 0, 0}, {1, 1, 1})); }, {"direction"});
  Camera c;
  c.yfov_deg = 180;
  expect_error<std::invalid_argument>([&] { s.add_camera(c); }, {"yfov", "180"});
  EXPECT_EQ(s.meshes.size(), 1u);
  EXPECT_TRUE(s.instances.empty() && s.lights.empty() && s.cameras.empty());
}

// validate() applies the builder's rules to a scene assembled by hand (every inconsistency
// as std::invalid_argument), except the factor ranges, which files may exceed.
TEST(SceneDesc, ValidateAgreesWithTheBuilder) {
  RenderScene s;
  s.meshes.push_back(triangle(3));
  expect_error<std::invalid_argument>([&] { s.validate(); }, {"validate", "material 3 does not exist"});
  s.meshes[0].material = -1;
  s.instances.push_back({0, scale(0, 1, 1), "flat"});
  expect_error<std::invalid_argument>([&] { s.validate(); }, {"instance 0 'flat'", "singular"});
  s.instances[0].transform = Mat4::identity();
  Material m;
  m.metallic = 1.25f;
  s.materials.push_back(m);
  EXPECT_NO_THROW(s.validate());
  s.lights.push_back(Light::point({0, 0, 0}, {1, 1, 1}, 1.0f, Light::Falloff::none));
  expect_error<std::invalid_argument>([&] { s.validate(); }, {"light 0"});
}

TEST(SceneDesc, EnumNamesRoundTripWithOneSpellingEach) {
  for (ToneMap t : {ToneMap::none, ToneMap::reinhard}) EXPECT_EQ(parse_tone_map(tone_map_name(t)), t);
  for (Transfer t : {Transfer::srgb, Transfer::gamma22}) EXPECT_EQ(parse_transfer(transfer_name(t)), t);
  for (AlphaMode a : {AlphaMode::opaque, AlphaMode::mask, AlphaMode::blend}) EXPECT_EQ(parse_alpha_mode(alpha_mode_name(a)), a);
  for (auto t : {Light::Type::point, Light::Type::spot, Light::Type::directional})
    EXPECT_EQ(parse_light_type(light_type_name(t)), t);
  for (auto t : {Camera::Type::perspective, Camera::Type::orthographic}) EXPECT_EQ(parse_camera_type(camera_type_name(t)), t);
  EXPECT_STREQ(transfer_name(Transfer::gamma22), "gamma2.2");
  expect_error<std::invalid_argument>([] { parse_transfer("gamma22"); }, {"'gamma2.2'", "got 'gamma22'"});
  expect_error<std::invalid_argument>([] { parse_alpha_mode(nullptr); }, {"alpha_mode"});
}

// The raster shading pass refuses lights it would shade differently from their fields.
TEST(SceneDesc, ShadingPassRejectsLightsItCannotShade) {
  Rasterizer r(8, 8, 1);
  const Point3f p[3] = {{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}};
  const Triangle t{{0, 1, 2}};
  const float attributes[18] = {0, 0, 1, -1, -1, 0, 0, 0, 1, 1, -1, 0, 0, 0, 1, 0, 1, 0};
  const Mat4 mvp = Mat4::identity();
  DrawCall c;
  c.positions = {p, 3};
  c.mvp = &mvp;
  c.triangles = {&t, 1};
  c.attributes = attributes;
  c.attribute_count = c.attribute_stride = 6;
  c.cull = CullMode::none;
  r.draw(c);
  ShadeParams sp;
  sp.normal_channel = 0;
  sp.position_channel = 3;
  const Light physical = Light::point({0, 0, 2}, {1, 1, 1});
  sp.lights = &physical;
  sp.light_count = 1;
  expect_error<std::invalid_argument>([&] { r.shade(sp); }, {"lights[0]", "1 / d^2"});
  const Light seed = Light::point({0, 0, 2}, {1, 1, 1}, 2.0f, Light::Falloff::none);
  sp.lights = &seed;
  EXPECT_NO_THROW(r.shade(sp));
  sp.material.base_color_texture.texture = 0;
  sp.uv_channel = 4;
  expect_error<std::invalid_argument>([&] { r.shade(sp); }, {"texture 0", "texture_count 0"});
}

TEST(Math, PointAndVectorAlgebraAndTheFloatAffine) {
  const Point3f a{1, 2, 3}, b{4, 6, 3};
  const Vector3f d = b - a;
  EXPECT_EQ(length(d), 5.0f);
  EXPECT_EQ(dot(cross(Vector3f{1, 0, 0}, Vector3f{0, 1, 0}), Vector3f{0, 0, 1}), 1.0f);
  const Point3f m = a + d * 0.5f;
  EXPECT_EQ(m.x, 2.5f);
  EXPECT_EQ(m.y, 4.0f);
  EXPECT_EQ(normalize(Vector3f{0, 0, 0}, Vector3f{1, 0, 0}).x, 1.0f);
  // Integer-valued matrices and points: the float affine equals the double product exactly.
  const Mat4 t = translate(1, -2, 3) * scale(2, 3, -1) * rotate(90, {0, 0, 1});
  const Affine3f f = Affine3f::from(t);
  const Point3f p{3, -1, 2};
  const Point3f q = f.point(p);
  for (int r = 0; r < 3; ++r)
    EXPECT_EQ(double(q[r]), std::round(t(r, 0) * p.x + t(r, 1) * p.y + t(r, 2) * p.z + t(r, 3))) << r;
  EXPECT_EQ(affine_determinant(t), -6.0);
  // Normals: (M^-1)^T n is perpendicular to every transformed tangent.
  const Affine3f inv = Affine3f::from(inverse_affine(t));
  const Vector3f n = inv.transposed({0, 0, 1}), tangent = f.vector({1, 1, 0});
  EXPECT_NEAR(dot(n, tangent), 0.0f, 1e-6f);
}

}  // namespace

// The rasterizer's input checks: bad sizes, non-finite positions and attributes, indices
// out of range, in every SIMD lane and tail, and that a rejected draw changes nothing.
#include <gfxcore/cpu.h>
#include <gfxcore/raster.h>
#include <gfxcore/texture.h>

#include <gtest/gtest.h>

#include "icosphere.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

using namespace gfxcore;

TEST(RasterApi, BadInput) {
  EXPECT_THROW(Rasterizer(0, 10), std::invalid_argument);
  EXPECT_THROW(Rasterizer(10, kMaxFramebufferSize + 1), std::invalid_argument);
  Rasterizer r(8, 8, 1);
  std::vector<ClipPoint> pts = {{0, 0, 0, 1}, {1, 0, 0, 1}, {0, 1, 0, 1}};
  Triangle t{{0, 1, 3}};
  DrawCall c;
  c.clip_positions = {pts.data(), 3};
  c.triangles = {&t, 1};
  EXPECT_THROW(r.draw(c), std::out_of_range);
  t = {{0, 1, 2}};
  pts[1].x = NAN;
  EXPECT_THROW(r.draw(c), std::invalid_argument);
  Point3f p3[3] = {};
  DrawCall d;
  d.positions = {p3, 3};
  d.triangles = {&t, 1};
  EXPECT_THROW(r.draw(d), std::invalid_argument);  // object space without an mvp
  EXPECT_EQ(r.draw_count(), 0);
}

// Attributes are checked in the channels the draw names, not in the rest of a row's
// stride: padding may hold anything. A non-finite named channel rejects the draw.
TEST(RasterApi, StridedAttributesAreCheckedInTheirChannelsOnly) {
  Rasterizer r(8, 8, 2);
  const std::vector<ClipPoint> pts = {{-1, -1, 0, 1}, {3, -1, 0, 1}, {-1, 3, 0, 1}};
  const Triangle t{{0, 1, 2}};
  // Two channels per vertex, three floats apart; the third is padding.
  std::vector<float> attr = {1, 2, NAN, 3, 4, INFINITY, 5, 6, NAN};
  DrawCall c;
  c.clip_positions = {pts.data(), 3};
  c.triangles = {&t, 1};
  c.attributes = attr.data();
  c.attribute_count = 2;
  c.attribute_stride = 3;
  c.cull = CullMode::none;
  ASSERT_NO_THROW(r.draw(c));
  const std::shared_ptr<const float[]> a = r.attributes();
  const float b1 = r.barycentrics()[0], b2 = r.barycentrics()[1], b0 = 1.0f - b1 - b2;
  EXPECT_EQ(a[0], b0 * 1 + b1 * 3 + b2 * 5);
  EXPECT_EQ(a[1], b0 * 2 + b1 * 4 + b2 * 6);
  attr[7] = NAN;  // vertex 2, channel 1
  try {
    r.draw(c);
    ADD_FAILURE() << "a NaN attribute was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("attribute 1 of vertex 2"), std::string::npos) << e.what();
  }
  EXPECT_EQ(r.draw_count(), 1);
}

// The vertex stage checks the positions' finiteness (in 8-lane steps and a scalar tail):
// a NaN or an infinity anywhere, in either input form and either ISA, rejects the draw,
// names the first bad vertex, and leaves the rasterizer as it was. Padding between
// strided positions is not checked.
TEST(RasterApi, NonFinitePositionsAreFoundInEveryLane) {
  const Isa isas[] = {Isa::scalar, Isa::avx2};
  for (Isa isa : isas) {
    if (supported_isa() < isa) continue;
    set_max_isa(isa);
    const std::size_t n = 29;  // three 8-lane steps and a tail of five
    std::vector<Triangle> tris;
    for (std::uint32_t i = 0; i + 2 < n; i += 3) tris.push_back({{i, i + 1, i + 2}});
    Mat4 identity = Mat4::identity();
    for (std::size_t bad : {std::size_t(0), std::size_t(7), std::size_t(13), std::size_t(24), n - 1})
      for (int component = 0; component < 4; ++component)
        for (float value : {NAN, INFINITY, -INFINITY}) {
          Rasterizer r(16, 16, 1);
          // Object space with one padding float per point (which may hold anything), or clip space.
          std::vector<float> object(4 * n, 0.25f);
          std::vector<ClipPoint> clip(n, ClipPoint{0.25f, 0.25f, 0.25f, 1.0f});
          for (std::size_t i = 0; i < n; ++i) object[4 * i + 3] = NAN;
          DrawCall c;
          c.triangles = {tris.data(), tris.size()};
          c.cull = CullMode::none;
          if (component < 3) {
            object[4 * bad + std::size_t(component)] = value;
            c.positions = {reinterpret_cast<const Point3f*>(object.data()), n, 4 * sizeof(float)};
            c.mvp = &identity;
          } else {
            clip[bad].w = value;
            c.clip_positions = {clip.data(), n};
          }
          try {
            r.draw(c);
            ADD_FAILURE() << "a non-finite position was accepted (vertex " << bad << ", component " << component << ")";
          } catch (const std::invalid_argument& e) {
            EXPECT_NE(std::string(e.what()).find("vertex " + std::to_string(bad) + " is not finite"), std::string::npos)
                << e.what();
          }
          EXPECT_EQ(r.draw_count(), 0);
          EXPECT_EQ(r.triangle_id()[0], -1);
          // The same draw without the bad value passes, with the padding still NaN.
          if (component < 3) object[4 * bad + std::size_t(component)] = 0.25f;
          else clip[bad].w = 1.0f;
          EXPECT_NO_THROW(r.draw(c));
          EXPECT_EQ(r.draw_count(), 1);
        }
  }
  set_max_isa(Isa::avx512);
}

// Setup's cull pass checks the indices (in 8-lane groups and a scalar tail): an index
// equal to the vertex count, or one past 2^31 (negative as int32), in any lane, of a
// triangle that would be drawn, culled or clipped, rejects the draw with
// std::out_of_range naming the first bad triangle, and leaves the rasterizer as it was.
TEST(RasterApi, OutOfRangeIndicesAreFoundInEveryLane) {
  const Isa isas[] = {Isa::scalar, Isa::avx2};
  for (Isa isa : isas) {
    if (supported_isa() < isa) continue;
    set_max_isa(isa);
    const std::uint32_t n = 30;
    std::vector<ClipPoint> pts;
    for (std::uint32_t i = 0; i < n; ++i) {
      const float x = -0.9f + 0.06f * float(i);
      // Vertex 27 lies beyond the near plane, so triangles 9 and 19 need the clipper.
      pts.push_back({x, (i % 3 == 1) ? 0.5f : -0.5f, i == 27 ? -2.0f : 0.25f, 1.0f});
    }
    std::vector<Triangle> tris;
    for (std::uint32_t t = 0; t < 21; ++t) tris.push_back({{(3 * t) % n, (3 * t + 1) % n, (3 * t + 2) % n}});
    for (std::size_t bad : {std::size_t(0), std::size_t(5), std::size_t(7), std::size_t(9), std::size_t(13), std::size_t(20)})
      for (std::uint32_t value : {n, n + 1000, 0x80000000u, 0xffffffffu})
        for (int corner = 0; corner < 3; ++corner)
          for (CullMode cull : {CullMode::none, CullMode::back}) {
            Rasterizer r(16, 16, 2);
            std::vector<Triangle> t = tris;
            t[bad].v[corner] = value;
            DrawCall c;
            c.clip_positions = {pts.data(), pts.size()};
            c.triangles = {t.data(), t.size()};
            c.cull = cull;
            try {
              r.draw(c);
              ADD_FAILURE() << "index " << value << " of triangle " << bad << " was accepted";
            } catch (const std::out_of_range& e) {
              EXPECT_NE(std::string(e.what()).find("triangle " + std::to_string(bad) + " has vertex index"),
                        std::string::npos)
                  << e.what();
            }
            EXPECT_EQ(r.draw_count(), 0);
            EXPECT_EQ(r.triangle_id()[0], -1);
          }
    // And the same draw with valid indices draws.
    Rasterizer r(16, 16, 2);
    DrawCall c;
    c.clip_positions = {pts.data(), pts.size()};
    c.triangles = {tris.data(), tris.size()};
    c.cull = CullMode::none;
    const DrawStats st = r.draw(c);
    EXPECT_EQ(st.triangles_clipped, 2u);
    EXPECT_GT(st.fragments, 0u);
  }
  set_max_isa(Isa::avx512);
}

// A shaded draw (DrawCall::shade) gives the hdr and color of drawing without shading and
// calling shade(), bit for bit: a 20,480-triangle sphere (tiles drawn in their local
// copies), then in the second frame a farther one behind it and an 80-triangle one in
// front (few pieces per tile: drawn in place), at 1 and 2 threads, for every ISA (whose
// frames must also be the scalar one's), with a deferred clear before each frame.
// (Issue 5.)
TEST(RasterApi, ShadedDrawEqualsDrawThenShade) {
  const gfxcore::testing::IndexedMesh m = gfxcore::testing::make_icosphere(5);
  // Rows of 8 floats, 6 channels: the two after them are NaN, which nothing may read.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<float> attributes;
  for (const Point3f& p : m.vertices) attributes.insert(attributes.end(), {p.x, p.y, p.z, p.x, p.y, p.z, nan, nan});
  const gfxcore::testing::IndexedMesh small = gfxcore::testing::make_icosphere(1);
  std::vector<float> small_attributes;
  for (const Point3f& q : small.vertices) small_attributes.insert(small_attributes.end(), {q.x, q.y, q.z, q.x, q.y, q.z});
  const Mat4 near = perspective(40.0, 4.0 / 3.0, 0.5, 10.0) * look_at({0.3, 0.2, 2.6}, {0, 0, 0}, {0, 1, 0});
  const Mat4 far = near * translate(0.5, 0.2, -1.0);
  const Light light = Light::point({2.0f, 3.0f, 3.0f}, {3.0f, 3.0f, 3.0f}, 1.0f, Light::Falloff::none);
  ShadeParams p;
  p.normal_channel = 0;
  p.position_channel = 3;
  p.eye = {0.3f, 0.2f, 2.6f};
  p.lights = &light;
  p.light_count = 1;
  p.background = {0.2f, 0.3f, 0.4f};
  // Every ISA's last frame, which must be the scalar one's bit for bit.
  std::vector<float> hdr_of[3];
  std::vector<std::uint8_t> color_of[3];
  for (Isa isa : {Isa::scalar, Isa::avx2, Isa::avx512}) {
    if (supported_isa() < isa) continue;
    set_max_isa(isa);
    for (int threads : {1, 2}) {
      Rasterizer two(500, 300, threads), one(500, 300, threads);
      for (int frame = 0; frame < 2; ++frame) {
        two.clear();
        one.clear();
        for (const Mat4* mvp : {&near, &far}) {
          if (frame == 0 && mvp == &far) continue;
          DrawCall c;
          c.positions = {m.vertices.data(), m.vertices.size()};
          c.mvp = mvp;
          c.triangles = {reinterpret_cast<const Triangle*>(m.triangles.data()), m.triangles.size()};
          c.attributes = attributes.data();
          c.attribute_count = 6;
          c.attribute_stride = 8;
          two.draw(c);
          c.shade = &p;
          one.draw(c);
        }
        if (frame == 1) {  // few pieces per tile over drawn tiles: drawn in place, not in a local copy
          const Mat4 mvp = near * translate(-0.2, 0.1, 0.9) * scale(0.15, 0.15, 0.15);
          DrawCall c;
          c.positions = {small.vertices.data(), small.vertices.size()};
          c.mvp = &mvp;
          c.triangles = {reinterpret_cast<const Triangle*>(small.triangles.data()), small.triangles.size()};
          c.attributes = small_attributes.data();
          c.attribute_count = c.attribute_stride = 6;
          two.draw(c);
          c.shade = &p;
          one.draw(c);
        }
        two.shade(p);
        const std::size_t n = 500 * 300;
        std::size_t covered = 0;
        for (std::size_t i = 0; i < n; ++i) covered += two.draw_id()[i] >= 0;
        EXPECT_GT(covered, n / 4);
        EXPECT_EQ(std::memcmp(one.hdr(), two.hdr(), 3 * n * sizeof(float)), 0) << isa_name(isa) << threads << frame;
        EXPECT_EQ(std::memcmp(one.color(), two.color(), 4 * n), 0) << isa_name(isa) << threads << frame;
        EXPECT_EQ(one.attribute_channels(), 0u);
        if (threads == 2 && frame == 1) {
          hdr_of[int(isa)].assign(one.hdr(), one.hdr() + 3 * n);
          color_of[int(isa)].assign(one.color(), one.color() + 4 * n);
        }
      }
    }
  }
  set_max_isa(Isa::avx512);
  for (int k = 1; k < 3; ++k) {
    if (hdr_of[k].empty()) continue;
    EXPECT_EQ(std::memcmp(hdr_of[k].data(), hdr_of[0].data(), hdr_of[0].size() * sizeof(float)), 0) << k;
    EXPECT_EQ(color_of[k], color_of[0]) << k;
  }
}

// Textured shading reads a tap's three consecutive channels as four floats in the AVX2
// pass (the pyramid's padding covers the last texel): a quad whose uv runs past both ends
// of a clamped RGB base-color and a metal-rough texture (odd sizes, one level each, so
// that the clamped corner texel is the last in memory), under the sanitizers too, must
// shade to the scalar pass's frame bit for bit.
TEST(RasterApi, TexturedShadingReadsTheLastTexelLikeTheScalarPass) {
  std::vector<float> rgb, mr;
  for (int i = 0; i < 7 * 5; ++i) {
    rgb.insert(rgb.end(), {0.1f + 0.02f * i, 0.9f - 0.01f * i, 0.5f});
    mr.insert(mr.end(), {0.0f, 0.2f + 0.015f * i, 0.05f * (i % 7)});
  }
  const Texture base(rgb.data(), 7, 5, 3, Wrap::clamp, false), metal_rough(mr.data(), 7, 5, 3, Wrap::clamp, false);
  // Two triangles over the frame; uv from -0.3 to 1.3, so the edge texels are taken.
  const std::vector<ClipPoint> pts = {{-1, -1, 0.5f, 1}, {1, -1, 0.5f, 1}, {1, 1, 0.5f, 1}, {-1, 1, 0.5f, 1}};
  const std::int32_t quad[6] = {0, 1, 2, 0, 2, 3};
  std::vector<float> attributes;
  const float uv[4][2] = {{-0.3f, -0.3f}, {1.3f, -0.3f}, {1.3f, 1.3f}, {-0.3f, 1.3f}};
  for (const auto& t : uv) attributes.insert(attributes.end(), {0, 0, 1, 0, 0, 0, t[0], t[1]});
  const Light light = Light::directional({0.0f, 0.0f, -1.0f}, {1.0f, 1.0f, 1.0f});
  ShadeParams p;
  p.normal_channel = 0;
  p.position_channel = 3;
  p.uv_channel = 6;
  p.eye = {0.0f, 0.0f, 2.0f};
  p.lights = &light;
  p.light_count = 1;
  const Texture* textures[2] = {&base, &metal_rough};
  p.textures = textures;
  p.texture_count = 2;
  p.material.base_color_texture.texture = 0;
  p.material.metallic_roughness_texture.texture = 1;
  constexpr int kWidth = 150, kHeight = 70;  // rows end in a 16-, an 8- and a 1-pixel span
  std::vector<float> hdr[2];
  for (Isa isa : {Isa::scalar, Isa::avx2}) {
    if (supported_isa() < isa) continue;
    set_max_isa(isa);
    Rasterizer r(kWidth, kHeight, 1);
    DrawCall c;
    c.clip_positions = {pts.data(), pts.size()};
    c.triangles = {reinterpret_cast<const Triangle*>(quad), 2};
    c.cull = CullMode::none;
    c.attributes = attributes.data();
    c.attribute_count = c.attribute_stride = 8;
    r.draw(c);
    r.shade(p);
    hdr[int(isa)].assign(r.hdr(), r.hdr() + 3 * kWidth * kHeight);
  }
  set_max_isa(Isa::avx512);
  for (float v : hdr[0]) ASSERT_TRUE(std::isfinite(v));
  if (!hdr[1].empty()) EXPECT_EQ(std::memcmp(hdr[1].data(), hdr[0].data(), hdr[0].size() * sizeof(float)), 0);
}

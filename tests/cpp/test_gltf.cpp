// load_gltf against the Khronos sample models (tests/data/gltf, whose READMEs say what is
// correct), malformed files written here, truncated and byte-flipped inputs.
#include <gfxcore/io.h>
#include <gfxcore/render.h>

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace gfxcore;

namespace {

std::string sample(const std::string& rel) { return std::string(GFXCORE_TEST_DATA) + "/gltf/" + rel; }

RenderScene load(const std::string& rel) { return io::load_gltf(sample(rel)); }

std::size_t triangle_count(const RenderScene& s) {
  std::size_t n = 0;
  for (const Mesh& m : s.meshes) n += m.triangles.size();
  return n;
}

double det3(const Mat4& m) {
  return m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) - m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0)) +
         m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
}

const Instance& instance_named(const RenderScene& s, const std::string& name) {
  const auto it = std::find_if(s.instances.begin(), s.instances.end(), [&](const Instance& i) { return i.name == name; });
  if (it == s.instances.end()) throw std::runtime_error("no instance " + name);
  return *it;
}

const Material& material_named(const RenderScene& s, const std::string& name) {
  const auto it = std::find_if(s.materials.begin(), s.materials.end(), [&](const Material& m) { return m.name == name; });
  if (it == s.materials.end()) throw std::runtime_error("no material " + name);
  return *it;
}

}  // namespace

TEST(Gltf, BoxInAllThreeContainersIsTheSame) {
  const RenderScene glb = load("Box/glTF-Binary/Box.glb");
  const RenderScene ext = load("Box/glTF/Box.gltf");
  const RenderScene emb = load("Box/glTF-Embedded/Box.gltf");
  for (const RenderScene* s : {&glb, &ext, &emb}) {
    ASSERT_EQ(s->meshes.size(), 1u);
    EXPECT_EQ(s->meshes[0].triangles.size(), 12u);
    EXPECT_EQ(s->meshes[0].positions.size(), 24u);
    EXPECT_EQ(s->meshes[0].normals.size(), 24u);
    ASSERT_EQ(s->instances.size(), 1u);
    ASSERT_EQ(s->materials.size(), 1u);
    EXPECT_EQ(s->meshes[0].material, 0);
  }
  for (const RenderScene* s : {&ext, &emb}) {
    ASSERT_EQ(s->meshes[0].positions.size(), glb.meshes[0].positions.size());
    for (std::size_t i = 0; i < glb.meshes[0].positions.size(); ++i) {
      EXPECT_EQ(s->meshes[0].positions[i].x, glb.meshes[0].positions[i].x);
      EXPECT_EQ(s->meshes[0].positions[i].y, glb.meshes[0].positions[i].y);
      EXPECT_EQ(s->meshes[0].positions[i].z, glb.meshes[0].positions[i].z);
    }
    EXPECT_EQ(s->meshes[0].triangles, glb.meshes[0].triangles);
    EXPECT_EQ(s->instances[0].transform.m, glb.instances[0].transform.m);
  }
  // The Box's root node turns z-up into y-up: the unit cube stays a unit cube, centered.
  const auto b = glb.bounds();
  EXPECT_NEAR(b[0].x, -0.5, 1e-6);
  EXPECT_NEAR(b[1].y, 0.5, 1e-6);
  EXPECT_EQ(glb.source, sample("Box/glTF-Binary/Box.glb"));
}

TEST(Gltf, TriangleWithAndWithoutIndices) {
  const RenderScene a = load("Triangle/glTF/Triangle.gltf");
  const RenderScene b = load("TriangleWithoutIndices/glTF/TriangleWithoutIndices.gltf");
  for (const RenderScene* s : {&a, &b}) {
    ASSERT_EQ(s->meshes.size(), 1u);
    ASSERT_EQ(s->meshes[0].triangles.size(), 1u);
    EXPECT_EQ(s->meshes[0].triangles[0], (std::array<std::uint32_t, 3>{0, 1, 2}));
    ASSERT_EQ(s->meshes[0].positions.size(), 3u);
    EXPECT_TRUE(s->meshes[0].normals.empty());
    EXPECT_EQ(s->meshes[0].material, -1);
  }
  // The README's triangle: (0, 0, 0), (1, 0, 0), (0, 1, 0).
  EXPECT_EQ(a.meshes[0].positions[1].x, 1.0f);
  EXPECT_EQ(a.meshes[0].positions[2].y, 1.0f);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(a.meshes[0].positions[i].x, b.meshes[0].positions[i].x);
    EXPECT_EQ(a.meshes[0].positions[i].y, b.meshes[0].positions[i].y);
  }
}

TEST(Gltf, MeshPrimitiveModes) {
  const RenderScene s = load("MeshPrimitiveModes/glTF/MeshPrimitiveModes.gltf");
  // Triangles: 18 indices = 6; strip: 6 indices = 4; fan: 8 indices = 6. Points, lines,
  // line loop and line strip are skipped, each with a warning.
  ASSERT_EQ(s.meshes.size(), 3u);
  EXPECT_EQ(s.meshes[0].triangles.size(), 6u);
  EXPECT_EQ(s.meshes[1].triangles.size(), 4u);
  EXPECT_EQ(s.meshes[2].triangles.size(), 6u);
  EXPECT_EQ(s.instances.size(), 3u);
  const auto skipped = std::count_if(s.warnings.begin(), s.warnings.end(),
                                     [](const std::string& w) { return w.find("skipped") != std::string::npos; });
  EXPECT_EQ(skipped, 4);
  // The strip keeps one winding: every triangle of a flat strip faces the same way.
  const Mesh& strip = s.meshes[1];
  for (const auto& t : strip.triangles) {
    const Point3f a = strip.positions[t[0]], b = strip.positions[t[1]], c = strip.positions[t[2]];
    const float nz = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    EXPECT_GT(nz, 0.0f);
  }
  const Mesh& fan = s.meshes[2];
  for (const auto& t : fan.triangles) {
    const Point3f a = fan.positions[t[0]], b = fan.positions[t[1]], c = fan.positions[t[2]];
    EXPECT_GT((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x), 0.0f);
  }
}

TEST(Gltf, SimpleMeshesShareOneMesh) {
  const RenderScene s = load("SimpleMeshes/glTF/SimpleMeshes.gltf");
  ASSERT_EQ(s.meshes.size(), 1u);
  ASSERT_EQ(s.instances.size(), 2u);
  EXPECT_EQ(s.instances[0].mesh, 0u);
  EXPECT_EQ(s.instances[1].mesh, 0u);
  EXPECT_EQ(s.instances[0].transform(0, 3), 0.0);
  EXPECT_EQ(s.instances[1].transform(0, 3), 1.0);
}

TEST(Gltf, SimpleInstancingGivesOneInstancePerGpuInstance) {
  const RenderScene s = load("SimpleInstancing/glTF-Binary/SimpleInstancing.glb");
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].triangles.size(), 12u);
  EXPECT_EQ(s.instances.size(), 125u);
  for (const Instance& i : s.instances) EXPECT_GT(det3(i.transform), 0.0);
  std::size_t distinct = 0;
  for (std::size_t i = 0; i < s.instances.size(); ++i) {
    bool seen = false;
    for (std::size_t j = 0; j < i && !seen; ++j) seen = s.instances[j].transform.m == s.instances[i].transform.m;
    distinct += !seen;
  }
  EXPECT_EQ(distinct, 125u);
}

TEST(Gltf, NegativeScaleKeepsTheDeterminantSign) {
  const RenderScene s = load("NegativeScaleTest/glTF-Binary/NegativeScaleTest.glb");
  // From the JSON: NegativeScaleFront has scale (-1, -1, -1) (det -1) under a 180 degree
  // turn; ShinyMinus1 has scale -1 under a parent of scale -1 (det +1); Shiny1 only the
  // parent's (det -1); PositiveScaleTest none.
  EXPECT_LT(det3(instance_named(s, "NegativeScaleFront").transform), 0.0);
  EXPECT_LT(det3(instance_named(s, "NotShinyMinus1").transform), 0.0);
  EXPECT_LT(det3(instance_named(s, "Shiny1").transform), 0.0);
  EXPECT_GT(det3(instance_named(s, "ShinyMinus1").transform), 0.0);
  EXPECT_GT(det3(instance_named(s, "PositiveScaleTest").transform), 0.0);
  EXPECT_NEAR(det3(instance_named(s, "NegativeScaleFront").transform), -1.0, 1e-6);
}

TEST(Gltf, TextureSettingsPerAxisWrap) {
  const RenderScene s = load("TextureSettingsTest/glTF-Binary/TextureSettingsTest.glb");
  // Material -> texture -> sampler, from the JSON.
  const struct {
    const char* material;
    Wrap u, v;
  } expected[] = {
      {"TextureMirrorMaterialT", Wrap::repeat, Wrap::mirror}, {"TextureMirrorMaterialS", Wrap::mirror, Wrap::repeat},
      {"TextureRepeatMaterialT", Wrap::clamp, Wrap::repeat},  {"TextureClampMaterialT", Wrap::repeat, Wrap::clamp},
  };
  for (const auto& e : expected) {
    const Material& m = material_named(s, e.material);
    ASSERT_TRUE(m.base_color_texture.valid()) << e.material;
    const Texture& t = *s.textures[std::size_t(m.base_color_texture.texture)].texture;
    EXPECT_EQ(t.wrap_u(), e.u) << e.material;
    EXPECT_EQ(t.wrap_v(), e.v) << e.material;
    EXPECT_GT(t.levels(), 1) << "minFilter LINEAR_MIPMAP_LINEAR needs mips";
  }
  // 9 glTF textures over 3 images, all base color (sRGB); DoubleSidedTexture and
  // SingleSidedTexture are both (image 1, sampler 0), so 8 distinct combinations.
  EXPECT_EQ(s.textures.size(), 8u);
  EXPECT_EQ(material_named(s, "DoubleSidedMaterial").base_color_texture.texture,
            material_named(s, "SingleSidedMaterial").base_color_texture.texture);
  EXPECT_TRUE(material_named(s, "DoubleSidedMaterial").double_sided);
  EXPECT_FALSE(material_named(s, "SingleSidedMaterial").double_sided);
}

TEST(Gltf, BoxTexturedExternalPngWithMips) {
  for (const char* file : {"BoxTextured/glTF/BoxTextured.gltf", "BoxTextured/glTF-Binary/BoxTextured.glb"}) {
    const RenderScene s = load(file);
    ASSERT_EQ(s.textures.size(), 1u) << file;
    const Texture& t = *s.textures[0].texture;
    EXPECT_EQ(t.width(), 256);
    EXPECT_EQ(t.height(), 256);
    EXPECT_EQ(t.levels(), 9);  // 256 .. 1
    EXPECT_FALSE(s.textures[0].nearest);  // magFilter LINEAR
    ASSERT_EQ(s.materials.size(), 1u);
    EXPECT_EQ(s.materials[0].base_color_texture.texture, 0);
    EXPECT_EQ(s.meshes[0].uv0.size(), s.meshes[0].positions.size());
  }
}

TEST(Gltf, BoxTexturedNonPowerOfTwo) {
  const RenderScene s = load("BoxTexturedNonPowerOfTwo/glTF-Binary/BoxTexturedNonPowerOfTwo.glb");
  ASSERT_EQ(s.textures.size(), 1u);
  const Texture& t = *s.textures[0].texture;
  EXPECT_EQ(t.width(), 211);
  EXPECT_EQ(t.height(), 211);
  EXPECT_EQ(t.levels(), 8);  // 211 105 52 26 13 6 3 1
  EXPECT_EQ(t.level_width(t.levels() - 1), 1);
}

TEST(Gltf, VertexColors) {
  const RenderScene s = load("VertexColorTest/glTF-Binary/VertexColorTest.glb");
  const auto it = std::find_if(s.meshes.begin(), s.meshes.end(), [](const Mesh& m) { return !m.colors.empty(); });
  ASSERT_NE(it, s.meshes.end());
  EXPECT_EQ(it->colors.size(), it->positions.size());
  bool coloured = false;
  for (const auto& c : it->colors) coloured |= c[0] != c[1] || c[1] != c[2];
  EXPECT_TRUE(coloured);
}

TEST(Gltf, MultiUv) {
  const RenderScene s = load("MultiUVTest/glTF-Binary/MultiUVTest.glb");
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].uv1.size(), s.meshes[0].positions.size());
  const Material& m = s.materials[0];
  EXPECT_EQ(m.base_color_texture.texcoord, 0);
  EXPECT_EQ(m.emissive_texture.texcoord, 1);
  EXPECT_TRUE(m.emissive_texture.valid());
  EXPECT_EQ(m.emissive, (std::array<float, 3>{1, 1, 1}));
  // Two textures over two images, base color and emissive both sRGB.
  EXPECT_EQ(s.textures.size(), 2u);
  ASSERT_EQ(s.cameras.size(), 1u);
  EXPECT_NEAR(s.cameras[0].aspect, 1.7777777777777777, 1e-12);
}

TEST(Gltf, AlphaModes) {
  const RenderScene s = load("AlphaBlendModeTest/glTF-Binary/AlphaBlendModeTest.glb");
  EXPECT_EQ(material_named(s, "MatBlend").alpha_mode, AlphaMode::blend);
  EXPECT_EQ(material_named(s, "MatCutoff25").alpha_mode, AlphaMode::mask);
  EXPECT_FLOAT_EQ(material_named(s, "MatCutoff25").alpha_cutoff, 0.25f);
  EXPECT_FLOAT_EQ(material_named(s, "MatCutoff75").alpha_cutoff, 0.75f);
  EXPECT_FLOAT_EQ(material_named(s, "MatCutoffDefault").alpha_cutoff, 0.5f);
  EXPECT_EQ(material_named(s, "MatOpaque").alpha_mode, AlphaMode::opaque);
  EXPECT_TRUE(material_named(s, "MatBlend").double_sided);
  // MatBed: normal + occlusion/metallic-roughness (one image, linear) + base color (sRGB).
  const Material& bed = material_named(s, "MatBed");
  EXPECT_TRUE(bed.normal_texture.valid());
  EXPECT_TRUE(bed.occlusion_texture.valid());
  EXPECT_EQ(bed.occlusion_texture.texture, bed.metallic_roughness_texture.texture);  // same image, sampler, space
  EXPECT_NE(bed.base_color_texture.texture, bed.normal_texture.texture);
}

TEST(Gltf, UnlitIsParsedNotRejected) {
  const RenderScene s = load("UnlitTest/glTF-Binary/UnlitTest.glb");
  ASSERT_EQ(s.materials.size(), 2u);
  for (const Material& m : s.materials) EXPECT_TRUE(m.unlit);
  EXPECT_FLOAT_EQ(material_named(s, "Orange").base_color[1], 0.217637640824031f);
}

TEST(Gltf, Cameras) {
  const RenderScene s = load("Cameras/glTF/Cameras.gltf");
  ASSERT_EQ(s.cameras.size(), 2u);
  const Camera& p = s.cameras[0];
  EXPECT_EQ(p.type, Camera::Type::perspective);
  EXPECT_NEAR(p.yfov_deg, 0.7 * 180.0 / 3.14159265358979323846, 1e-12);
  EXPECT_EQ(p.aspect, 1.0);
  EXPECT_EQ(p.znear, 0.01);
  EXPECT_EQ(p.zfar, 100.0);
  EXPECT_EQ(p.camera_to_world(0, 3), 0.5);
  EXPECT_EQ(p.camera_to_world(2, 3), 3.0);
  const Camera& o = s.cameras[1];
  EXPECT_EQ(o.type, Camera::Type::orthographic);
  EXPECT_EQ(o.xmag, 1.0);
  EXPECT_EQ(o.ymag, 1.0);
  EXPECT_EQ(o.znear, 0.01);
  EXPECT_EQ(o.zfar, 100.0);
}

TEST(Gltf, OrientationTestNodeTransforms) {
  const RenderScene s = load("OrientationTest/glTF-Binary/OrientationTest.glb");
  // ArrowX1: translation (5, 0, 0), rotation quaternion (-0.30070576, 0, 0, 0.95371699),
  // scale (1, 0.99999994, 0.99999994). Independently: a rotation about x by
  // theta = 2 atan2(-0.30070576, 0.95371699), as cos / sin entries.
  const double theta = 2 * std::atan2(-0.30070576071739197, 0.9537169933319092);
  const double sy = 0.9999999403953552;
  const Mat4& a = instance_named(s, "ArrowX1").transform;
  const double expect[3][4] = {{1, 0, 0, 5},
                               {0, std::cos(theta) * sy, -std::sin(theta) * sy, 0},
                               {0, std::sin(theta) * sy, std::cos(theta) * sy, 0}};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(a(r, c), expect[r][c], 1e-7) << r << "," << c;
  // ArrowX2 by matrix (column-major in the file): translation (-5, 0, 0) in the last
  // column, and element [4 * 1 + 2] = 0.0871557 is row 2, column 1.
  const Mat4& b = instance_named(s, "ArrowX2").transform;
  EXPECT_EQ(b(0, 3), -5.0);
  EXPECT_EQ(b(2, 1), 0.08715572783347625);
  EXPECT_EQ(b(1, 2), -0.08715572783347625);
  EXPECT_EQ(b(3, 3), 1.0);
}

// ---- malformed files ----

namespace {

class GltfMalformed : public ::testing::Test {
 protected:
  void SetUp() override {
    m_dir = fs::temp_directory_path() / ("gfxcore_test_gltf_" + std::to_string(::getpid()));
    fs::create_directories(m_dir);
    // tri.bin: 3 float positions (36 bytes), then 3 uint16 indices 0 1 2 (6 bytes), padded to 44.
    std::vector<unsigned char> bin(44, 0);
    const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const std::uint16_t idx[3] = {0, 1, 2};
    std::memcpy(bin.data(), pos, sizeof pos);
    std::memcpy(bin.data() + 36, idx, sizeof idx);
    std::ofstream(m_dir / "tri.bin", std::ios::binary).write(reinterpret_cast<const char*>(bin.data()), 44);
  }
  void TearDown() override { fs::remove_all(m_dir); }

  // A valid triangle file with pieces replaced.
  std::string write(const std::string& name, const std::string& extra = "",
                    const std::string& uri = "tri.bin", std::size_t position_count = 3,
                    const std::string& index_view_length = "6") {
    const std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
      "nodes": [{"mesh": 0}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
      "buffers": [{"uri": ")" + uri + R"(", "byteLength": 44}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                      {"buffer": 0, "byteOffset": 36, "byteLength": )" + index_view_length + R"(}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": )" + std::to_string(position_count) +
                       R"(, "type": "VEC3"},
                    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}])" + extra + "}";
    const fs::path p = m_dir / name;
    std::ofstream(p) << json;
    return p.string();
  }
  void write_raw(const std::string& name, const std::string& text) { std::ofstream(m_dir / name) << text; }

  static void expect_error(const std::string& path, const std::string& fragment, bool file_error = false,
                           const io::LoadOptions& options = {}) {
    try {
      io::load_gltf(path, options);
      ADD_FAILURE() << path << " loaded";
    } catch (const io::FileError& e) {
      EXPECT_TRUE(file_error) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    } catch (const std::runtime_error& e) {
      EXPECT_FALSE(file_error) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  }

  fs::path m_dir;
};

}  // namespace

TEST_F(GltfMalformed, TheBaseFileLoads) {
  const RenderScene s = io::load_gltf(write("ok.gltf"));
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].triangles.size(), 1u);
}

TEST_F(GltfMalformed, MissingFile) { expect_error((m_dir / "nope.gltf").string(), "cannot open", true); }

// Issue 25: a folder opens as a stream; its read error used to escape without the path.
TEST_F(GltfMalformed, AFolderIsAFileError) {
  fs::create_directories(m_dir / "scene.gltf");
  expect_error((m_dir / "scene.gltf").string(), "it is a folder", true);
}

// Image files, in the folder of the malformed glTF files (tri.bin in it is a file, not a folder).
class ImageFiles : public GltfMalformed {};

// Issue 22: a write that cannot happen is a FileError naming the file, and leaves nothing.
TEST_F(ImageFiles, WriteErrorsAreFileErrorsAndLeaveNoFile) {
  const std::uint8_t pixels[3] = {1, 2, 3};
  for (const fs::path& p : {m_dir / "missing" / "a.png", m_dir / "a.unknown_ext", m_dir / "tri.bin" / "a.png"}) {
    try {
      io::write_image(p.string(), pixels, 1, 1, 3, io::PixelType::u8);
      ADD_FAILURE() << p << " written";
    } catch (const io::FileError& e) {
      EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
    }
    EXPECT_THROW(io::check_image_output(p.string()), io::FileError);
  }
  const std::vector<std::uint8_t> wide(65501 * 3);  // past libjpeg's limit, which would end the process
  EXPECT_THROW(io::write_image((m_dir / "a.jpg").string(), wide.data(), 65501, 1, 3, io::PixelType::u8), io::FileError);
  EXPECT_FALSE(fs::exists(m_dir / "a.jpg"));
  io::write_image((m_dir / "a.png").string(), pixels, 1, 1, 3, io::PixelType::u8);
  const io::Image back = io::read_image((m_dir / "a.png").string());
  EXPECT_EQ(back.bytes, std::vector<std::uint8_t>(pixels, pixels + 3));
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(m_dir)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"a.png", "tri.bin"}));  // no temporary file left
}

TEST_F(GltfMalformed, BadJson) {
  write_raw("bad.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [ ");
  expect_error((m_dir / "bad.gltf").string(), "load_gltf");
}

TEST_F(GltfMalformed, MissingBin) { expect_error(write("nobin.gltf", "", "missing.bin"), "missing.bin", true); }

// Issue 22: a model in m_dir/in names m_dir/tri.bin, beside its folder, in every spelling.
TEST_F(GltfMalformed, ReferencedFilesStayInTheModelsFolder) {
  fs::create_directories(m_dir / "in" / "sub");
  const std::string outside = (m_dir / "tri.bin").string();
  for (const std::string uri : {"../tri.bin", "..%2Ftri.bin", "sub/../../tri.bin", outside.c_str()}) {
    const std::string p = write("in/escape.gltf", "", uri);
    expect_error(p, "outside the model's folder", true);
    try {
      io::load_gltf(p);
    } catch (const io::FileError& e) {
      if (uri != outside) {
        EXPECT_EQ(std::string(e.what()).find(outside), std::string::npos) << e.what();
      }
    }
    io::LoadOptions allow;
    allow.allow_paths = {m_dir.string()};
    EXPECT_EQ(io::load_gltf(p, allow).meshes.size(), 1u) << uri;
  }
  io::LoadOptions missing;
  missing.allow_paths = {(m_dir / "nowhere").string()};
  EXPECT_THROW(io::load_gltf(write("in/ok.gltf", "", "../tri.bin"), missing), std::invalid_argument);
}

TEST_F(GltfMalformed, OnlyRegularFilesWithinTheByteLimit) {
  fs::create_directories(m_dir / "folder.bin");
  expect_error(write("dir.gltf", "", "folder.bin"), "folder.bin': it is a folder", true);
  expect_error(m_dir.string(), "it is a folder", true);
  io::LoadOptions small;
  const std::string p = write("small.gltf");
  small.max_file_bytes = fs::file_size(p) + 43;  // the model and 43 of tri.bin's 44 bytes
  expect_error(p, "tri.bin': is larger than the limit", true, small);
  small.max_file_bytes = fs::file_size(p) - 1;
  expect_error(p, "is larger than the limit", true, small);
}

// Issue 22: tinygltf's recursive JSON parser overflowed the stack on deep nesting.
TEST_F(GltfMalformed, DeepJsonIsRefusedBeforeParsing) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  expect_error(write("deep.gltf", R"(, "extras": )" + deep), "nested deeper than 64 levels");
  // brackets inside a string are text, not nesting
  EXPECT_EQ(io::load_gltf(write("deep_string.gltf", R"(, "extras": ")" + std::string(100000, '[') + R"(")")).meshes.size(),
            1u);
}

// Issue 22: a BIN chunk declared past the end of the file made bytes past it vertex data.
TEST_F(GltfMalformed, GlbChunksStayInsideTheFile) {
  std::ifstream in(sample("Box/glTF-Binary/Box.glb"), std::ios::binary);
  std::vector<char> glb((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(glb.size(), 28u);
  std::uint32_t json = 0, bin = 0;
  std::memcpy(&json, glb.data() + 12, 4);
  std::memcpy(&bin, glb.data() + 20 + json, 4);
  bin += 4;
  std::memcpy(glb.data() + 20 + json, &bin, 4);
  std::ofstream(m_dir / "past.glb", std::ios::binary).write(glb.data(), std::streamsize(glb.size()));
  expect_error((m_dir / "past.glb").string(), "past the end of the file");
}

TEST_F(GltfMalformed, DecodeBudgetFollowsLoadOptions) {
  const std::string p = write("budget.gltf");
  io::LoadOptions tight;
  tight.decode_bytes_base = 3 * 3 * 8 - 1;  // one byte short of the positions as doubles
  tight.decode_bytes_per_input_byte = 0;
  expect_error(p, "POSITION (accessor 0): decoding would pass the decode budget of 71 bytes", false, tight);
  tight.decode_bytes_per_input_byte = 1000;  // 1000 times the model and tri.bin is plenty
  EXPECT_EQ(io::load_gltf(p, tight).meshes.size(), 1u);
  tight.max_decode_bytes = 71;  // the cap wins over the growth
  expect_error(p, "decode budget of 71 bytes", false, tight);
}

TEST_F(GltfMalformed, AccessorPastTheBufferViewEnd) {
  expect_error(write("long.gltf", "", "tri.bin", 4), "run past the end of buffer view 0");
}

TEST_F(GltfMalformed, BufferViewPastTheBufferEnd) {
  expect_error(write("view.gltf", "", "tri.bin", 3, "100"), "buffer");
}

TEST_F(GltfMalformed, IndexOutOfRange) {
  write("ok.gltf");
  // indices 0 1 5 in a copy of the buffer
  std::ifstream in(m_dir / "tri.bin", std::ios::binary);
  std::vector<char> bin((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::uint16_t five = 5;
  std::memcpy(bin.data() + 40, &five, 2);
  std::ofstream(m_dir / "tri5.bin", std::ios::binary).write(bin.data(), std::streamsize(bin.size()));
  expect_error(write("index.gltf", "", "tri5.bin"), "index 5 at position 2 >= vertex count 3");
}

TEST_F(GltfMalformed, RequiredUnknownExtension) {
  const std::string p = write("ext.gltf", R"(, "extensionsUsed": ["KHR_draco_mesh_compression"],
    "extensionsRequired": ["KHR_draco_mesh_compression"])");
  expect_error(p, "KHR_draco_mesh_compression");
}

TEST_F(GltfMalformed, NodeCycle) {
  write_raw("cycle.gltf", R"({"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}],
    "nodes": [{"children": [1]}, {"children": [0]}]})");
  expect_error((m_dir / "cycle.gltf").string(), "not a tree");
}

// Issue 22: without a scene every node was a child, so the cycle loaded as an empty scene.
TEST_F(GltfMalformed, NodeCycleWithoutARoot) {
  write_raw("noroot.gltf", R"({"asset": {"version": "2.0"}, "nodes": [{"children": [1]}, {"children": [0]}]})");
  expect_error((m_dir / "noroot.gltf").string(), "no root node");
}

// Issue 22: the loader took the ior add_material refuses.
TEST_F(GltfMalformed, MaterialFactorsFollowTheApiRules) {
  for (const char* ior : {"-5", "0"}) {
    const std::string p = write("ior.gltf", std::string(R"(, "materials": [{"extensions": {
      "KHR_materials_transmission": {"transmissionFactor": 1}, "KHR_materials_ior": {"ior": )") + ior + "}}}]");
    expect_error(p, "material 0: ior must be finite and >= 1");
  }
  Material m;
  m.ior = 0;
  EXPECT_NE(material_problem(m).find("ior"), std::string::npos);
  m.ior = 1;
  EXPECT_EQ(material_problem(m), "");
}

TEST_F(GltfMalformed, CountMismatch) {
  const std::string p = write("count.gltf");
  std::ifstream in(p);
  std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  // A NORMAL of 2 elements for 3 positions.
  const std::string position = R"("POSITION": 0})";
  json.replace(json.find(position), position.size(), R"("POSITION": 0, "NORMAL": 2})");
  json.replace(json.rfind("]"), 1, R"(, {"bufferView": 0, "componentType": 5126, "count": 2, "type": "VEC3"}])");
  std::ofstream(p) << json;
  expect_error(p, "NORMAL has 2 elements, POSITION has 3");
}

TEST_F(GltfMalformed, CameraOutOfRange) {
  write_raw("cam.gltf", R"({"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"camera": 0}],
    "cameras": [{"type": "perspective", "perspective": {"yfov": -1.0, "znear": 0.1}}]})");
  expect_error((m_dir / "cam.gltf").string(), "out-of-range parameters");
}

TEST_F(GltfMalformed, ZeroScaleNodeIsNotDrawn) {
  const std::string p = write("zero.gltf");
  std::ifstream in(p);
  std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  const std::string node = R"({"mesh": 0})";
  json.replace(json.find(node), node.size(), R"({"mesh": 0, "scale": [0, 0, 0]})");
  std::ofstream(p) << json;
  const RenderScene s = io::load_gltf(p);
  EXPECT_EQ(s.meshes.size(), 1u);
  EXPECT_TRUE(s.instances.empty());
  ASSERT_FALSE(s.warnings.empty());
  EXPECT_NE(s.warnings.back().find("zero scale"), std::string::npos);
}

// Interleaved (byteStride) positions and normalized uint16 uv, normalized uint8 colors,
// uint8 indices, and a sparse substitution into the positions.
TEST_F(GltfMalformed, StridedNormalizedSparseAccessors) {
  std::vector<unsigned char> bin(80, 0);
  auto put = [&](std::size_t at, const void* p, std::size_t n) { std::memcpy(bin.data() + at, p, n); };
  const float pos[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const std::uint16_t uv[3][2] = {{0, 0}, {65535, 0}, {32768, 65535}};
  for (int v = 0; v < 3; ++v) {
    put(std::size_t(16 * v), pos[v], 12);
    put(std::size_t(16 * v + 12), uv[v], 4);
  }
  const std::uint8_t color[12] = {255, 0, 0, 255, 0, 255, 0, 128, 0, 0, 255, 0};
  put(48, color, 12);
  const std::uint8_t idx[3] = {0, 1, 2}, sparse_index = 1;
  put(60, idx, 3);
  put(64, &sparse_index, 1);
  const float sparse_value[3] = {7, 8, 9};
  put(68, sparse_value, 12);
  std::ofstream(m_dir / "rich.bin", std::ios::binary).write(reinterpret_cast<const char*>(bin.data()), 80);
  write_raw("rich.gltf", R"({"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1, "COLOR_0": 2}, "indices": 3}]}],
    "buffers": [{"uri": "rich.bin", "byteLength": 80}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48, "byteStride": 16},
                    {"buffer": 0, "byteOffset": 48, "byteLength": 12},
                    {"buffer": 0, "byteOffset": 60, "byteLength": 3},
                    {"buffer": 0, "byteOffset": 64, "byteLength": 1},
                    {"buffer": 0, "byteOffset": 68, "byteLength": 12}],
    "accessors": [
      {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
       "sparse": {"count": 1, "indices": {"bufferView": 3, "componentType": 5121}, "values": {"bufferView": 4}}},
      {"bufferView": 0, "byteOffset": 12, "componentType": 5123, "normalized": true, "count": 3, "type": "VEC2"},
      {"bufferView": 1, "componentType": 5121, "normalized": true, "count": 3, "type": "VEC4"},
      {"bufferView": 2, "componentType": 5121, "count": 3, "type": "SCALAR"}]})");
  const RenderScene s = io::load_gltf((m_dir / "rich.gltf").string());
  ASSERT_EQ(s.meshes.size(), 1u);
  const Mesh& m = s.meshes[0];
  ASSERT_EQ(m.positions.size(), 3u);
  EXPECT_EQ(m.positions[0].x, 0.0f);
  EXPECT_EQ(m.positions[1].x, 7.0f);  // the sparse substitution
  EXPECT_EQ(m.positions[1].y, 8.0f);
  EXPECT_EQ(m.positions[1].z, 9.0f);
  EXPECT_EQ(m.positions[2].y, 1.0f);
  ASSERT_EQ(m.uv0.size(), 3u);
  EXPECT_EQ(m.uv0[1].x, 1.0f);
  EXPECT_FLOAT_EQ(m.uv0[2].x, 32768.0f / 65535.0f);
  EXPECT_EQ(m.uv0[2].y, 1.0f);
  ASSERT_EQ(m.colors.size(), 3u);
  EXPECT_EQ(m.colors[0], (std::array<float, 4>{1, 0, 0, 1}));
  EXPECT_FLOAT_EQ(m.colors[1][3], 128.0f / 255.0f);
  EXPECT_EQ(m.colors[2][3], 0.0f);
  EXPECT_EQ(m.triangles.size(), 1u);
  // A stride shorter than the element is an error, not an overlapping read.
  std::ifstream in(m_dir / "rich.gltf");
  std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  json.replace(json.find("\"byteStride\": 16"), 16, "\"byteStride\": 8");
  std::ofstream(m_dir / "stride.gltf") << json;
  expect_error((m_dir / "stride.gltf").string(), "byteStride 8");
}

// Every prefix of a .glb (and of a .gltf) fails cleanly or loads; byte flips too.
TEST(GltfFuzz, TruncatedAndFlippedInputs) {
  const fs::path dir = fs::temp_directory_path() / ("gfxcore_fuzz_gltf_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  for (const char* rel : {"BoxTextured/glTF-Binary/BoxTextured.glb", "Box/glTF-Embedded/Box.gltf"}) {
    std::ifstream in(sample(rel), std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string out = (dir / fs::path(rel).filename()).string();
    auto attempt = [&](const std::vector<char>& data) {
      std::ofstream(out, std::ios::binary).write(data.data(), std::streamsize(data.size()));
      try {
        const RenderScene s = io::load_gltf(out);
        s.validate();
      } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(out), std::string::npos) << e.what();
      }
    };
    for (std::size_t n = 0; n < bytes.size(); n += 1 + bytes.size() / 97) attempt({bytes.begin(), bytes.begin() + std::ptrdiff_t(n)});
    std::mt19937 rng(12345);
    for (int k = 0; k < 200; ++k) {
      std::vector<char> data = bytes;
      for (int f = 0; f < 4; ++f) data[rng() % data.size()] = char(rng());
      attempt(data);
    }
  }
  fs::remove_all(dir);
}

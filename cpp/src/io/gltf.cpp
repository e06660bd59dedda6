// glTF 2.0 scenes through tinygltf (gfxcore/io.h: load_gltf).
//
// tinygltf (Debian's compiled libtinygltf, 2.7 or newer) parses the JSON, loads buffers
// and reads image files; it does not decode images here (our callback keeps the encoded
// bytes, OpenImageIO decodes each used image once). Every index and range that points into
// the model is checked before use (gltf_accessor.h).
#include <gfxcore/io.h>

#include "file_access.h"
#include "gltf_accessor.h"
#include "gltf_container.h"
#include "gltf_files.h"
#include "image_decode.h"

#include <gfxcore/shading.h>

#include <tiny_gltf.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <system_error>
#include <tuple>
#include <utility>

namespace gfxcore::io {
namespace {

using gltf::fail;

// Extensions a file may require: everything the loader implements.
constexpr const char* kSupported[] = {
    "KHR_lights_punctual",        "KHR_materials_unlit", "KHR_materials_transmission",
    "KHR_materials_ior",          "KHR_materials_emissive_strength", "EXT_mesh_gpu_instancing"};

// tinygltf's image callback: keep the encoded bytes of a uri (file or data:) image. Images
// in buffer views are left alone: tinygltf passes their bytes unchecked against the
// buffer, so the loader reads them itself through a checked view.
bool keep_encoded(tinygltf::Image* image, const int, std::string*, std::string*, int, int, const unsigned char* bytes,
                  int size, void*) {
  if (image->bufferView >= 0) return true;
  if (bytes != nullptr && size > 0) image->image.assign(bytes, bytes + size);
  image->as_is = true;
  return true;
}

// ---- small helpers over tinygltf values ----

double number(const tinygltf::Value& object, const char* key, double fallback) {
  if (!object.IsObject() || !object.Has(key)) return fallback;
  const tinygltf::Value& v = object.Get(key);
  return v.IsNumber() ? v.GetNumberAsDouble() : fallback;
}

const tinygltf::Value* extension(const tinygltf::ExtensionMap& map, const char* name) {
  const auto it = map.find(name);
  return it == map.end() ? nullptr : &it->second;
}

std::string quoted(const std::string& name) { return name.empty() ? std::string() : " '" + name + "'"; }

// ---- transforms (double precision throughout) ----

Mat4 quaternion_matrix(double x, double y, double z, double w) {
  Mat4 r = Mat4::identity();
  r(0, 0) = 1 - 2 * (y * y + z * z), r(0, 1) = 2 * (x * y - z * w), r(0, 2) = 2 * (x * z + y * w);
  r(1, 0) = 2 * (x * y + z * w), r(1, 1) = 1 - 2 * (x * x + z * z), r(1, 2) = 2 * (y * z - x * w);
  r(2, 0) = 2 * (x * z - y * w), r(2, 1) = 2 * (y * z + x * w), r(2, 2) = 1 - 2 * (x * x + y * y);
  return r;
}

// T * R * S, the quaternion normalized (glTF requires unit quaternions; files round them).
Mat4 trs(const double t[3], const double q[4], const double s[3], const std::string& file, const std::string& what) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!(n > 0) || !std::isfinite(n)) fail(file, what + ": rotation is not a non-zero finite quaternion");
  Mat4 m = quaternion_matrix(q[0] / n, q[1] / n, q[2] / n, q[3] / n);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) *= s[c];
    m(r, 3) = t[r];
  }
  return m;
}

Mat4 local_transform(const tinygltf::Node& node, const std::string& file, const std::string& what) {
  if (!node.matrix.empty()) {
    if (node.matrix.size() != 16) fail(file, what + ": matrix must have 16 numbers");
    Mat4 m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = node.matrix[std::size_t(c * 4 + r)];  // glTF is column-major
    return m;
  }
  double t[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
  auto take = [&](const std::vector<double>& v, double* out, std::size_t n, const char* name) {
    if (v.empty()) return;
    if (v.size() != n) fail(file, what + ": " + name + " must have " + std::to_string(n) + " numbers");
    std::copy(v.begin(), v.end(), out);
  };
  take(node.translation, t, 3, "translation");
  take(node.rotation, q, 4, "rotation");
  take(node.scale, s, 3, "scale");
  return trs(t, q, s, file, what);
}

Point3d apply_point(const Mat4& m, double x, double y, double z) {
  return {m(0, 0) * x + m(0, 1) * y + m(0, 2) * z + m(0, 3), m(1, 0) * x + m(1, 1) * y + m(1, 2) * z + m(1, 3),
          m(2, 0) * x + m(2, 1) * y + m(2, 2) * z + m(2, 3)};
}

// ---- primitives to triangle lists ----

std::vector<std::array<std::uint32_t, 3>> triangulate(const std::vector<std::uint32_t>& v, int mode) {
  std::vector<std::array<std::uint32_t, 3>> out;
  const std::size_t n = v.size();
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    out.reserve(n / 3);
    for (std::size_t i = 0; i + 2 < n; i += 3) out.push_back({v[i], v[i + 1], v[i + 2]});
  } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
    // glTF 2.0 section 3.7.2.1: p_i = {v_i, v_(i + 1 + i % 2), v_(i + 2 - i % 2)}.
    for (std::size_t i = 0; i + 2 < n; ++i) out.push_back({v[i], v[i + 1 + i % 2], v[i + 2 - i % 2]});
  } else {  // fan: p_i = {v_(i + 1), v_(i + 2), v_0}
    for (std::size_t i = 0; i + 2 < n; ++i) out.push_back({v[i + 1], v[i + 2], v[0]});
  }
  return out;
}

// ---- the loader of one model ----

class Loader {
 public:
  Loader(const tinygltf::Model& model, std::string file, const gltf::FileAccess& files, std::uint64_t budget)
      : m_model(model), m_file(std::move(file)), m_files(files), m_budget(budget, m_file) {}

  RenderScene run(const std::string& tinygltf_warnings);

 private:
  void check_extensions();
  Material material(int index);
  TextureRef texture_ref(int texture, int texcoord, bool srgb, const std::string& where);
  std::int32_t texture(int index, bool srgb, const std::string& where);
  const Image& image(int index);
  const std::vector<std::uint32_t>& mesh(int index);
  std::optional<Mesh> primitive(const tinygltf::Primitive& p, const std::string& where);
  void walk_scene();
  void visit(int node, const Mat4& world);
  void add_instances(const tinygltf::Node& node, const Mat4& world, const std::string& where);
  void add_camera(const tinygltf::Node& node, const Mat4& world, const std::string& where);
  void add_light(const tinygltf::Node& node, const Mat4& world, const std::string& where);

  const tinygltf::Model& m_model;
  std::string m_file;
  const gltf::FileAccess& m_files;
  gltf::Budget m_budget;
  RenderScene m_scene;
  std::vector<std::optional<std::vector<std::uint32_t>>> m_meshes;  // glTF mesh -> our meshes
  std::vector<std::optional<Image>> m_images;
  std::map<std::tuple<int, int, bool>, std::int32_t> m_textures;  // (image, sampler, sRGB) -> texture
  std::vector<bool> m_visited;
};

RenderScene Loader::run(const std::string& tinygltf_warnings) {
  m_scene.source = m_file;
  for (std::size_t a = 0, b; a < tinygltf_warnings.size(); a = b + 1) {
    b = std::min(tinygltf_warnings.find('\n', a), tinygltf_warnings.size());
    if (b > a) m_scene.warnings.push_back("tinygltf: " + tinygltf_warnings.substr(a, b - a));
  }
  check_extensions();
  m_meshes.resize(m_model.meshes.size());
  m_images.resize(m_model.images.size());
  // The builder (RenderScene::add_*) checks every element as it is added.
  try {
    for (std::size_t i = 0; i < m_model.materials.size(); ++i) m_scene.add_material(material(int(i)));
    walk_scene();
  } catch (const std::invalid_argument& e) {
    fail(m_file, e.what());
  } catch (const std::out_of_range& e) {
    fail(m_file, e.what());
  }
  return std::move(m_scene);
}

bool supported(const std::string& extension) {
  return std::any_of(std::begin(kSupported), std::end(kSupported), [&](const char* s) { return extension == s; });
}

void Loader::check_extensions() {
  for (const std::string& e : m_model.extensionsRequired)
    if (!supported(e)) fail(m_file, "extensionsRequired names '" + e + "', which gfxcore does not support");
  for (const std::string& e : m_model.extensionsUsed)
    if (!supported(e)) m_scene.warnings.push_back("extension '" + e + "' is not supported; ignored");
}

// ---- materials and textures ----

Material Loader::material(int index) {
  const tinygltf::Material& g = m_model.materials[std::size_t(index)];
  const std::string where = "material " + std::to_string(index) + quoted(g.name);
  Material m;
  m.name = g.name;
  const tinygltf::PbrMetallicRoughness& pbr = g.pbrMetallicRoughness;
  if (pbr.baseColorFactor.size() != 4) fail(m_file, where + ": baseColorFactor must have 4 numbers");
  for (int c = 0; c < 4; ++c) m.base_color[c] = float(pbr.baseColorFactor[std::size_t(c)]);
  m.base_color_texture = texture_ref(pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord, true, where);
  m.metallic = float(pbr.metallicFactor);
  m.roughness = float(pbr.roughnessFactor);
  m.metallic_roughness_texture =
      texture_ref(pbr.metallicRoughnessTexture.index, pbr.metallicRoughnessTexture.texCoord, false, where);
  if (!g.emissiveFactor.empty()) {
    if (g.emissiveFactor.size() != 3) fail(m_file, where + ": emissiveFactor must have 3 numbers");
    for (int c = 0; c < 3; ++c) m.emissive[c] = float(g.emissiveFactor[std::size_t(c)]);
  }
  m.emissive_texture = texture_ref(g.emissiveTexture.index, g.emissiveTexture.texCoord, true, where);
  m.normal_texture = texture_ref(g.normalTexture.index, g.normalTexture.texCoord, false, where);
  m.normal_scale = float(g.normalTexture.scale);
  m.occlusion_texture = texture_ref(g.occlusionTexture.index, g.occlusionTexture.texCoord, false, where);
  m.occlusion_strength = float(g.occlusionTexture.strength);
  if (g.alphaMode == "OPAQUE" || g.alphaMode.empty()) m.alpha_mode = AlphaMode::opaque;
  else if (g.alphaMode == "MASK") m.alpha_mode = AlphaMode::mask;
  else if (g.alphaMode == "BLEND") m.alpha_mode = AlphaMode::blend;
  else fail(m_file, where + ": unknown alphaMode '" + g.alphaMode + "'");
  m.alpha_cutoff = float(g.alphaCutoff);
  m.double_sided = g.doubleSided;
  m.unlit = extension(g.extensions, "KHR_materials_unlit") != nullptr;
  if (const tinygltf::Value* e = extension(g.extensions, "KHR_materials_transmission"))
    m.transmission = float(number(*e, "transmissionFactor", 0.0));
  if (const tinygltf::Value* e = extension(g.extensions, "KHR_materials_ior")) m.ior = float(number(*e, "ior", 1.5));
  if (const tinygltf::Value* e = extension(g.extensions, "KHR_materials_emissive_strength")) {
    const float k = float(number(*e, "emissiveStrength", 1.0));
    for (float& c : m.emissive) c *= k;
  }
  if (const std::string why = material_problem(m); !why.empty()) fail(m_file, where + ": " + why);
  return m;
}

TextureRef Loader::texture_ref(int texture_index, int texcoord, bool srgb, const std::string& where) {
  TextureRef r;
  if (texture_index < 0) return r;
  if (texcoord < 0 || texcoord > 1) {
    m_scene.warnings.push_back(where + ": texCoord " + std::to_string(texcoord) +
                               " (only TEXCOORD_0 and _1 are loaded); texture dropped");
    return r;
  }
  r.texture = texture(texture_index, srgb, where);
  r.texcoord = texcoord;
  return r;
}

Wrap wrap_mode(int gl, const std::string& file, const std::string& where) {
  switch (gl) {
    case TINYGLTF_TEXTURE_WRAP_REPEAT: return Wrap::repeat;
    case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE: return Wrap::clamp;
    case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT: return Wrap::mirror;
    default: fail(file, where + ": unknown wrap mode " + std::to_string(gl));
  }
}

// RGB(A) texels from 1 to 4 channels (grey to RGB, grey + alpha to RGBA), so that every
// material slot finds its channel (metallic-roughness reads G and B).
template <class T>
std::vector<T> expand_grey(const T* px, std::size_t pixels, int channels, int& out_channels) {
  out_channels = channels <= 2 ? channels + 2 : channels;
  std::vector<T> out(pixels * std::size_t(out_channels));
  for (std::size_t i = 0; i < pixels; ++i)
    for (int c = 0; c < out_channels; ++c) {
      const int from = channels > 2 ? c : (c < 3 ? 0 : 1);
      out[i * out_channels + c] = px[i * channels + from];
    }
  return out;
}

std::int32_t Loader::texture(int index, bool srgb, const std::string& where) {
  if (std::size_t(index) >= m_model.textures.size())
    fail(m_file, where + ": texture " + std::to_string(index) + " out of range (" +
                     std::to_string(m_model.textures.size()) + " textures)");
  const tinygltf::Texture& t = m_model.textures[std::size_t(index)];
  if (t.source < 0) {  // e.g. only a KHR_texture_basisu or EXT_texture_webp source
    m_scene.warnings.push_back(where + ": texture " + std::to_string(index) + " has no core image source; dropped");
    return -1;
  }
  if (std::size_t(t.source) >= m_model.images.size())
    fail(m_file, where + ": texture " + std::to_string(index) + " names image " + std::to_string(t.source) + " of " +
                     std::to_string(m_model.images.size()));
  if (t.sampler >= 0 && std::size_t(t.sampler) >= m_model.samplers.size())
    fail(m_file, where + ": texture " + std::to_string(index) + " names sampler " + std::to_string(t.sampler) +
                     " of " + std::to_string(m_model.samplers.size()));
  const auto key = std::make_tuple(t.source, t.sampler, srgb);
  if (const auto it = m_textures.find(key); it != m_textures.end()) return it->second;

  const tinygltf::Sampler s = t.sampler >= 0 ? m_model.samplers[std::size_t(t.sampler)] : tinygltf::Sampler();
  const std::string swhere = "sampler " + std::to_string(t.sampler);
  const Wrap wrap_u = wrap_mode(s.wrapS, m_file, swhere), wrap_v = wrap_mode(s.wrapT, m_file, swhere);
  const bool mipmaps = s.minFilter != TINYGLTF_TEXTURE_FILTER_NEAREST && s.minFilter != TINYGLTF_TEXTURE_FILTER_LINEAR;
  const Image& img = image(t.source);
  const std::size_t pixels = std::size_t(img.width) * std::size_t(img.height);
  int channels = img.channels;
  // the RGB(A) copy, then the float texture with its mip pyramid (under twice the base level)
  const std::uint64_t out_channels = std::uint64_t(img.channels <= 2 ? img.channels + 2 : img.channels);
  const std::uint64_t sample = img.type == PixelType::u8 ? 1 : 4;
  m_budget.charge(pixels, out_channels * (sample + 2 * sizeof(float)), where + ": image " + std::to_string(t.source));
  std::shared_ptr<const Texture> tex;
  try {
    if (img.type == PixelType::u8) {
      std::vector<std::uint8_t> px = expand_grey(img.bytes.data(), pixels, img.channels, channels);
      tex = std::make_shared<const Texture>(
          Texture::from_u8(px.data(), img.width, img.height, channels, srgb, wrap_u, wrap_v, mipmaps));
    } else {
      std::vector<float> px =
          expand_grey(reinterpret_cast<const float*>(img.bytes.data()), pixels, img.channels, channels);
      if (srgb)
        for (std::size_t i = 0; i < px.size(); ++i)
          if (i % std::size_t(channels) != 3) px[i] = shading::srgb_decode(px[i]);
      tex = std::make_shared<const Texture>(px.data(), img.width, img.height, channels, wrap_u, wrap_v, mipmaps);
    }
  } catch (const std::invalid_argument& e) {
    fail(m_file, "image " + std::to_string(t.source) + ": " + e.what());
  }
  const tinygltf::Image& gi = m_model.images[std::size_t(t.source)];
  SceneTexture st;
  st.name = !t.name.empty() ? t.name : !gi.name.empty() ? gi.name : gi.uri;
  st.texture = std::move(tex);
  st.nearest = s.magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST;
  const auto made = std::int32_t(m_scene.add_texture(std::move(st)));
  m_textures.emplace(key, made);
  return made;
}

const Image& Loader::image(int index) {
  std::optional<Image>& slot = m_images[std::size_t(index)];
  if (slot) return *slot;
  const tinygltf::Image& g = m_model.images[std::size_t(index)];
  const std::string& label = g.uri.empty() || g.uri.rfind("data:", 0) == 0 ? g.name : g.uri;
  const std::string where = "image " + std::to_string(index) + (label.empty() ? "" : " (" + label + ")");
  gltf::ByteRange bytes;
  if (g.bufferView >= 0) {
    bytes = gltf::buffer_view_bytes(m_model, g.bufferView, m_file, where);
  } else if (!g.image.empty()) {
    bytes = {g.image.data(), g.image.size()};
  } else if (!g.uri.empty() && g.uri.rfind("data:", 0) != 0) {
    const std::string uri = files::percent_decoded(g.uri);
    const auto it = m_files.refused.find(uri);
    throw FileError("load_gltf: '" + m_file + "': " + where + ": file '" + gltf::printable(uri) + "': " +
                    (it != m_files.refused.end() ? it->second : std::string("could not be read")));
  } else {
    fail(m_file, where + ": no image data");
  }
  try {
    slot = decode_image(where, bytes.data, bytes.size, m_budget.left());
    m_budget.charge(slot->bytes.size(), 1, where);
  } catch (const std::runtime_error& e) {
    fail(m_file, e.what());
  }
  return *slot;
}

// ---- meshes ----

const std::vector<std::uint32_t>& Loader::mesh(int index) {
  if (index < 0 || std::size_t(index) >= m_model.meshes.size())
    fail(m_file, "mesh " + std::to_string(index) + " out of range (" + std::to_string(m_model.meshes.size()) +
                     " meshes)");
  std::optional<std::vector<std::uint32_t>>& slot = m_meshes[std::size_t(index)];
  if (slot) return *slot;
  slot.emplace();
  const tinygltf::Mesh& g = m_model.meshes[std::size_t(index)];
  for (std::size_t k = 0; k < g.primitives.size(); ++k) {
    const std::string where = "mesh " + std::to_string(index) + quoted(g.name) + " primitive " + std::to_string(k);
    std::optional<Mesh> m = primitive(g.primitives[k], where);
    if (!m) continue;
    m->name = g.primitives.size() == 1 ? g.name : g.name + "/" + std::to_string(k);
    slot->push_back(m_scene.add_mesh(std::move(*m)));
  }
  return *slot;
}

template <class T, class F>
void attribute(const tinygltf::Model& model, const tinygltf::Primitive& p, const char* name,
               std::initializer_list<int> types, std::size_t vertices, const std::string& file,
               const std::string& where, gltf::Budget& budget, std::vector<T>& out, F&& convert) {
  const auto it = p.attributes.find(name);
  if (it == p.attributes.end()) return;
  const gltf::AccessorData d = gltf::read_accessor(model, it->second, types, file, where + " " + name, budget);
  if (d.count != vertices)
    fail(file, where + ": " + name + " has " + std::to_string(d.count) + " elements, POSITION has " +
                   std::to_string(vertices));
  budget.charge(d.count, sizeof(T), where + " " + name);
  out.resize(d.count);
  for (std::size_t i = 0; i < d.count; ++i) out[i] = convert(&d.values[i * std::size_t(d.components)], d.components);
}

std::optional<Mesh> Loader::primitive(const tinygltf::Primitive& p, const std::string& where) {
  const int mode = p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode;
  if (mode == TINYGLTF_MODE_POINTS || mode == TINYGLTF_MODE_LINE || mode == TINYGLTF_MODE_LINE_LOOP ||
      mode == TINYGLTF_MODE_LINE_STRIP) {
    m_scene.warnings.push_back(where + ": mode " + std::to_string(mode) + (mode == 0 ? " (points)" : " (lines)") +
                               " skipped");
    return std::nullopt;
  }
  if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN)
    fail(m_file, where + ": unknown mode " + std::to_string(mode));
  if (p.attributes.find("POSITION") == p.attributes.end()) fail(m_file, where + ": no POSITION attribute");
  Mesh m;
  using gltf::read_accessor;
  const gltf::AccessorData pos =
      read_accessor(m_model, p.attributes.at("POSITION"), {TINYGLTF_TYPE_VEC3}, m_file, where + " POSITION", m_budget);
  const std::size_t n = pos.count;
  if (n > std::size_t(UINT32_MAX)) fail(m_file, where + ": too many vertices");
  m_budget.charge(n, sizeof(Point3f), where + " POSITION");
  m.positions.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    m.positions[i] = {float(pos.values[3 * i]), float(pos.values[3 * i + 1]), float(pos.values[3 * i + 2])};
  auto v3 = [](const double* v, int) { return Vector3f{float(v[0]), float(v[1]), float(v[2])}; };
  auto v4 = [](const double* v, int c) {
    return std::array<float, 4>{float(v[0]), float(v[1]), float(v[2]), c == 4 ? float(v[3]) : 1.0f};
  };
  auto v2 = [](const double* v, int) { return Vec2f{float(v[0]), float(v[1])}; };
  attribute(m_model, p, "NORMAL", {TINYGLTF_TYPE_VEC3}, n, m_file, where, m_budget, m.normals, v3);
  attribute(m_model, p, "TANGENT", {TINYGLTF_TYPE_VEC4}, n, m_file, where, m_budget, m.tangents, v4);
  attribute(m_model, p, "TEXCOORD_0", {TINYGLTF_TYPE_VEC2}, n, m_file, where, m_budget, m.uv0, v2);
  attribute(m_model, p, "TEXCOORD_1", {TINYGLTF_TYPE_VEC2}, n, m_file, where, m_budget, m.uv1, v2);
  attribute(m_model, p, "COLOR_0", {TINYGLTF_TYPE_VEC3, TINYGLTF_TYPE_VEC4}, n, m_file, where, m_budget, m.colors, v4);

  std::vector<std::uint32_t> indices;
  if (p.indices >= 0) {
    indices = gltf::read_indices(m_model, p.indices, m_file, where + " indices", m_budget);
    for (std::size_t i = 0; i < indices.size(); ++i)
      if (indices[i] >= n)
        fail(m_file, where + ": index " + std::to_string(indices[i]) + " at position " + std::to_string(i) +
                         " >= vertex count " + std::to_string(n));
  } else {
    m_budget.charge(n, sizeof(std::uint32_t), where + " indices");
    indices.resize(n);
    for (std::size_t i = 0; i < n; ++i) indices[i] = std::uint32_t(i);
  }
  // a strip or a fan has at most one triangle per index
  m_budget.charge(indices.size(), mode == TINYGLTF_MODE_TRIANGLES ? 4 : 12, where + " triangles");
  m.triangles = triangulate(indices, mode);
  if (m.triangles.empty()) {
    m_scene.warnings.push_back(where + ": no triangles; skipped");
    return std::nullopt;
  }
  if (p.material >= 0 && std::size_t(p.material) >= m_model.materials.size())
    fail(m_file, where + ": material " + std::to_string(p.material) + " out of range (" +
                     std::to_string(m_model.materials.size()) + " materials)");
  m.material = p.material;
  return m;
}

// ---- the node tree ----

void Loader::walk_scene() {
  m_visited.assign(m_model.nodes.size(), false);
  std::vector<int> roots;
  if (m_model.defaultScene >= 0 && std::size_t(m_model.defaultScene) >= m_model.scenes.size())
    fail(m_file, "scene " + std::to_string(m_model.defaultScene) + " out of range (" +
                     std::to_string(m_model.scenes.size()) + " scenes)");
  if (!m_model.scenes.empty()) {
    roots = m_model.scenes[std::size_t(std::max(m_model.defaultScene, 0))].nodes;
  } else {  // no scene: every node that is no node's child
    std::vector<bool> child(m_model.nodes.size(), false);
    for (const tinygltf::Node& n : m_model.nodes)
      for (int c : n.children)
        if (c >= 0 && std::size_t(c) < child.size()) child[std::size_t(c)] = true;
    for (std::size_t i = 0; i < child.size(); ++i)
      if (!child[i]) roots.push_back(int(i));
    if (roots.empty() && !m_model.nodes.empty())
      fail(m_file, "no scene and no root node: every node is a child (the node hierarchy has a cycle)");
  }
  for (int r : roots) visit(r, Mat4::identity());
  if (m_model.scenes.empty())  // then every node belongs to the scene: one no root reaches lies on a cycle
    for (std::size_t i = 0; i < m_visited.size(); ++i)
      if (!m_visited[i]) fail(m_file, "node " + std::to_string(i) + " is on a cycle no root node reaches");
}

// Depth first with an explicit stack (a deep chain of nodes cannot overflow the call stack).
void Loader::visit(int root, const Mat4& parent) {
  std::vector<std::pair<int, Mat4>> stack{{root, parent}};
  while (!stack.empty()) {
    const auto [index, up] = stack.back();
    stack.pop_back();
    if (index < 0 || std::size_t(index) >= m_model.nodes.size())
      fail(m_file, "node " + std::to_string(index) + " out of range (" + std::to_string(m_model.nodes.size()) +
                       " nodes)");
    if (m_visited[std::size_t(index)])
      fail(m_file, "node " + std::to_string(index) + " is reached twice (the node hierarchy is not a tree)");
    m_visited[std::size_t(index)] = true;
    const tinygltf::Node& node = m_model.nodes[std::size_t(index)];
    const std::string where = "node " + std::to_string(index) + quoted(node.name);
    const Mat4 world = up * local_transform(node, m_file, where);
    if (node.mesh >= 0) add_instances(node, world, where);
    if (node.camera >= 0) add_camera(node, world, where);
    if (extension(node.extensions, "KHR_lights_punctual")) add_light(node, world, where);
    for (auto c = node.children.rbegin(); c != node.children.rend(); ++c) stack.emplace_back(*c, world);
  }
}

void Loader::add_instances(const tinygltf::Node& node, const Mat4& world, const std::string& where) {
  const std::vector<std::uint32_t>& meshes = mesh(node.mesh);
  std::vector<Mat4> placements;
  const tinygltf::Value* gpu = extension(node.extensions, "EXT_mesh_gpu_instancing");
  if (gpu != nullptr && gpu->IsObject() && gpu->Has("attributes")) {
    // EXT_mesh_gpu_instancing: world * T_i R_i S_i, each attribute optional.
    const tinygltf::Value& attrs = gpu->Get("attributes");
    std::size_t count = 0;
    std::map<std::string, gltf::AccessorData> data;
    for (const char* name : {"TRANSLATION", "ROTATION", "SCALE"}) {
      if (!attrs.IsObject() || !attrs.Has(name) || !attrs.Get(name).IsNumber()) continue;
      const int types = std::string(name) == "ROTATION" ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3;
      gltf::AccessorData d = gltf::read_accessor(m_model, attrs.Get(name).GetNumberAsInt(), {types}, m_file,
                                                 where + " EXT_mesh_gpu_instancing " + name, m_budget);
      if (!data.empty() && d.count != count) fail(m_file, where + ": EXT_mesh_gpu_instancing attribute counts differ");
      count = d.count;
      data.emplace(name, std::move(d));
    }
    m_budget.charge(count, sizeof(Mat4), where + " EXT_mesh_gpu_instancing");
    for (std::size_t i = 0; i < count; ++i) {
      double t[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
      if (data.count("TRANSLATION")) std::copy_n(&data["TRANSLATION"].values[3 * i], 3, t);
      if (data.count("ROTATION")) std::copy_n(&data["ROTATION"].values[4 * i], 4, q);
      if (data.count("SCALE")) std::copy_n(&data["SCALE"].values[3 * i], 3, s);
      placements.push_back(world * trs(t, q, s, m_file, where + " instance " + std::to_string(i)));
    }
    if (data.empty()) placements.push_back(world);
  } else {
    placements.push_back(world);
  }
  m_budget.charge(placements.size(), meshes.size() * sizeof(Instance) + node.name.size(), where + " instances");
  for (const Mat4& p : placements) {
    // A zero scale hides a node (animations use it); such a placement draws nothing.
    if (affine_determinant(p) == 0.0) {
      m_scene.warnings.push_back(where + ": singular transform (zero scale); not drawn");
      continue;
    }
    for (std::uint32_t m : meshes) m_scene.add_instance({m, p, node.name});
  }
}

void Loader::add_camera(const tinygltf::Node& node, const Mat4& world, const std::string& where) {
  if (std::size_t(node.camera) >= m_model.cameras.size())
    fail(m_file, where + ": camera " + std::to_string(node.camera) + " out of range");
  const tinygltf::Camera& g = m_model.cameras[std::size_t(node.camera)];
  Camera c;
  c.name = !g.name.empty() ? g.name : node.name;
  c.camera_to_world = world;
  if (g.type == "perspective") {
    c.type = Camera::Type::perspective;
    c.yfov_deg = g.perspective.yfov * (180.0 / kPi);
    c.aspect = g.perspective.aspectRatio;
    c.znear = g.perspective.znear;
    c.zfar = g.perspective.zfar > 0 ? g.perspective.zfar : std::numeric_limits<double>::infinity();
  } else if (g.type == "orthographic") {
    c.type = Camera::Type::orthographic;
    c.xmag = g.orthographic.xmag;
    c.ymag = g.orthographic.ymag;
    c.znear = g.orthographic.znear;
    c.zfar = g.orthographic.zfar;
  } else {
    fail(m_file, where + ": camera type '" + g.type + "' is neither perspective nor orthographic");
  }
  // The glTF schema's ranges (RenderScene::validate does not check cameras).
  const bool ok = c.type == Camera::Type::perspective
                      ? g.perspective.yfov > 0 && g.perspective.yfov < kPi && c.znear > 0 && c.zfar > c.znear &&
                            c.aspect >= 0 && std::isfinite(c.aspect)
                      : c.xmag != 0 && c.ymag != 0 && std::isfinite(c.xmag) && std::isfinite(c.ymag) && c.znear >= 0 &&
                            c.zfar > c.znear && std::isfinite(c.zfar);
  if (!ok) fail(m_file, where + ": camera " + std::to_string(node.camera) + quoted(g.name) + " has out-of-range parameters");
  m_scene.add_camera(std::move(c));
}

void Loader::add_light(const tinygltf::Node& node, const Mat4& world, const std::string& where) {
  const double index = number(*extension(node.extensions, "KHR_lights_punctual"), "light", -1);
  if (!(index >= 0 && index < double(m_model.lights.size())))
    fail(m_file, where + ": KHR_lights_punctual light " + std::to_string(index) + " out of range (" +
                     std::to_string(m_model.lights.size()) + " lights)");
  const tinygltf::Light& g = m_model.lights[std::size_t(index)];
  Light l;
  l.name = !g.name.empty() ? g.name : node.name;
  if (!g.color.empty()) {
    if (g.color.size() != 3) fail(m_file, where + ": light color must have 3 numbers");
    for (int c = 0; c < 3; ++c) l.color[c] = float(g.color[std::size_t(c)]);
  }
  l.intensity = float(g.intensity);
  if (g.type == "directional") {
    l.type = Light::Type::directional;
    const double d[3] = {-world(0, 2), -world(1, 2), -world(2, 2)};  // world * (0, 0, -1, 0)
    const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(len > 0)) fail(m_file, where + ": directional light with a degenerate transform");
    l.direction = {float(d[0] / len), float(d[1] / len), float(d[2] / len)};
  } else if (g.type == "point" || g.type == "spot") {
    if (g.type == "spot") m_scene.warnings.push_back(where + ": spot light '" + l.name + "' loaded as a point light");
    l.type = Light::Type::point;
    const Point3d p = apply_point(world, 0, 0, 0);
    l.position = {float(p.x), float(p.y), float(p.z)};
  } else {
    fail(m_file, where + ": unknown light type '" + g.type + "'");
  }
  m_scene.add_light(std::move(l));
}

// ---- the file ----

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  for (std::size_t i; (i = s.find('\n')) != std::string::npos;) s.replace(i, 1, "; ");
  return s;
}

}  // namespace

RenderScene load_gltf(const std::string& path, const LoadOptions& options) {
  std::vector<unsigned char> bytes;
  // tinygltf takes the model's size as an unsigned int.
  const std::uint64_t model_limit = std::min<std::uint64_t>(options.max_file_bytes, UINT_MAX);
  if (const std::string why = files::read_regular_file(path, model_limit, bytes); !why.empty())
    throw FileError("load_gltf: cannot open '" + path + "': " + why);
  const files::Confinement confinement(path, options.allow_paths);
  const std::string& base = confinement.base();
  gltf::FileAccess access{confinement, base.back() == '/' ? base : base + '/', options.max_file_bytes - bytes.size(), {},
                    {}, {}, {}};
  tinygltf::TinyGLTF reader;
  gltf::install_file_access(reader, access, path);
  reader.SetImageLoader(&keep_encoded, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
  std::size_t length = bytes.size();
  const char* json = reinterpret_cast<const char*>(bytes.data());
  std::size_t json_size = bytes.size();
  if (binary) {
    const gltf::GlbLayout glb = gltf::check_glb(bytes.data(), bytes.size(), path);
    length = glb.length;  // tinygltf sees the declared bytes only
    json += glb.json_offset;
    json_size = glb.json_size;
  }
  const gltf::JsonScan scan = gltf::scan_json(json, json_size);
  if (!scan.problem.empty()) fail(path, scan.problem);
  for (const gltf::DeclaredBuffer& b : scan.buffers)
    if (!b.uri.empty() && b.byte_length >= 0 && b.byte_length < 9e18) {
      std::uint64_t& declared = access.declared[files::percent_decoded(b.uri)];
      declared = std::max(declared, std::uint64_t(b.byte_length));
    }
  bool ok = false;
  try {
    ok = binary ? reader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), unsigned(length), base)
                : reader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes.data()),
                                             unsigned(bytes.size()), base);
  } catch (const std::exception& e) {  // tinygltf may throw (e.g. std::out_of_range) on odd input
    fail(path, std::string("tinygltf failed: ") + e.what());
  }
  if (!ok) {
    // tinygltf's messages for a file it could not read (2.7 to 2.9) name the resolved path:
    // the error names the URI instead.
    const std::string why = trimmed(err.empty() ? warn : err);
    if (why.find("File size mismatch") != std::string::npos)
      throw FileError("load_gltf: '" + path + "': file '" + gltf::printable(access.last_read) +
                      "': its size is not the byteLength of its buffer");
    const bool file = why.find("File not found") != std::string::npos ||
                      why.find("File read error") != std::string::npos ||
                      why.find("File is empty") != std::string::npos || why.find("File size") != std::string::npos ||
                      why.find("Getting file size failed") != std::string::npos;
    if (file && !access.last_refused.empty())
      throw FileError("load_gltf: '" + path + "': file '" + gltf::printable(access.last_refused) + "': " +
                      access.refused.at(access.last_refused));
    if (file) throw FileError("load_gltf: '" + path + "': a referenced file could not be read");
    fail(path, why.empty() ? std::string("tinygltf could not parse the file") : why);
  }
  // The decode budget grows with what was read: the model and every file it references.
  const std::uint64_t input = bytes.size() + (options.max_file_bytes - bytes.size() - access.budget);
  const std::uint64_t per_byte = options.decode_bytes_per_input_byte;
  const std::uint64_t scaled = per_byte != 0 && input > (UINT64_MAX - options.decode_bytes_base) / per_byte
                                   ? UINT64_MAX
                                   : options.decode_bytes_base + input * per_byte;
  return Loader(model, path, access, std::min(scaled, options.max_decode_bytes)).run(warn);
}

}  // namespace gfxcore::io

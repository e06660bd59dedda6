// gfxcore.RenderScene and gfxcore.Camera (gfxcore/scene_desc.h): what the renderers draw.
// The checks are RenderScene's builder's; this file converts arguments.
#include "arrays.h"

#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <gfxcore/scene_desc.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace gfxcore::py {
namespace {

// A read-only view of `count` rows of `cols` floats (or uint32s) owned by the scene; the
// array keeps the scene alive. Meshes are never modified once added, and moving a Mesh
// (when the mesh list grows) keeps its buffers where they are.
template <class T>
nb::object rows_view(nb::handle owner, const void* data, std::size_t count, std::size_t cols) {
  if (count == 0) return nb::none();
  const std::size_t shape[2] = {count, cols};
  return nb::cast(nb::ndarray<nb::numpy, const T>(static_cast<const T*>(data), 2, shape, owner),
                  nb::rv_policy::reference);
}

// An optional (N, cols) float32 attribute, copied into `out` when given.
template <class T>
void copy_attribute(nb::handle obj, const char* arg, long cols, std::size_t n, std::vector<T>& out) {
  if (obj.is_none()) return;
  auto a = as_input(obj, float32_rows("add_mesh", arg, cols));
  if (a.shape(0) != n)
    throw std::invalid_argument(std::string("add_mesh(): ") + arg + " has " + std::to_string(a.shape(0)) +
                                " rows, positions " + std::to_string(n));
  static_assert(sizeof(T) == sizeof(float) * 2 || sizeof(T) == sizeof(float) * 3 || sizeof(T) == sizeof(float) * 4);
  const T* p = static_cast<const T*>(a.data());
  out.assign(p, p + n);
}

std::uint32_t add_mesh(RenderScene& s, nb::handle positions, nb::handle triangles, nb::handle normals, nb::handle uv0,
                       nb::handle uv1, nb::handle colors, nb::handle tangents, std::int32_t material,
                       const std::string& name) {
  Mesh mesh;
  mesh.name = name;
  auto p = as_input(positions, float32_rows("add_mesh", "positions", 3));
  const std::size_t n = p.shape(0);
  const auto* pp = static_cast<const Point3f*>(p.data());
  mesh.positions.assign(pp, pp + n);
  nb::ndarray<nb::ro> probe;
  const bool is_signed = nb::try_cast(triangles, probe, false) && probe.dtype() == nb::dtype<std::int32_t>();
  auto t = as_input(triangles, {"add_mesh", "triangles", is_signed ? nb::dtype<std::int32_t>() : nb::dtype<std::uint32_t>(),
                                "int32 or uint32", 2, 3});
  const std::size_t m = t.shape(0);
  const auto* tp = static_cast<const std::array<std::uint32_t, 3>*>(t.data());
  mesh.triangles.assign(tp, tp + m);  // int32 and uint32 share the bits
  if (is_signed)  // a negative int32 is no uint32 index (the C++ check would see it as huge)
    for (std::size_t i = 0; i < m; ++i)
      for (int k = 0; k < 3; ++k)
        if (static_cast<std::int32_t>(mesh.triangles[i][k]) < 0)
          throw std::out_of_range("add_mesh(): triangles[" + std::to_string(i) + ", " + std::to_string(k) + "] = " +
                                  std::to_string(static_cast<std::int32_t>(mesh.triangles[i][k])) +
                                  " is not a vertex index");
  copy_attribute(normals, "normals", 3, n, mesh.normals);
  copy_attribute(uv0, "uv0", 2, n, mesh.uv0);
  copy_attribute(uv1, "uv1", 2, n, mesh.uv1);
  copy_attribute(colors, "colors", 4, n, mesh.colors);
  copy_attribute(tangents, "tangents", 4, n, mesh.tangents);
  mesh.material = material;
  return s.add_mesh(std::move(mesh));
}

// None, an index or an (index, texcoord) pair; RenderScene::add_material checks them.
TextureRef texture_ref(nb::handle obj, const char* arg) {
  TextureRef r;
  if (obj.is_none()) return r;
  std::int64_t index = -1, texcoord = 0;
  if (!nb::try_cast(obj, index, false)) {
    nb::tuple pair;
    if (!nb::try_cast(obj, pair, false) || pair.size() != 2 || !nb::try_cast(pair[0], index, false) ||
        !nb::try_cast(pair[1], texcoord, false)) {
      const std::string msg = std::string("add_material(): ") + arg +
                              " must be None, a texture index or a (texture index, texcoord) pair (got " + describe(obj) + ")";
      PyErr_SetString(PyExc_TypeError, msg.c_str());
      throw nb::python_error();
    }
  }
  if (index < 0 || index > std::numeric_limits<std::int32_t>::max())
    throw std::out_of_range(std::string("add_material(): ") + arg + " = " + std::to_string(index) +
                            " is not a texture index");
  if (texcoord < 0 || texcoord > 1)  // (RenderScene's check, before the narrowing to int32)
    throw std::invalid_argument(std::string("add_material(): ") + arg + " texcoord must be 0 or 1, got " +
                                std::to_string(texcoord));
  r.texture = static_cast<std::int32_t>(index);
  r.texcoord = static_cast<std::int32_t>(texcoord);
  return r;
}

nb::object texture_ref_object(const TextureRef& r) {
  if (!r.valid()) return nb::none();
  nb::dict d;
  d["texture"] = r.texture;
  d["texcoord"] = r.texcoord;
  // Converted explicitly: GCC 12 copies a bare `return d;` (a base-class conversion), GCC 14
  // moves it and warns that `return std::move(d);` is redundant.
  return nb::object(std::move(d));
}

template <std::size_t N>
std::array<float, N> floats(nb::handle obj, const char* fn, const char* arg) {
  const auto d = as_doubles<N>(obj, fn, arg);
  std::array<float, N> r{};
  for (std::size_t i = 0; i < N; ++i) r[i] = static_cast<float>(d[i]);
  return r;
}

nb::dict material_dict(const Material& m) {
  nb::dict d;
  d["name"] = m.name;
  d["base_color"] = nb::make_tuple(m.base_color[0], m.base_color[1], m.base_color[2], m.base_color[3]);
  d["base_color_texture"] = texture_ref_object(m.base_color_texture);
  d["metallic"] = m.metallic;
  d["roughness"] = m.roughness;
  d["metallic_roughness_texture"] = texture_ref_object(m.metallic_roughness_texture);
  d["emissive"] = nb::make_tuple(m.emissive[0], m.emissive[1], m.emissive[2]);
  d["emissive_texture"] = texture_ref_object(m.emissive_texture);
  d["normal_texture"] = texture_ref_object(m.normal_texture);
  d["normal_scale"] = m.normal_scale;
  d["occlusion_texture"] = texture_ref_object(m.occlusion_texture);
  d["occlusion_strength"] = m.occlusion_strength;
  d["alpha_mode"] = alpha_mode_name(m.alpha_mode);
  d["alpha_cutoff"] = m.alpha_cutoff;
  d["double_sided"] = m.double_sided;
  d["unlit"] = m.unlit;
  d["transmission"] = m.transmission;
  d["ior"] = m.ior;
  return d;
}

nb::dict light_dict(const Light& l) {
  nb::dict d;
  d["type"] = light_type_name(l.type);
  d["position"] = nb::make_tuple(l.position.x, l.position.y, l.position.z);
  d["direction"] = nb::make_tuple(l.direction.x, l.direction.y, l.direction.z);
  d["color"] = nb::make_tuple(l.color[0], l.color[1], l.color[2]);
  d["intensity"] = l.intensity;
  d["name"] = l.name;
  return d;
}

// The camera-to-world matrix of a camera at `eye` looking at `target`: the inverse of the
// view matrix (look_at checks the arguments).
Mat4 camera_frame(std::array<double, 3> eye, std::array<double, 3> target, std::array<double, 3> up) {
  return inverse_affine(look_at({eye[0], eye[1], eye[2]}, {target[0], target[1], target[2]}, {up[0], up[1], up[2]}));
}

}  // namespace

void bind_render_scene(nb::module_& m) {
  nb::class_<Camera>(m, "Camera",
                     "A camera: camera_to_world places it (it looks down its -z axis, y up); perspective "
                     "(yfov in degrees) or orthographic (half extents xmag, ymag). aspect 0 means the image's.")
      .def(
          "__init__",
          [](Camera* c, const std::string& type, nb::handle camera_to_world, double yfov, double xmag, double ymag,
             double aspect, double znear, double zfar, const std::string& name) {
            Camera cam;
            cam.type = parse_camera_type(type.c_str());
            if (!camera_to_world.is_none()) cam.camera_to_world = as_mat4(camera_to_world, "Camera", "camera_to_world");
            cam.yfov_deg = yfov;
            cam.xmag = xmag;
            cam.ymag = ymag;
            cam.aspect = aspect;
            cam.znear = znear;
            cam.zfar = zfar;
            cam.name = name;
            cam.check();
            new (c) Camera(std::move(cam));
          },
          nb::arg("type") = "perspective", nb::arg("camera_to_world") = nb::none(), nb::arg("yfov") = 45.0,
          nb::arg("xmag") = 1.0, nb::arg("ymag") = 1.0, nb::arg("aspect") = 0.0, nb::arg("znear") = 0.01,
          nb::arg("zfar") = std::numeric_limits<double>::infinity(), nb::arg("name") = "",
          nb::sig("def __init__(self, type: str = 'perspective', camera_to_world: numpy.typing.ArrayLike | None = None, "
                  "yfov: float = 45.0, xmag: float = 1.0, ymag: float = 1.0, aspect: float = 0.0, znear: float = 0.01, "
                  "zfar: float = math.inf, name: str = '') -> None"))
      .def_static(
          "look_at",
          [](nb::handle eye, nb::handle target, nb::handle up, double yfov, double znear, double zfar) {
            Camera cam;
            cam.camera_to_world = camera_frame(as_doubles<3>(eye, "Camera.look_at", "eye"),
                                               as_doubles<3>(target, "Camera.look_at", "target"),
                                               as_doubles<3>(up, "Camera.look_at", "up"));
            cam.yfov_deg = yfov;
            cam.znear = znear;
            cam.zfar = zfar;
            cam.check();
            return cam;
          },
          nb::arg("eye"), nb::arg("target"), nb::arg("up") = nb::make_tuple(0.0, 1.0, 0.0), nb::arg("yfov") = 45.0,
          nb::arg("znear") = 0.01, nb::arg("zfar") = std::numeric_limits<double>::infinity(),
          nb::sig("def look_at(eye: numpy.typing.ArrayLike, target: numpy.typing.ArrayLike, "
                  "up: numpy.typing.ArrayLike = (0.0, 1.0, 0.0), yfov: float = 45.0, znear: float = 0.01, "
                  "zfar: float = math.inf) -> Camera"),
          "A perspective camera at eye looking at target.")
      .def_prop_ro("type", [](const Camera& c) { return std::string(camera_type_name(c.type)); })
      // A copy with its own owner: the getter's default reference_internal policy would throw.
      .def_prop_ro("camera_to_world", [](const Camera& c) { return to_numpy(c.camera_to_world); }, nb::rv_policy::move,
                   "(4, 4) float64 copy of the camera-to-world matrix.")
      .def_prop_ro("eye", [](const Camera& c) {
        return nb::make_tuple(c.camera_to_world(0, 3), c.camera_to_world(1, 3), c.camera_to_world(2, 3));
      })
      .def_ro("yfov", &Camera::yfov_deg, "Vertical field of view in degrees (perspective).")
      .def_ro("xmag", &Camera::xmag)
      .def_ro("ymag", &Camera::ymag)
      .def_ro("aspect", &Camera::aspect)
      .def_ro("znear", &Camera::znear)
      .def_ro("zfar", &Camera::zfar)
      .def_ro("name", &Camera::name)
      .def("__repr__", [](const Camera& c) {
        return std::string("Camera(") + (c.type == Camera::Type::perspective ? "perspective, yfov " +
                                         std::to_string(c.yfov_deg) : "orthographic") +
               ", eye (" + std::to_string(c.camera_to_world(0, 3)) + ", " + std::to_string(c.camera_to_world(1, 3)) +
               ", " + std::to_string(c.camera_to_world(2, 3)) + "))";
      });

  nb::class_<RenderScene>(m, "RenderScene",
                          "What gfxcore.render draws: meshes with glTF metallic-roughness materials, textures, "
                          "instances, lights and cameras. gfxcore.load_gltf makes one from a file; add_* builds one. "
                          "add_* copy their arrays; the array properties are read-only views of the scene's memory.")
      .def(nb::init<>())
      .def("add_mesh", &add_mesh, nb::arg("positions"), nb::arg("triangles"), nb::arg("normals") = nb::none(),
           nb::arg("uv0") = nb::none(), nb::arg("uv1") = nb::none(), nb::arg("colors") = nb::none(),
           nb::arg("tangents") = nb::none(), nb::arg("material") = -1, nb::arg("name") = "",
           nb::sig("def add_mesh(self, positions: numpy.typing.NDArray[numpy.float32], "
                   "triangles: numpy.typing.NDArray[numpy.int32] | numpy.typing.NDArray[numpy.uint32], "
                   "normals: numpy.typing.NDArray[numpy.float32] | None = None, "
                   "uv0: numpy.typing.NDArray[numpy.float32] | None = None, "
                   "uv1: numpy.typing.NDArray[numpy.float32] | None = None, "
                   "colors: numpy.typing.NDArray[numpy.float32] | None = None, "
                   "tangents: numpy.typing.NDArray[numpy.float32] | None = None, material: int = -1, "
                   "name: str = '') -> int"),
           "Adds a mesh (copied): positions (N, 3) float32, triangles (M, 3) int32 or uint32; optional per-vertex "
           "normals (N, 3), uv0 / uv1 (N, 2), colors (N, 4) linear RGBA, tangents (N, 4) float32; the index of "
           "its material (-1: default). Returns the mesh index. The mesh is drawn once it has an instance.")
      .def(
          "add_material",
          [](RenderScene& s, const std::string& name, nb::handle base_color, nb::handle base_color_texture,
             float metallic, float roughness, nb::handle metallic_roughness_texture, nb::handle emissive,
             nb::handle emissive_texture, nb::handle normal_texture, float normal_scale, nb::handle occlusion_texture,
             float occlusion_strength, const std::string& alpha_mode, float alpha_cutoff, bool double_sided,
             bool unlit, float transmission, float ior) {
            Material mat;
            mat.name = name;
            mat.base_color = floats<4>(base_color, "add_material", "base_color");
            mat.base_color_texture = texture_ref(base_color_texture, "base_color_texture");
            mat.metallic = metallic;
            mat.roughness = roughness;
            mat.metallic_roughness_texture = texture_ref(metallic_roughness_texture, "metallic_roughness_texture");
            mat.emissive = floats<3>(emissive, "add_material", "emissive");
            mat.emissive_texture = texture_ref(emissive_texture, "emissive_texture");
            mat.normal_texture = texture_ref(normal_texture, "normal_texture");
            mat.normal_scale = normal_scale;
            mat.occlusion_texture = texture_ref(occlusion_texture, "occlusion_texture");
            mat.occlusion_strength = occlusion_strength;
            mat.alpha_mode = parse_alpha_mode(alpha_mode.c_str());
            mat.alpha_cutoff = alpha_cutoff;
            mat.double_sided = double_sided;
            mat.unlit = unlit;
            mat.transmission = transmission;
            mat.ior = ior;
            return s.add_material(std::move(mat));
          },
          nb::kw_only(), nb::arg("name") = "", nb::arg("base_color") = nb::make_tuple(1.0, 1.0, 1.0, 1.0),
          nb::arg("base_color_texture") = nb::none(), nb::arg("metallic") = 0.0f, nb::arg("roughness") = 0.5f,
          nb::arg("metallic_roughness_texture") = nb::none(), nb::arg("emissive") = nb::make_tuple(0.0, 0.0, 0.0),
          nb::arg("emissive_texture") = nb::none(), nb::arg("normal_texture") = nb::none(),
          nb::arg("normal_scale") = 1.0f, nb::arg("occlusion_texture") = nb::none(),
          nb::arg("occlusion_strength") = 1.0f, nb::arg("alpha_mode") = "opaque", nb::arg("alpha_cutoff") = 0.5f,
          nb::arg("double_sided") = false, nb::arg("unlit") = false, nb::arg("transmission") = 0.0f,
          nb::arg("ior") = 1.5f,
          nb::sig("def add_material(self, *, name: str = '', base_color: numpy.typing.ArrayLike = (1.0, 1.0, 1.0, 1.0), "
                  "base_color_texture: int | tuple[int, int] | None = None, metallic: float = 0.0, "
                  "roughness: float = 0.5, metallic_roughness_texture: int | tuple[int, int] | None = None, "
                  "emissive: numpy.typing.ArrayLike = (0.0, 0.0, 0.0), emissive_texture: int | tuple[int, int] | None = None, "
                  "normal_texture: int | tuple[int, int] | None = None, normal_scale: float = 1.0, "
                  "occlusion_texture: int | tuple[int, int] | None = None, occlusion_strength: float = 1.0, "
                  "alpha_mode: str = 'opaque', alpha_cutoff: float = 0.5, double_sided: bool = False, "
                  "unlit: bool = False, transmission: float = 0.0, ior: float = 1.5) -> int"),
          "Adds a glTF metallic-roughness material and returns its index. Colors are linear; a texture is given "
          "by its index in the scene (add_texture), or (index, texcoord) to read uv1. transmission 1 with a "
          "smooth roughness is clear glass (refracted by the ray tracer); roughness near 0 reflects like a mirror.")
      .def(
          "add_texture",
          [](RenderScene& s, std::shared_ptr<Texture> texture, bool nearest, const std::string& name) {
            return s.add_texture(SceneTexture{name, std::move(texture), nearest});
          },
          nb::arg("texture"), nb::arg("nearest") = false, nb::arg("name") = "",
          "Adds a gfxcore.Texture (shared, not copied) and returns its index; nearest: magnify without filtering.")
      .def(
          "add_instance",
          [](RenderScene& s, std::uint32_t mesh, nb::handle transform, const std::string& name) {
            Instance inst;
            inst.mesh = mesh;
            if (!transform.is_none()) inst.transform = as_mat4(transform, "add_instance", "transform");
            inst.name = name;
            return s.add_instance(std::move(inst));
          },
          nb::arg("mesh"), nb::arg("transform") = nb::none(), nb::arg("name") = "",
          nb::sig("def add_instance(self, mesh: int, transform: numpy.typing.ArrayLike | None = None, name: str = '') -> int"),
          "Places a mesh by an affine, invertible (4, 4) object-to-world matrix (default identity).")
      .def(
          "add_light",
          [](RenderScene& s, const std::string& type, nb::handle position, nb::handle direction, nb::handle color,
             float intensity, const std::string& name) {
            Light l;
            l.type = parse_light_type(type.c_str());
            const auto p = floats<3>(position, "add_light", "position");
            l.position = {p[0], p[1], p[2]};
            // Stored normalized, as the Python API has always returned it (C++ keeps it as given).
            const auto d = floats<3>(direction, "add_light", "direction");
            const float len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            l.direction = len > 0.0f && std::isfinite(len) ? Vector3f{d[0] / len, d[1] / len, d[2] / len}
                                                           : Vector3f{d[0], d[1], d[2]};
            l.color = floats<3>(color, "add_light", "color");
            l.intensity = intensity;
            l.name = name;
            return s.add_light(std::move(l));
          },
          nb::arg("type"), nb::arg("position") = nb::make_tuple(0.0, 0.0, 0.0),
          nb::arg("direction") = nb::make_tuple(0.0, 0.0, -1.0), nb::arg("color") = nb::make_tuple(1.0, 1.0, 1.0),
          nb::arg("intensity") = 1.0f, nb::arg("name") = "",
          nb::sig("def add_light(self, type: str, position: numpy.typing.ArrayLike = (0.0, 0.0, 0.0), "
                  "direction: numpy.typing.ArrayLike = (0.0, 0.0, -1.0), color: numpy.typing.ArrayLike = (1.0, 1.0, 1.0), "
                  "intensity: float = 1.0, name: str = '') -> int"),
          "Adds a KHR_lights_punctual light: 'point' at position (intensity in candela, falling off as 1/d^2) "
          "or 'directional' travelling along direction (intensity in lux).")
      .def(
          "add_camera",
          [](RenderScene& s, const Camera& c) { return s.add_camera(c); },
          nb::arg("camera"))
      .def(
          "append",
          [](RenderScene& s, const RenderScene& other, nb::handle transform) {
            if (&s == &other) throw std::invalid_argument("append(): a scene cannot append itself");
            const Mat4 t = transform.is_none() ? Mat4::identity() : as_mat4(transform, "append", "transform");
            inverse_affine(t);  // affine and invertible, or ValueError
            return s.append(other, t);
          },
          nb::arg("other"), nb::arg("transform") = nb::none(),
          nb::sig("def append(self, other: RenderScene, transform: numpy.typing.ArrayLike | None = None) -> int"),
          "Appends everything of another scene (e.g. a loaded glTF file), placed by an affine (4, 4) transform; "
          "textures are shared. Returns the index of its first instance.")
      .def_prop_ro("meshes",
                   [](nb::handle self) {
                     const auto& s = nb::cast<const RenderScene&>(self);
                     nb::list out;
                     for (const Mesh& mesh : s.meshes) {
                       nb::dict d;
                       d["name"] = mesh.name;
                       d["positions"] = rows_view<float>(self, mesh.positions.data(), mesh.positions.size(), 3);
                       d["normals"] = rows_view<float>(self, mesh.normals.data(), mesh.normals.size(), 3);
                       d["tangents"] = rows_view<float>(self, mesh.tangents.data(), mesh.tangents.size(), 4);
                       d["uv0"] = rows_view<float>(self, mesh.uv0.data(), mesh.uv0.size(), 2);
                       d["uv1"] = rows_view<float>(self, mesh.uv1.data(), mesh.uv1.size(), 2);
                       d["colors"] = rows_view<float>(self, mesh.colors.data(), mesh.colors.size(), 4);
                       d["triangles"] = rows_view<std::uint32_t>(self, mesh.triangles.data(), mesh.triangles.size(), 3);
                       d["material"] = mesh.material;
                       out.append(d);
                     }
                     return out;
                   },
                   nb::sig("def meshes(self) -> list[dict[str, typing.Any]]"),
                   "One dict per mesh: name, positions, normals, tangents, uv0, uv1, colors (read-only views or "
                   "None), triangles (M, 3) uint32, material.")
      .def_prop_ro("materials",
                   [](const RenderScene& s) {
                     nb::list out;
                     for (const Material& mat : s.materials) out.append(material_dict(mat));
                     return out;
                   },
                   nb::sig("def materials(self) -> list[dict[str, typing.Any]]"))
      .def_prop_ro("textures",
                   [](const RenderScene& s) {
                     nb::list out;
                     for (const SceneTexture& t : s.textures) {
                       nb::dict d;
                       d["name"] = t.name;
                       d["texture"] = std::const_pointer_cast<Texture>(t.texture);
                       d["nearest"] = t.nearest;
                       out.append(d);
                     }
                     return out;
                   },
                   nb::sig("def textures(self) -> list[dict[str, typing.Any]]"))
      .def_prop_ro("instances",
                   [](const RenderScene& s) {
                     nb::list out;
                     for (const Instance& inst : s.instances) {
                       nb::dict d;
                       d["mesh"] = inst.mesh;
                       d["transform"] = to_numpy(inst.transform);
                       d["name"] = inst.name;
                       out.append(d);
                     }
                     return out;
                   },
                   nb::sig("def instances(self) -> list[dict[str, typing.Any]]"))
      .def_prop_ro("lights",
                   [](const RenderScene& s) {
                     nb::list out;
                     for (const Light& l : s.lights) out.append(light_dict(l));
                     return out;
                   },
                   nb::sig("def lights(self) -> list[dict[str, typing.Any]]"))
      .def_prop_ro("cameras",
                   [](const RenderScene& s) {
                     nb::list out;
                     for (const Camera& c : s.cameras) out.append(nb::cast(c));
                     return out;
                   },
                   nb::sig("def cameras(self) -> list[Camera]"))
      .def_ro("source", &RenderScene::source)
      .def_prop_ro("warnings", [](const RenderScene& s) { return s.warnings; },
                   "What the loader skipped or approximated (points and lines, spot lights as point "
                   "lights, unsupported optional extensions, ...): a list of messages (a copy).")
      .def(
          "bounds",
          [](const RenderScene& s) {
            const auto b = s.bounds();
            auto a = new_array<float, 2>({2, 3});
            float* p = a.data();
            const float v[6] = {b[0].x, b[0].y, b[0].z, b[1].x, b[1].y, b[1].z};
            std::copy(v, v + 6, p);
            return a;
          },
          nb::sig("def bounds(self) -> numpy.typing.NDArray[numpy.float32]"),
          "(2, 3) float32 world bounds (min, max) of every instanced mesh.")
      .def(
          "triangle_count",
          [](const RenderScene& s, bool drawn) {
            std::size_t n = 0;
            if (drawn) {
              for (const Instance& inst : s.instances) n += s.meshes[inst.mesh].triangles.size();
            } else {
              for (const Mesh& mesh : s.meshes) n += mesh.triangles.size();
            }
            return n;
          },
          nb::arg("drawn") = true, "Triangles drawn (once per instance), or stored (drawn=False).")
      .def("validate", &RenderScene::validate, "Raises ValueError naming the first inconsistency.")
      .def("__repr__", [](const RenderScene& s) {
        return "RenderScene(" + std::to_string(s.meshes.size()) + " meshes, " + std::to_string(s.instances.size()) +
               " instances, " + std::to_string(s.materials.size()) + " materials, " + std::to_string(s.textures.size()) +
               " textures, " + std::to_string(s.lights.size()) + " lights, " + std::to_string(s.cameras.size()) +
               " cameras)";
      });
}

}  // namespace gfxcore::py

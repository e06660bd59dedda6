// gfxcore.Rasterizer (gfxcore/raster.h).
#include "arrays.h"
#include "interrupt.h"

#include <nanobind/stl/string.h>

#include <gfxcore/raster.h>
#include <gfxcore/texture.h>

#include <nanobind/stl/optional.h>
#include <nanobind/stl/vector.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace gfxcore::py {
namespace {

CullMode parse_cull(const std::string& s) {
  if (s == "back") return CullMode::back;
  if (s == "front") return CullMode::front;
  if (s == "none") return CullMode::none;
  throw std::invalid_argument("draw(): cull must be 'back', 'front' or 'none', got '" + s + "'");
}

DepthTest parse_depth_test(const std::string& s) {
  if (s == "less") return DepthTest::less;
  if (s == "greater") return DepthTest::greater;
  if (s == "off") return DepthTest::off;
  throw std::invalid_argument("draw(): depth_test must be 'less', 'greater' or 'off', got '" + s + "'");
}

// Positions: (N, 3) float32 object space (needs mvp) or (N, 4) float32 clip space.
nb::ndarray<nb::ro, nb::device::cpu> positions_array(nb::handle obj) {
  nb::ndarray<nb::ro> probe;
  const bool array = nb::try_cast(obj, probe, false);
  const bool rows = array && probe.ndim() == 2 && (probe.shape(1) == 3 || probe.shape(1) == 4);
  if (array && probe.dtype() == nb::dtype<float>() && !rows) {  // say that both shapes are accepted
    PyErr_SetString(PyExc_ValueError, ("draw(): positions must be a C-contiguous float32 array of shape (N, 3) "
                                       "or (N, 4) (got " + describe(obj) + ")").c_str());
    throw nb::python_error();
  }
  // Everything else (dtype, layout, not an array) is reported by as_input.
  return as_input(obj, float32_rows("draw", "positions", rows && probe.shape(1) == 4 ? 4 : 3));
}

nb::ndarray<nb::ro, nb::device::cpu> indices_array(nb::handle obj) {
  nb::ndarray<nb::ro> probe;
  const bool is_int32 = nb::try_cast(obj, probe, false) && probe.dtype() == nb::dtype<std::int32_t>();
  ArraySpec spec = is_int32 ? ArraySpec{"draw", "indices", nb::dtype<std::int32_t>(), "int32 or uint32", 2, 3}
                            : ArraySpec{"draw", "indices", nb::dtype<std::uint32_t>(), "int32 or uint32", 2, 3};
  return as_input(obj, spec);
}

struct PyShadeParams;
const ShadeParams* shading_params(nb::handle shade);

nb::dict draw_py(Rasterizer& r, nb::handle positions, nb::handle indices, nb::handle mvp, nb::handle attributes,
                 const std::string& cull, const std::string& depth_test, nb::handle shade) {
  const auto pos = positions_array(positions);
  const auto idx = indices_array(indices);
  DrawCall call;
  const std::size_t n = pos.shape(0);
  Mat4 m;
  if (!mvp.is_none()) {
    m = as_mat4(mvp, "draw", "mvp");
    call.mvp = &m;
  }
  if (pos.shape(1) == 3) {
    if (mvp.is_none()) throw std::invalid_argument("draw(): positions of shape (N, 3) are in object space and need mvp");
    call.positions = {static_cast<const Point3f*>(pos.data()), n};
  } else {
    call.clip_positions = {static_cast<const ClipPoint*>(pos.data()), n};
  }
  call.triangles = {static_cast<const Triangle*>(idx.data()), idx.shape(0)};
  nb::ndarray<nb::ro, nb::device::cpu> attr;
  if (!attributes.is_none()) {
    attr = as_input(attributes, float32_rows("draw", "attributes", -1));
    if (attr.shape(0) != n)
      throw std::invalid_argument("draw(): attributes must have one row per vertex (" + std::to_string(n) +
                                  "), got " + std::to_string(attr.shape(0)));
    call.attributes = static_cast<const float*>(attr.data());
    call.attribute_count = attr.shape(1);
    call.attribute_stride = attr.shape(1);
  }
  call.cull = parse_cull(cull);
  call.depth_test = parse_depth_test(depth_test);
  call.shade = shading_params(shade);
  const DrawStats st = interruptible([&](const CancelToken* cancel) {
    call.cancel = cancel;
    return r.draw(call);
  });
  nb::dict d;
  d["triangles"] = st.triangles_in;
  d["culled"] = st.triangles_culled;
  d["clipped"] = st.triangles_clipped;
  d["fragments"] = st.fragments;
  return d;
}

Vector3f vec3(nb::handle obj, const char* name) {
  const auto v = as_doubles<3>(obj, "ShadeParams", name);
  return {float(v[0]), float(v[1]), float(v[2])};
}

// The shading pass's lights: unattenuated (Light::Falloff::none), radiance = color.
std::vector<Light> parse_lights(nb::handle lights) {
  std::vector<Light> out;
  if (lights.is_none()) return out;
  for (nb::handle item : lights) {
    if (!nb::isinstance<nb::dict>(item))
      throw std::invalid_argument("ShadeParams(): each light is a dict: {'type': 'point', 'position': ..., 'color': ...} or "
                                  "{'type': 'directional', 'direction': ..., 'color': ...}");
    nb::dict d = nb::borrow<nb::dict>(item);
    const std::string type = d.contains("type") ? nb::cast<std::string>(d["type"]) : "";
    const Vector3f v = d.contains("color") ? vec3(d["color"], "light color") : Vector3f{1, 1, 1};
    const std::array<float, 3> color{v.x, v.y, v.z};
    if (type == "point") {
      if (!d.contains("position")) throw std::invalid_argument("ShadeParams(): a point light needs 'position'");
      const Vector3f p = vec3(d["position"], "light position");
      out.push_back(Light::point({p.x, p.y, p.z}, color, 1.0f, Light::Falloff::none));
    } else if (type == "directional") {
      if (!d.contains("direction")) throw std::invalid_argument("ShadeParams(): a directional light needs 'direction'");
      out.push_back(Light::directional(vec3(d["direction"], "light direction"), color));
    } else {
      throw std::invalid_argument("ShadeParams(): light type must be 'point' or 'directional', got '" + type + "'");
    }
  }
  return out;
}

// gfxcore.ShadeParams: shade()'s parameters, for Rasterizer.shade and for draw(shade=...).
// It holds its lights and its texture table and keeps its textures alive; immutable once
// built (draws read it with the GIL released).
struct PyShadeParams {
  ShadeParams p;
  std::vector<Light> lights;
  const Texture* table[2] = {nullptr, nullptr};
  nb::object textures[2];
};

[[noreturn]] void bad_setting(const std::string& what) { throw std::invalid_argument("ShadeParams(): " + what); }

// Everything is parsed into a local first: the object is constructed in place only once
// nothing can throw any more (nanobind does not destroy an object whose __init__ threw).
void init_shading(PyShadeParams* out, int normal, int position, nb::handle eye, nb::handle lights, std::optional<int> uv,
                  nb::handle base_color, float metalness, float roughness, nb::handle base_tex, nb::handle mr_tex,
                  const std::string& model, nb::handle ambient, nb::handle background, float exposure,
                  const std::string& tone_map, const std::string& transfer) {
  PyShadeParams sh;
  ShadeParams& p = sh.p;
  p.normal_channel = normal;
  p.position_channel = position;
  p.uv_channel = uv.value_or(-1);
  const Vector3f e = vec3(eye, "eye");
  p.eye = {e.x, e.y, e.z};
  sh.lights = parse_lights(lights);
  const Vector3f base = vec3(base_color, "base_color");
  p.material.base_color = {base.x, base.y, base.z, 1.0f};
  p.material.metallic = metalness;
  p.material.roughness = roughness;
  const nb::handle tex[2] = {base_tex, mr_tex};
  const char* tex_names[2] = {"base_color_texture", "metal_rough_texture"};
  for (int i = 0; i < 2; ++i)
    if (!tex[i].is_none() && !nb::isinstance<Texture>(tex[i]))
      throw nb::type_error(("ShadeParams(): " + std::string(tex_names[i]) + " must be a gfxcore.Texture or None").c_str());
  // A table of the two textures, which the material names by index.
  for (int i = 0; i < 2; ++i) sh.table[i] = tex[i].is_none() ? nullptr : nb::cast<const Texture*>(tex[i]);
  if (sh.table[0]) p.material.base_color_texture.texture = 0;
  if (sh.table[1]) p.material.metallic_roughness_texture.texture = 1;
  if (model == "metal_rough") p.model = ShadingModel::metal_rough;
  else if (model == "lambert") p.model = ShadingModel::lambert;
  else bad_setting("model must be 'metal_rough' or 'lambert', got '" + model + "'");
  p.ambient = vec3(ambient, "ambient");
  p.background = vec3(background, "background");
  p.exposure = exposure;
  p.tone_map = parse_tone_map(tone_map.c_str());
  p.transfer = parse_transfer(transfer.c_str());
  for (int i = 0; i < 2; ++i)
    if (!tex[i].is_none()) sh.textures[i] = nb::borrow(tex[i]);
  PyShadeParams* built = new (out) PyShadeParams(std::move(sh));
  built->p.lights = built->lights.data();
  built->p.light_count = built->lights.size();
  built->p.textures = built->table;
  built->p.texture_count = 2;
}

void shade_params_py(Rasterizer& r, const PyShadeParams& params) {
  nb::gil_scoped_release release;
  r.shade(params.p);
}

// Rasterizer.shade(**kwargs): through gfxcore.ShadeParams, so that both take the same
// arguments with the same defaults.
void shade_py(Rasterizer& r, nb::kwargs kwargs) {
  nb::object obj = nb::steal(
      PyObject_Call(reinterpret_cast<PyObject*>(nb::type<PyShadeParams>().ptr()), nb::tuple().ptr(), kwargs.ptr()));
  if (!obj.is_valid()) throw nb::python_error();
  shade_params_py(r, nb::cast<const PyShadeParams&>(obj));
}

// draw(shade=...): None or a gfxcore.ShadeParams.
const ShadeParams* shading_params(nb::handle shade) {
  if (shade.is_none()) return nullptr;
  if (!nb::isinstance<PyShadeParams>(shade))
    throw nb::type_error(("draw(): shade must be a gfxcore.ShadeParams or None (got " + describe(shade) + ")").c_str());
  return &nb::cast<const PyShadeParams&>(shade).p;
}

template <class T>
nb::ndarray<nb::numpy, const T> view(const T* data, std::size_t h, std::size_t w, std::size_t c = 0) {
  if (c == 0) return nb::ndarray<nb::numpy, const T>(data, {h, w});
  return nb::ndarray<nb::numpy, const T>(data, {h, w, c});
}

// A view of one of the buffers that clear() resets. Its owner holds the rasterizer's
// view token, so that clear() writes the buffers at once while the view lives (instead of
// deferring the writes: gfxcore/raster.h), and the Python rasterizer, which the view keeps
// alive.
template <class T>
nb::ndarray<nb::numpy, const T> buffer_view(const Rasterizer& r, const T* data, std::size_t c = 0) {
  struct Owner {
    std::shared_ptr<const void> token;
    nb::object rasterizer;
  };
  auto* keep = new Owner{r.view_token(), nb::find(r)};
  nb::capsule owner(keep, [](void* p) noexcept { delete static_cast<Owner*>(p); });
  const std::size_t h = std::size_t(r.height()), w = std::size_t(r.width());
  if (c == 0) return nb::ndarray<nb::numpy, const T>(data, {h, w}, owner);
  return nb::ndarray<nb::numpy, const T>(data, {h, w, c}, owner);
}

}  // namespace

void bind_raster(nb::module_& m) {
  m.attr("MAX_FRAMEBUFFER_SIZE") = kMaxFramebufferSize;
  nb::class_<PyShadeParams>(m, "ShadeParams",
                      "The shading pass's parameters, as Rasterizer.shade() takes them, for draw(shade=...): "
                      "a draw given one shades its pixels as its tiles are drawn.")
      .def("__init__", &init_shading, nb::kw_only(), nb::arg("normal"), nb::arg("position"), nb::arg("eye"),
           nb::arg("lights") = nb::none(), nb::arg("uv") = nb::none(), nb::arg("base_color") = nb::make_tuple(0.8, 0.8, 0.8),
           nb::arg("metalness") = 0.0f, nb::arg("roughness") = 0.5f, nb::arg("base_color_texture") = nb::none(),
           nb::arg("metal_rough_texture") = nb::none(), nb::arg("model") = "metal_rough",
           nb::arg("ambient") = nb::make_tuple(0.0, 0.0, 0.0), nb::arg("background") = nb::make_tuple(0.0, 0.0, 0.0),
           nb::arg("exposure") = 0.0f, nb::arg("tone_map") = "reinhard", nb::arg("transfer") = "srgb",
           nb::sig("def __init__(self, *, normal: int, position: int, eye: numpy.typing.ArrayLike, lights: list[dict[str, typing.Any]] | None = None, uv: int | None = None, base_color: numpy.typing.ArrayLike = (0.8, 0.8, 0.8), metalness: float = 0.0, roughness: float = 0.5, base_color_texture: Texture | None = None, metal_rough_texture: Texture | None = None, model: str = 'metal_rough', ambient: numpy.typing.ArrayLike = (0.0, 0.0, 0.0), background: numpy.typing.ArrayLike = (0.0, 0.0, 0.0), exposure: float = 0.0, tone_map: str = 'reinhard', transfer: str = 'srgb') -> None"),
           "The arguments of Rasterizer.shade(), with the same meaning and defaults.");

  nb::class_<Rasterizer>(m, "Rasterizer",
                         "Tiled edge-function rasterizer with a depth buffer and a visibility buffer "
                         "(see gfxcore/raster.h for the exact rules: 8 subpixel bits, top-left fill rule, "
                         "homogeneous clipping, perspective-correct barycentrics).")
      .def(nb::init<int, int, int>(), nb::arg("width"), nb::arg("height"), nb::arg("threads") = 0,
           "A width x height framebuffer (1..MAX_FRAMEBUFFER_SIZE each); threads=0 uses every core.")
      .def(
          "clear", [](Rasterizer& r, float depth) {
            nb::gil_scoped_release release;
            r.clear(depth);
          },
          nb::arg("depth") = 1.0f,
          "Resets depth to `depth` (1.0 for LESS, 0.0 for reversed-Z), ids to -1, barycentrics and attributes to 0. "
          "Views of the buffers read the cleared values; when none is alive the writes are deferred to the next "
          "draw (which writes them with its own pixels) or the next buffer access.")
      .def("draw", &draw_py, nb::arg("positions"), nb::arg("indices"), nb::arg("mvp") = nb::none(),
           nb::arg("attributes") = nb::none(), nb::arg("cull") = "back", nb::arg("depth_test") = "less",
           nb::arg("shade") = nb::none(),
           nb::sig("def draw(self, positions: numpy.typing.NDArray[numpy.float32], indices: numpy.typing.NDArray[numpy.int32] | numpy.typing.NDArray[numpy.uint32], mvp: numpy.typing.ArrayLike | None = None, attributes: numpy.typing.NDArray[numpy.float32] | None = None, cull: str = 'back', depth_test: str = 'less', shade: ShadeParams | None = None) -> dict[str, int]"),
           "Draws triangles. positions: (N, 3) float32 object space with mvp, or (N, 4) float32 clip space "
           "(mvp optional). indices: (M, 3) int32 or uint32. attributes: (N, K) float32 per vertex, "
           "interpolated perspective-correctly into `attributes` (K must match earlier draws since clear). "
           "cull: 'back' (counter-clockwise in NDC is front), 'front' or 'none'. depth_test: 'less', "
           "'greater' (reversed-Z) or 'off'. shade: a gfxcore.ShadeParams to shade as the tiles are drawn "
           "(one pass: the pixels this draw wins are lit into `hdr` and `color`, those no draw covered get "
           "the background, the attribute buffer is not written; all draws since clear() shaded or none, "
           "each with its own material but the frame's background, exposure, tone_map and transfer; the "
           "result is shade()'s, see gfxcore/raster.h). All arrays are read in place; the GIL is "
           "released. Returns counts: triangles, culled, clipped, fragments.")
      .def("shade", &shade_params_py, nb::arg("params"),
           "Shades every pixel once from the visibility buffer with a gfxcore.ShadeParams (see the keyword form).")
      .def("shade", &shade_py,
           nb::sig("def shade(self, *, normal: int, position: int, eye: numpy.typing.ArrayLike, lights: list[dict[str, typing.Any]] | None = None, uv: int | None = None, base_color: numpy.typing.ArrayLike = (0.8, 0.8, 0.8), metalness: float = 0.0, roughness: float = 0.5, base_color_texture: Texture | None = None, metal_rough_texture: Texture | None = None, model: str = 'metal_rough', ambient: numpy.typing.ArrayLike = (0.0, 0.0, 0.0), background: numpy.typing.ArrayLike = (0.0, 0.0, 0.0), exposure: float = 0.0, tone_map: str = 'reinhard', transfer: str = 'srgb') -> None"),
           "Shades every pixel once from the visibility buffer into `hdr` (linear, (H, W, 3) float32) and "
           "`color` ((H, W, 4) uint8, tone-mapped and encoded; alpha 255 where covered). normal, position, "
           "uv: the first attribute channel of the interpolated normal (3), world position (3) and texture "
           "coordinates (2) given to draw(). eye: the camera position in that space. lights: dicts "
           "{'type': 'point', 'position': p, 'color': rgb} or {'type': 'directional', 'direction': d, "
           "'color': rgb} (radiance, no distance falloff, as the seed's shader). The material: base_color "
           "(linear RGB) times base_color_texture, metalness and roughness times metal_rough_texture's B and "
           "G channels (glTF); model 'metal_rough' (Cook-Torrance GGX with the energy-conserving diffuse) or "
           "'lambert'. ambient: radiance times the base color. tone_map 'reinhard' or 'none'; transfer "
           "'srgb' or 'gamma2.2' (the seed's shader). Texture derivatives come from the pixel's 2 x 2 "
           "quad within its 128 x 128 tile. Raises ValueError after shaded draws (draw(shade=...)).")
      .def_prop_ro(
          "hdr",
          [](const Rasterizer& r) -> std::optional<nb::ndarray<nb::numpy, const float>> {
            const float* hdr = without_gil([&] { return r.hdr(); });
            if (!hdr) return std::nullopt;
            return view(hdr, r.height(), r.width(), 3);
          },
          nb::rv_policy::reference_internal, "(H, W, 3) float32 linear color of the last shade() or shaded draw, or None.")
      .def_prop_ro(
          "color",
          [](const Rasterizer& r) -> std::optional<nb::ndarray<nb::numpy, const std::uint8_t>> {
            const std::uint8_t* color = without_gil([&] { return r.color(); });
            if (!color) return std::nullopt;
            return view(color, r.height(), r.width(), 4);
          },
          nb::rv_policy::reference_internal, "(H, W, 4) uint8 encoded color of the last shade() or shaded draw, or None.")
      .def_prop_ro("width", &Rasterizer::width)
      .def_prop_ro("height", &Rasterizer::height)
      .def_prop_ro("threads", &Rasterizer::threads)
      .def_prop_ro("draw_count", [](const Rasterizer& r) { return without_gil([&] { return r.draw_count(); }); },
                   "Draws since the last clear.")
      .def_prop_ro(
          "depth", [](const Rasterizer& r) { return buffer_view(r, without_gil([&] { return r.depth(); })); },
          nb::rv_policy::reference, "(H, W) float32 stored depth; a read-only view.")
      .def_prop_ro(
          "triangle_id", [](const Rasterizer& r) { return buffer_view(r, without_gil([&] { return r.triangle_id(); })); },
          nb::rv_policy::reference, "(H, W) int32 index of the visible triangle in its draw, -1 where none.")
      .def_prop_ro(
          "draw_id", [](const Rasterizer& r) { return buffer_view(r, without_gil([&] { return r.draw_id(); })); },
          nb::rv_policy::reference, "(H, W) int32 index of the visible draw since clear, -1 where none.")
      .def_prop_ro(
          "barycentrics", [](const Rasterizer& r) { return buffer_view(r, without_gil([&] { return r.barycentrics(); }), 2); },
          nb::rv_policy::reference,
          "(H, W, 2) float32 perspective-correct weights of the visible triangle's second and third vertex.")
      .def_prop_ro(
          "attributes",
          [](const Rasterizer& r) {
            // The buffer is shared: this view keeps it alive even after a clear() replaces it.
            std::size_t c = 0;
            auto keep = new std::shared_ptr<const float[]>(without_gil([&] { return r.attributes(&c); }));
            nb::capsule owner(keep, [](void* p) noexcept { delete static_cast<std::shared_ptr<const float[]>*>(p); });
            static const float kEmpty = 0.0f;
            const float* data = c ? keep->get() : &kEmpty;
            return nb::ndarray<nb::numpy, const float>(data, {std::size_t(r.height()), std::size_t(r.width()), c}, owner);
          },
          nb::rv_policy::reference,  // the capsule owns it; nothing to tie to self
          "(H, W, K) float32 perspective-correct attributes of the visible triangle (K = 0 before any draw "
          "with attributes).");
}

}  // namespace gfxcore::py

// gfxcore.Rasterizer (gfxcore/raster.h).
#include "arrays.h"

#include <nanobind/stl/string.h>

#include <gfxcore/raster.h>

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
  long cols = 3;
  if (nb::try_cast(obj, probe, false) && probe.ndim() == 2 && probe.shape(1) == 4) cols = 4;
  ArraySpec spec = float32_rows("draw", "positions", cols);
  if (cols == 3 && nb::try_cast(obj, probe, false) && !(probe.ndim() == 2 && probe.shape(1) == 3)) {
    // Neither (N, 3) nor (N, 4): say both are accepted.
    if (probe.dtype() == nb::dtype<float>()) {
      PyErr_SetString(PyExc_ValueError, ("draw(): positions must be a C-contiguous float32 array of shape (N, 3) "
                                         "or (N, 4) (got " + describe(obj) + ")").c_str());
      throw nb::python_error();
    }
  }
  return as_input(obj, spec);
}

nb::ndarray<nb::ro, nb::device::cpu> indices_array(nb::handle obj) {
  nb::ndarray<nb::ro> probe;
  const bool is_int32 = nb::try_cast(obj, probe, false) && probe.dtype() == nb::dtype<std::int32_t>();
  ArraySpec spec = is_int32 ? ArraySpec{"draw", "indices", nb::dtype<std::int32_t>(), "int32 or uint32", 2, 3}
                            : ArraySpec{"draw", "indices", nb::dtype<std::uint32_t>(), "int32 or uint32", 2, 3};
  return as_input(obj, spec);
}

nb::dict draw_py(Rasterizer& r, nb::handle positions, nb::handle indices, nb::handle mvp, nb::handle attributes,
                 const std::string& cull, const std::string& depth_test) {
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
  DrawStats st;
  {
    nb::gil_scoped_release release;
    st = r.draw(call);
  }
  nb::dict d;
  d["triangles"] = st.triangles_in;
  d["culled"] = st.triangles_culled;
  d["clipped"] = st.triangles_clipped;
  d["fragments"] = st.fragments;
  return d;
}

template <class T>
nb::ndarray<nb::numpy, const T> view(const T* data, std::size_t h, std::size_t w, std::size_t c = 0) {
  if (c == 0) return nb::ndarray<nb::numpy, const T>(data, {h, w});
  return nb::ndarray<nb::numpy, const T>(data, {h, w, c});
}

}  // namespace

void bind_raster(nb::module_& m) {
  nb::class_<Rasterizer>(m, "Rasterizer",
                         "Tiled edge-function rasterizer with a depth buffer and a visibility buffer "
                         "(see gfxcore/raster.h for the exact rules: 8 subpixel bits, top-left fill rule, "
                         "homogeneous clipping, perspective-correct barycentrics).")
      .def(nb::init<int, int, int>(), nb::arg("width"), nb::arg("height"), nb::arg("threads") = 0,
           "A width x height framebuffer (1..8192 each); threads=0 uses every core.")
      .def(
          "clear", [](Rasterizer& r, float depth) {
            nb::gil_scoped_release release;
            r.clear(depth);
          },
          nb::arg("depth") = 1.0f,
          "Resets depth to `depth` (1.0 for LESS, 0.0 for reversed-Z), ids to -1, barycentrics and attributes to 0.")
      .def("draw", &draw_py, nb::arg("positions"), nb::arg("indices"), nb::arg("mvp") = nb::none(),
           nb::arg("attributes") = nb::none(), nb::arg("cull") = "back", nb::arg("depth_test") = "less",
           nb::sig("def draw(self, positions: numpy.typing.NDArray[numpy.float32], indices: numpy.typing.NDArray[numpy.int32] | numpy.typing.NDArray[numpy.uint32], mvp: numpy.typing.ArrayLike | None = None, attributes: numpy.typing.NDArray[numpy.float32] | None = None, cull: str = 'back', depth_test: str = 'less') -> dict[str, int]"),
           "Draws triangles. positions: (N, 3) float32 object space with mvp, or (N, 4) float32 clip space "
           "(mvp optional). indices: (M, 3) int32 or uint32. attributes: (N, K) float32 per vertex, "
           "interpolated perspective-correctly into `attributes` (K must match earlier draws since clear). "
           "cull: 'back' (counter-clockwise in NDC is front), 'front' or 'none'. depth_test: 'less', "
           "'greater' (reversed-Z) or 'off'. All arrays are read in place; the GIL is released. Returns "
           "counts: triangles, culled, clipped, fragments.")
      .def_prop_ro("width", &Rasterizer::width)
      .def_prop_ro("height", &Rasterizer::height)
      .def_prop_ro("threads", &Rasterizer::threads)
      .def_prop_ro("draw_count", &Rasterizer::draw_count, "Draws since the last clear.")
      .def_prop_ro(
          "depth", [](const Rasterizer& r) { return view(r.depth(), r.height(), r.width()); },
          nb::rv_policy::reference_internal, "(H, W) float32 stored depth; a read-only view.")
      .def_prop_ro(
          "triangle_id", [](const Rasterizer& r) { return view(r.triangle_id(), r.height(), r.width()); },
          nb::rv_policy::reference_internal, "(H, W) int32 index of the visible triangle in its draw, -1 where none.")
      .def_prop_ro(
          "draw_id", [](const Rasterizer& r) { return view(r.draw_id(), r.height(), r.width()); },
          nb::rv_policy::reference_internal, "(H, W) int32 index of the visible draw since clear, -1 where none.")
      .def_prop_ro(
          "barycentrics", [](const Rasterizer& r) { return view(r.barycentrics(), r.height(), r.width(), 2); },
          nb::rv_policy::reference_internal,
          "(H, W, 2) float32 perspective-correct weights of the visible triangle's second and third vertex.")
      .def_prop_ro(
          "attributes",
          [](const Rasterizer& r) {
            // The buffer is shared: this view keeps it alive even after a clear() replaces it.
            auto keep = new std::shared_ptr<const float[]>(r.attributes());
            nb::capsule owner(keep, [](void* p) noexcept { delete static_cast<std::shared_ptr<const float[]>*>(p); });
            const std::size_t c = r.attribute_channels();
            static const float kEmpty = 0.0f;
            const float* data = c ? keep->get() : &kEmpty;
            return nb::ndarray<nb::numpy, const float>(data, {std::size_t(r.height()), std::size_t(r.width()), c}, owner);
          },
          nb::rv_policy::reference,  // the capsule owns it; nothing to tie to self
          "(H, W, K) float32 perspective-correct attributes of the visible triangle (K = 0 before any draw "
          "with attributes).");
}

}  // namespace gfxcore::py

// gfxcore._core: the nanobind module. It only converts arguments; the work is in libgfxcore.
#include <nanobind/nanobind.h>

#include <gfxcore/version.h>

namespace nb = nanobind;

namespace gfxcore::py {
void bind_core(nb::module_& m);
void bind_math(nb::module_& m);
void bind_raster(nb::module_& m);
void bind_render(nb::module_& m);
void bind_render_scene(nb::module_& m);
void bind_scene(nb::module_& m);
void bind_shading(nb::module_& m);
void bind_texture(nb::module_& m);
void bind_testing(nb::module_& m);
}  // namespace gfxcore::py

NB_MODULE(_core, m) {
  m.doc() = "gfxcore's compiled core (import gfxcore instead)";
  m.attr("__version__") = GFXCORE_VERSION_STRING;
  gfxcore::py::bind_core(m);
  gfxcore::py::bind_math(m);
  gfxcore::py::bind_raster(m);
  gfxcore::py::bind_scene(m);
  gfxcore::py::bind_render_scene(m);
  gfxcore::py::bind_render(m);
  gfxcore::py::bind_shading(m);
  gfxcore::py::bind_texture(m);
  gfxcore::py::bind_testing(m);
}

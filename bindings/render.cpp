// gfxcore.Renderer and gfxcore.Frame (gfxcore/render.h).
#include "arrays.h"
#include "interrupt.h"

#include <nanobind/stl/function.h>
#include <nanobind/stl/string.h>

#include <gfxcore/render.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace gfxcore::py {
namespace {

template <class T>
nb::ndarray<nb::numpy, T> image_view(nb::handle owner, std::vector<T>& data, int h, int w, int channels) {
  const std::size_t shape[3] = {std::size_t(h), std::size_t(w), std::size_t(channels)};
  return nb::ndarray<nb::numpy, T>(data.data(), channels == 0 ? 2 : 3, shape, owner);
}

template <std::size_t N>
std::array<float, N> color_arg(nb::handle obj, const char* arg) {
  const auto d = as_doubles<N>(obj, "render", arg);
  std::array<float, N> r{};
  for (std::size_t i = 0; i < N; ++i) r[i] = static_cast<float>(d[i]);
  return r;
}

nb::dict stats_dict(const RenderStats& s) {
  nb::dict d;
  d["seconds"] = s.seconds;
  d["raster_seconds"] = s.raster_seconds;
  d["trace_seconds"] = s.trace_seconds;
  d["shade_seconds"] = s.shade_seconds;
  d["primary_rays"] = s.primary_rays;
  d["shadow_rays"] = s.shadow_rays;
  d["secondary_rays"] = s.secondary_rays;
  d["rays"] = s.rays();
  d["triangles_drawn"] = s.triangles_drawn;
  d["pixels_covered"] = s.pixels_covered;
  return d;
}

}  // namespace

void bind_render(nb::module_& m) {
  nb::class_<Frame>(m, "Frame", "A rendered image: color, hdr, instance and triangle are views of memory it owns.")
      .def_prop_ro("color",
                   [](nb::handle self) {
                     auto& f = nb::cast<Frame&>(self);
                     return image_view(self, f.color, f.height, f.width, 3);
                   },
                   "(H, W, 3) uint8: tone-mapped, encoded (sRGB by default).")
      .def_prop_ro("hdr",
                   [](nb::handle self) {
                     auto& f = nb::cast<Frame&>(self);
                     return image_view(self, f.hdr, f.height, f.width, 3);
                   },
                   "(H, W, 3) float32 linear radiance after exposure.")
      .def_prop_ro("instance",
                   [](nb::handle self) {
                     auto& f = nb::cast<Frame&>(self);
                     return image_view(self, f.instance, f.height, f.width, 0);
                   },
                   "(H, W) int32 instance the camera sees at each pixel center, -1: none.")
      .def_prop_ro("triangle",
                   [](nb::handle self) {
                     auto& f = nb::cast<Frame&>(self);
                     return image_view(self, f.triangle, f.height, f.width, 0);
                   },
                   "(H, W) int32 triangle of that instance's mesh, -1: none.")
      .def_prop_ro("stats", [](const Frame& f) { return stats_dict(f.stats); },
                   nb::sig("def stats(self) -> dict[str, typing.Any]"),
                   "Seconds (total, raster, trace, shade), ray counts and triangles drawn.")
      .def_ro("width", &Frame::width)
      .def_ro("height", &Frame::height);

  nb::class_<Renderer>(m, "Renderer",
                       "Renders a RenderScene: builds its acceleration structure once (native or embree backend), "
                       "then render() draws frames in mode 'raster', 'raytrace' (Whitted) or 'hybrid' "
                       "(rasterized primary visibility, ray-traced shadows, reflections and refractions). The scene "
                       "is copied; later changes to it do not reach the renderer.")
      .def(
          "__init__",
          [](Renderer* r, const RenderScene& scene, const std::string& backend, int threads) {
            const Backend b = parse_backend(backend.c_str());
            // RenderScene's mutators hold the GIL (bindings/render_scene.cpp): copy it under the
            // GIL, then build without it.
            RenderScene copy = scene;
            nb::gil_scoped_release release;
            new (r) Renderer(std::move(copy), b, threads);
          },
          nb::arg("scene"), nb::arg("backend") = "native", nb::arg("threads") = 0)
      .def(
          "render",
          [](const Renderer& r, const Camera& camera, int width, int height, const std::string& mode, int max_depth,
             bool shadows, int anisotropy, int supersample, nb::handle background, nb::handle ambient, float exposure,
             const std::string& tone_map, const std::string& transfer, nb::object progress) {
            RenderOptions o;
            o.width = width;
            o.height = height;
            o.mode = parse_render_mode(mode.c_str());
            o.max_depth = max_depth;
            o.shadows = shadows;
            o.anisotropy = anisotropy;
            o.supersample = supersample;
            o.background = color_arg<3>(background, "background");
            o.ambient = color_arg<3>(ambient, "ambient");
            o.exposure = exposure;
            o.tone_map = parse_tone_map(tone_map.c_str());
            o.transfer = parse_transfer(transfer.c_str());
            if (!progress.is_none()) {
              if (!PyCallable_Check(progress.ptr())) {
                PyErr_SetString(PyExc_TypeError, "render(): progress must be callable or None");
                throw nb::python_error();
              }
              // Called between bands on this thread; an exception (e.g. KeyboardInterrupt)
              // ends the render and propagates.
              o.progress = [progress](double fraction) {
                nb::gil_scoped_acquire acquire;
                progress(fraction);
              };
            }
            return interruptible([&](const CancelToken* cancel) {
              o.cancel = cancel;
              return r.render(camera, o);
            });
          },
          nb::arg("camera"), nb::kw_only(), nb::arg("width") = 1280, nb::arg("height") = 720,
          nb::arg("mode") = "hybrid", nb::arg("max_depth") = 6, nb::arg("shadows") = true, nb::arg("anisotropy") = 8,
          nb::arg("supersample") = 1,
          nb::arg("background") = nb::make_tuple(0.02, 0.02, 0.025), nb::arg("ambient") = nb::make_tuple(0.03, 0.03, 0.03),
          nb::arg("exposure") = 0.0f, nb::arg("tone_map") = "reinhard", nb::arg("transfer") = "srgb",
          nb::arg("progress") = nb::none(),
          nb::sig("def render(self, camera: Camera, *, width: int = 1280, height: int = 720, mode: str = 'hybrid', "
                  "max_depth: int = 6, shadows: bool = True, anisotropy: int = 8, supersample: int = 1, "
                  "background: numpy.typing.ArrayLike = (0.02, 0.02, 0.025), "
                  "ambient: numpy.typing.ArrayLike = (0.03, 0.03, 0.03), exposure: float = 0.0, "
                  "tone_map: str = 'reinhard', transfer: str = 'srgb', "
                  "progress: collections.abc.Callable[[float], None] | None = None) -> Frame"),
          "Renders one frame (the GIL is released). supersample s: s x s samples per pixel, averaged. "
          "tone_map 'reinhard' or 'none'; transfer 'srgb' or 'gamma2.2'. "
          "progress(fraction) is called between bands of rows. Ctrl-C interrupts it (KeyboardInterrupt).")
      .def_prop_ro("build_seconds", &Renderer::build_seconds)
      .def_prop_ro("triangle_count", &Renderer::triangle_count)
      .def_prop_ro("backend", [](const Renderer& r) { return std::string(backend_name(r.backend())); })
      .def_prop_ro("threads", &Renderer::threads);

  m.def("default_camera", &default_camera, nb::arg("scene"),
        "A camera that frames the scene's bounds from +z, slightly above (45 degree field of view).");
}

}  // namespace gfxcore::py

// gfxcore._files: read_image, write_image, check_image_output and load_gltf (gfxcore/io.h). Not "_io": the stub
// generator would import the standard library's builtin module of that name instead.
#include "arrays.h"

#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <gfxcore/io.h>
#include <gfxcore/render.h>

#include <cstring>
#include <stdexcept>
#include <string>

namespace nb = nanobind;
using namespace gfxcore;

NB_MODULE(_files, m) {
  m.doc() = "gfxcore's image files (OpenImageIO); use gfxcore.read_image / gfxcore.write_image";
  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const std::runtime_error& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    }
  });
  m.def(
      "read_image",
      [](const std::string& path) {
        io::Image img;
        {
          nb::gil_scoped_release release;
          img = io::read_image(path);
        }
        const std::size_t h = std::size_t(img.height), w = std::size_t(img.width), c = std::size_t(img.channels);
        if (img.type == io::PixelType::u8) {
          auto out = py::new_array<std::uint8_t, 3>({h, w, c});
          std::memcpy(out.data(), img.bytes.data(), img.bytes.size());
          return nb::cast(out);
        }
        auto out = py::new_array<float, 3>({h, w, c});
        std::memcpy(out.data(), img.bytes.data(), img.bytes.size());
        return nb::cast(out);
      },
      nb::arg("path"),
      nb::sig("def read_image(path: str) -> numpy.typing.NDArray[numpy.uint8] | numpy.typing.NDArray[numpy.float32]"),
      "Reads an image file: (H, W, C) uint8 for 8-bit files (values as stored, e.g. sRGB), float32 "
      "otherwise (integer formats normalized to [0, 1]). Raises OSError naming the file on failure.");
  m.def(
      "write_image",
      [](const std::string& path, nb::handle array) {
        nb::ndarray<nb::ro> probe;
        if (!nb::ndarray_check(array) || !nb::try_cast(array, probe, false)) {
          PyErr_SetString(PyExc_TypeError, ("write_image(): array must be an (H, W, C) or (H, W) uint8 or float32 array (got " +
                                            py::describe(array) + ")").c_str());
          throw nb::python_error();
        }
        const int ndim = int(probe.ndim());
        if (ndim != 2 && ndim != 3) {
          PyErr_SetString(PyExc_ValueError, ("write_image(): array must have shape (H, W, C) or (H, W) (got " +
                                             py::describe(array) + ")").c_str());
          throw nb::python_error();
        }
        const bool u8 = probe.dtype() == nb::dtype<std::uint8_t>();
        const auto a = py::as_input(array, py::ArraySpec{"write_image", "array", u8 ? nb::dtype<std::uint8_t>() : nb::dtype<float>(),
                                                         "uint8 or float32", ndim, -1});
        const int h = int(a.shape(0)), w = int(a.shape(1)), c = ndim == 3 ? int(a.shape(2)) : 1;
        nb::gil_scoped_release release;
        io::write_image(path, a.data(), w, h, c, u8 ? io::PixelType::u8 : io::PixelType::f32);
      },
      nb::arg("path"), nb::arg("array"),
      nb::sig("def write_image(path: str, array: numpy.typing.NDArray[numpy.uint8] | numpy.typing.NDArray[numpy.float32]) -> None"),
      "Writes an (H, W, C) or (H, W) uint8 or float32 array (C in 1..4); the format follows the "
      "extension. float32 goes to 8-bit formats (PNG, JPEG) clamped to [0, 1] and rounded; EXR and "
      "HDR keep floats. The file is written to a temporary file in the same folder and renamed into "
      "place: the path never holds a partial file. Raises OSError naming the file on failure.");
  m.def("check_image_output", &io::check_image_output, nb::arg("path"),
        "Raises the OSError write_image would raise for the path alone (no writer for the extension, "
        "the folder missing or not writable, the path a folder), without writing.");
  m.def(
      "load_gltf",
      [](const std::string& path, const std::vector<std::string>& allow_paths) {
        io::LoadOptions options;
        options.allow_paths = allow_paths;
        try {
          nb::gil_scoped_release release;
          return io::load_gltf(path, options);
        } catch (const io::FileError& e) {
          PyErr_SetString(PyExc_OSError, e.what());
        } catch (const std::runtime_error& e) {
          PyErr_SetString(PyExc_ValueError, e.what());
        } catch (const std::invalid_argument& e) {
          PyErr_SetString(PyExc_ValueError, e.what());
        }
        throw nb::python_error();
      },
      nb::arg("path"), nb::arg("allow_paths") = std::vector<std::string>(),
      // The RenderScene type lives in gfxcore._core (gfxcore.load_gltf carries the precise type).
      nb::sig("def load_gltf(path: str, allow_paths: list[str] = []) -> object"),
      "Loads a glTF 2.0 file into a gfxcore.RenderScene (the GIL is released). Files it references must lie "
      "in the model's folder or one of allow_paths. Raises OSError when a file cannot or may not be read and "
      "ValueError naming the file and the problem for malformed or unsupported content.");
}

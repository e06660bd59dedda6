// Transform builders and the vertex stage (gfxcore/math.h).
#include "arrays.h"

#include <gfxcore/math.h>

#include <nanobind/stl/optional.h>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace gfxcore::py {
namespace {

Point3d point(nb::handle obj, const char* fn, const char* arg) {
  const auto v = as_doubles<3>(obj, fn, arg);
  return {v[0], v[1], v[2]};
}
Vector3d vector(nb::handle obj, const char* fn, const char* arg) {
  const auto v = as_doubles<3>(obj, fn, arg);
  return {v[0], v[1], v[2]};
}


nb::object project_py(nb::handle points, nb::handle mvp, int width, int height, nb::handle out) {
  const auto in = as_input(points, float32_rows("project", "points", 3));
  const Mat4 m = as_mat4(mvp, "project", "mvp");
  const std::size_t n = in.shape(0);
  float* dst = nullptr;
  nb::object result;
  if (out.is_none()) {
    auto fresh = new_array<float, 2>({n, 3});
    dst = fresh.data();
    result = nb::cast(fresh);
  } else {
    const auto o = as_output(out, float32_rows("project", "out", 3));
    if (o.shape(0) != n)
      throw std::invalid_argument("project(): out must have as many rows as points (" +
                                  std::to_string(n) + "), got " + std::to_string(o.shape(0)));
    dst = static_cast<float*>(o.data());
    const auto a = reinterpret_cast<std::uintptr_t>(in.data()), b = reinterpret_cast<std::uintptr_t>(dst);
    const std::uintptr_t bytes = n * 3 * sizeof(float);
    if (a != b && a < b + bytes && b < a + bytes)
      throw std::invalid_argument("project(): out overlaps points without being the same memory");
    result = nb::borrow(out);
  }
  const StridedView<const Point3f> src(static_cast<const Point3f*>(in.data()), n);
  const StridedView<ScreenPoint> dview(reinterpret_cast<ScreenPoint*>(dst), n);
  {
    nb::gil_scoped_release release;
    project(src, m, width, height, dview);
  }
  return result;
}

}  // namespace

void bind_math(nb::module_& m) {
  m.def(
      "perspective",
      [](double fovy, double aspect, double n, double f, bool rz) { return to_numpy(perspective(fovy, aspect, n, f, rz)); },
      nb::arg("fovy_deg"), nb::arg("aspect"), nb::arg("near"), nb::arg("far"), nb::arg("reversed_z") = false,
      nb::sig("def perspective(fovy_deg: float, aspect: float, near: float, far: float, reversed_z: bool = False) -> numpy.typing.NDArray[numpy.float64]"),
      "Perspective projection (4x4 float64, row-major, for column vectors) from the vertical "
      "field of view in degrees, the aspect ratio width / height and the near and far "
      "distances (0 < near < far; far may be math.inf). OpenGL clip space: near -> z_ndc = -1, "
      "far -> +1; with reversed_z, near -> +1 and far -> -1 (stored depth 1 and 0).");
  m.def(
      "frustum",
      [](double l, double r, double b, double t, double n, double f, bool rz) { return to_numpy(frustum(l, r, b, t, n, f, rz)); },
      nb::arg("l"), nb::arg("r"), nb::arg("b"), nb::arg("t"), nb::arg("n"), nb::arg("f"), nb::arg("reversed_z") = false,
      nb::sig("def frustum(l: float, r: float, b: float, t: float, n: float, f: float, reversed_z: bool = False) -> numpy.typing.NDArray[numpy.float64]"),
      "Perspective projection of the near-plane window [l, r] x [b, t] at distance n, far "
      "plane at f (0 < n < f; f may be math.inf).");
  m.def(
      "orthographic",
      [](double l, double r, double b, double t, double n, double f, bool rz) { return to_numpy(orthographic(l, r, b, t, n, f, rz)); },
      nb::arg("l"), nb::arg("r"), nb::arg("b"), nb::arg("t"), nb::arg("n"), nb::arg("f"), nb::arg("reversed_z") = false,
      nb::sig("def orthographic(l: float, r: float, b: float, t: float, n: float, f: float, reversed_z: bool = False) -> numpy.typing.NDArray[numpy.float64]"),
      "Orthographic projection of the eye-space box [l, r] x [b, t] x [-n, -f] onto NDC.");
  m.def(
      "look_at",
      [](nb::handle eye, nb::handle target, nb::handle up) {
        return to_numpy(look_at(point(eye, "look_at", "eye"), point(target, "look_at", "target"),
                                vector(up, "look_at", "up")));
      },
      nb::arg("eye"), nb::arg("target"), nb::arg("up"),
      nb::sig("def look_at(eye: numpy.typing.ArrayLike, target: numpy.typing.ArrayLike, up: numpy.typing.ArrayLike) -> numpy.typing.NDArray[numpy.float64]"),
      "View matrix of a camera at eye looking at target (the camera looks down its -z axis).");
  m.def(
      "translate", [](double x, double y, double z) { return to_numpy(translate(x, y, z)); },
      nb::arg("x"), nb::arg("y"), nb::arg("z"),
      nb::sig("def translate(x: float, y: float, z: float) -> numpy.typing.NDArray[numpy.float64]"),
      "Translation matrix.");
  m.def(
      "rotate",
      [](double deg, nb::handle axis) { return to_numpy(rotate(deg, vector(axis, "rotate", "axis"))); },
      nb::arg("deg"), nb::arg("axis"),
      nb::sig("def rotate(deg: float, axis: numpy.typing.ArrayLike) -> numpy.typing.NDArray[numpy.float64]"),
      "Rotation by deg degrees about axis (right-hand rule); exact for multiples of 90.");
  m.def(
      "scale",
      [](double x, std::optional<double> y, std::optional<double> z) {
        return to_numpy(scale(x, y.value_or(x), z.value_or(y.value_or(x))));
      },
      nb::arg("x"), nb::arg("y") = nb::none(), nb::arg("z") = nb::none(),
      nb::sig("def scale(x: float, y: float | None = None, z: float | None = None) -> numpy.typing.NDArray[numpy.float64]"),
      "Scale matrix; scale(s) scales uniformly.");
  m.def("project", &project_py, nb::arg("points"), nb::arg("mvp"), nb::arg("width"), nb::arg("height"),
        nb::kw_only(), nb::arg("out") = nb::none(),
        nb::sig("def project(points: numpy.typing.NDArray[numpy.float32], mvp: numpy.typing.ArrayLike, width: int, height: int, *, out: numpy.typing.NDArray[numpy.float32] | None = None) -> numpy.typing.NDArray[numpy.float32]"),
        "Projects (N, 3) float32 object-space points through mvp onto a width x height "
        "framebuffer. Returns (N, 3) float32 rows (x, y, depth): pixel coordinates with the "
        "origin at the top-left corner and y down, and the stored depth (z_ndc + 1) / 2. "
        "Points on or behind the eye plane (clip w <= 0) give NaN rows. points is read in "
        "place (C-contiguous float32 required, never copied); mvp is any (4, 4) array-like "
        "(its 16 numbers are read as float64). The result is a new array, or out (an (N, 3) "
        "float32 C-contiguous array, which may be points itself). Releases the GIL.");
}

}  // namespace gfxcore::py

// gfxcore.shading (gfxcore/shading.h): vectorized BRDFs and tone mapping.
#include "arrays.h"

#include <nanobind/stl/tuple.h>

#include <gfxcore/shading.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

namespace gfxcore::py {
namespace {

// A direction argument: an (N, 3) float32 array read in place, or one direction given
// as any (3,) array-like (copied by value and repeated).
struct Directions {
  nb::ndarray<nb::ro, nb::device::cpu> array;
  Vector3f single{};
  StridedView<const Vector3f> view;
};

void directions(nb::handle obj, const char* fn, const char* name, Directions& d) {
  nb::ndarray<nb::ro> probe;
  if (nb::ndarray_check(obj) && nb::try_cast(obj, probe, false) && probe.ndim() == 2) {
    d.array = as_input(obj, float32_rows(fn, name, 3));
    d.view = {static_cast<const Vector3f*>(d.array.data()), d.array.shape(0)};
    return;
  }
  const auto v = as_doubles<3>(obj, fn, name);
  d.single = {float(v[0]), float(v[1]), float(v[2])};
  d.view = {&d.single, 1};
}

// A per-sample scalar: a Python number (repeated) or an (N,) float32 array read in place.
struct Scalars {
  nb::ndarray<nb::ro, nb::device::cpu> array;
  float single = 0.0f;
  StridedView<const float> view;
};

void scalars(nb::handle obj, const char* fn, const char* name, Scalars& s) {
  if (nb::ndarray_check(obj)) {
    s.array = as_input(obj, ArraySpec{fn, name, nb::dtype<float>(), "float32", 1, -1});
    s.view = {static_cast<const float*>(s.array.data()), s.array.shape(0)};
    return;
  }
  if (!nb::try_cast(obj, s.single, true)) {
    PyErr_SetString(PyExc_TypeError, (std::string(fn) + "(): " + name + " must be a number or an (N,) float32 array (got " +
                                      describe(obj) + ")").c_str());
    throw nb::python_error();
  }
  s.view = {&s.single, 1};
}

std::size_t count_of(std::initializer_list<std::size_t> sizes) {
  std::size_t n = 1;
  for (std::size_t s : sizes) n = std::max(n, s);
  return n;
}

// Elementwise f over a Python number or a C-contiguous float32 array of any shape.
template <class F>
nb::object elementwise(nb::handle x, const char* fn, F f) {
  if (!nb::ndarray_check(x)) {
    float v;
    if (!nb::try_cast(x, v, true)) {
      PyErr_SetString(PyExc_TypeError, (std::string(fn) + "(): x must be a number or a float32 array (got " + describe(x) + ")").c_str());
      throw nb::python_error();
    }
    return nb::float_(f(v));
  }
  nb::ndarray<nb::ro> probe;
  if (!nb::try_cast(x, probe, false)) {
    PyErr_SetString(PyExc_TypeError, (std::string(fn) + "(): x must be a float32 array (got " + describe(x) + ")").c_str());
    throw nb::python_error();
  }
  const auto in = as_input(x, ArraySpec{fn, "x", nb::dtype<float>(), "float32", int(probe.ndim()), -1});
  std::vector<std::size_t> shape(in.ndim());
  std::size_t n = 1;
  for (std::size_t i = 0; i < in.ndim(); ++i) n *= (shape[i] = in.shape(i));
  std::unique_ptr<float[]> buffer(new float[std::max<std::size_t>(n, 1)]);
  const float* src = static_cast<const float*>(in.data());
  {
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < n; ++i) buffer[i] = f(src[i]);
  }
  nb::capsule owner(buffer.get(), [](void* p) noexcept { delete[] static_cast<float*>(p); });
  float* data = buffer.release();
  return nb::cast(nb::ndarray<nb::numpy, float>(data, shape.size(), shape.data(), owner));
}


}  // namespace

void bind_shading(nb::module_& parent) {
  nb::module_ m = parent.def_submodule("shading", "BRDFs and tone mapping (gfxcore/shading.h), vectorized.");
  m.attr("PI") = shading::kPi;
  m.def(
      "cook_torrance",
      [](nb::handle n, nb::handle l, nb::handle v, nb::handle roughness, nb::handle f0) {
        Directions dn, dl, dv;
        Scalars sr, sf;
        directions(n, "cook_torrance", "n", dn);
        directions(l, "cook_torrance", "l", dl);
        directions(v, "cook_torrance", "v", dv);
        scalars(roughness, "cook_torrance", "roughness", sr);
        scalars(f0, "cook_torrance", "f0", sf);
        const std::size_t count = count_of({dn.view.size(), dl.view.size(), dv.view.size(), sr.view.size(), sf.view.size()});
        auto D = new_array<float, 1>({count}), F = new_array<float, 1>({count});
        auto G = new_array<float, 1>({count}), fr = new_array<float, 1>({count});
        {
          nb::gil_scoped_release release;
          shading::cook_torrance(count, dn.view, dl.view, dv.view, sr.view, sf.view, D.data(), F.data(), G.data(), fr.data());
        }
        return nb::make_tuple(D, F, G, fr);
      },
      nb::arg("n"), nb::arg("l"), nb::arg("v"), nb::arg("roughness"), nb::arg("f0"),
      nb::sig("def cook_torrance(n: numpy.typing.ArrayLike, l: numpy.typing.ArrayLike, v: numpy.typing.ArrayLike, roughness: float | numpy.typing.NDArray[numpy.float32], f0: float | numpy.typing.NDArray[numpy.float32]) -> tuple[numpy.typing.NDArray[numpy.float32], numpy.typing.NDArray[numpy.float32], numpy.typing.NDArray[numpy.float32], numpy.typing.NDArray[numpy.float32]]"),
      "The Cook-Torrance terms (D, F, G, f_r), each an (N,) float32 array: GGX D with alpha = "
      "roughness^2, Fresnel-Schlick F, Smith/Schlick-GGX G with k = (roughness + 1)^2 / 8, and "
      "f_r = D F G / (4 n.v n.l) (0 below the horizon). n, l, v: unit directions, each an (N, 3) "
      "float32 array (read in place) or one direction; roughness, f0: numbers or (N,) float32 arrays.");
  m.def(
      "metal_rough",
      [](nb::handle n, nb::handle l, nb::handle v, nb::handle base, nb::handle metalness, nb::handle roughness) {
        Directions dn, dl, dv, db;
        Scalars sm, sr;
        directions(n, "metal_rough", "n", dn);
        directions(l, "metal_rough", "l", dl);
        directions(v, "metal_rough", "v", dv);
        directions(base, "metal_rough", "base_color", db);
        scalars(metalness, "metal_rough", "metalness", sm);
        scalars(roughness, "metal_rough", "roughness", sr);
        const std::size_t count =
            count_of({dn.view.size(), dl.view.size(), dv.view.size(), db.view.size(), sm.view.size(), sr.view.size()});
        auto out = new_array<float, 2>({count, 3});
        {
          nb::gil_scoped_release release;
          shading::metal_rough(count, dn.view, dl.view, dv.view, db.view, sm.view, sr.view, out.data());
        }
        return out;
      },
      nb::arg("n"), nb::arg("l"), nb::arg("v"), nb::arg("base_color"), nb::arg("metalness"), nb::arg("roughness"),
      nb::sig("def metal_rough(n: numpy.typing.ArrayLike, l: numpy.typing.ArrayLike, v: numpy.typing.ArrayLike, base_color: numpy.typing.ArrayLike, metalness: float | numpy.typing.NDArray[numpy.float32], roughness: float | numpy.typing.NDArray[numpy.float32]) -> numpy.typing.NDArray[numpy.float32]"),
      "The metal-rough BRDF (N, 3), per RGB channel: F0 = mix(0.04, base_color, metalness), "
      "specular D F G / (4 n.v n.l) and the energy-conserving diffuse (1 - F)(1 - metalness) "
      "base_color / pi. base_color: (N, 3) float32 linear RGB or one color.");
  m.def(
      "blinn_phong",
      [](nb::handle n, nb::handle l, nb::handle v, float k_s, float shininess) {
        Directions dn, dl, dv;
        directions(n, "blinn_phong", "n", dn);
        directions(l, "blinn_phong", "l", dl);
        directions(v, "blinn_phong", "v", dv);
        const std::size_t count = count_of({dn.view.size(), dl.view.size(), dv.view.size()});
        for (std::size_t s : {dn.view.size(), dl.view.size(), dv.view.size()})
          if (s != count && s != 1) throw std::invalid_argument("blinn_phong(): n, l, v must have the same length or one element");
        auto out = new_array<float, 1>({count});
        auto at = [](const StridedView<const Vector3f>& d, std::size_t i) { return d.size() == 1 ? d[0] : d[i]; };
        for (std::size_t i = 0; i < count; ++i)
          out.data()[i] = shading::blinn_phong(at(dn.view, i), at(dl.view, i), at(dv.view, i), k_s, shininess);
        return out;
      },
      nb::arg("n"), nb::arg("l"), nb::arg("v"), nb::arg("k_s"), nb::arg("shininess"),
      nb::sig("def blinn_phong(n: numpy.typing.ArrayLike, l: numpy.typing.ArrayLike, v: numpy.typing.ArrayLike, k_s: float, shininess: float) -> numpy.typing.NDArray[numpy.float32]"),
      "Blinn-Phong specular k_s max(0, n.h)^shininess, (N,) float32 (0 below the horizon).");
  m.def("f0_from_ior", &shading::f0_from_ior, nb::arg("eta"), "((eta - 1) / (eta + 1))^2: 0.04 for eta = 1.5.");
  m.def("lambert", [](nb::handle x) { return elementwise(x, "lambert", [](float a) { return shading::lambert(a); }); },
        nb::arg("albedo"), nb::sig("def lambert(albedo: float | numpy.typing.NDArray[numpy.float32]) -> typing.Any"),
        "albedo / pi (elementwise).");
  m.def("reinhard", [](nb::handle x) { return elementwise(x, "reinhard", [](float a) { return shading::reinhard(a); }); },
        nb::arg("x"), nb::sig("def reinhard(x: float | numpy.typing.NDArray[numpy.float32]) -> typing.Any"),
        "Reinhard tone mapping x / (1 + x) (elementwise).");
  m.def(
      "exposure", [](nb::handle x, float ev) { return elementwise(x, "exposure", [ev](float a) { return shading::exposure(a, ev); }); },
      nb::arg("x"), nb::arg("ev"), nb::sig("def exposure(x: float | numpy.typing.NDArray[numpy.float32], ev: float) -> typing.Any"),
      "x * 2^ev (elementwise).");
  m.def("srgb_encode", [](nb::handle x) { return elementwise(x, "srgb_encode", [](float a) { return shading::srgb_encode(a); }); },
        nb::arg("x"), nb::sig("def srgb_encode(x: float | numpy.typing.NDArray[numpy.float32]) -> typing.Any"),
        "The exact sRGB transfer function, linear to encoded, clamped to [0, 1] (elementwise).");
  m.def("srgb_decode", [](nb::handle x) { return elementwise(x, "srgb_decode", [](float a) { return shading::srgb_decode(a); }); },
        nb::arg("x"), nb::sig("def srgb_decode(x: float | numpy.typing.NDArray[numpy.float32]) -> typing.Any"),
        "The exact sRGB transfer function, encoded to linear (elementwise).");
  m.def(
      "gamma_encode",
      [](nb::handle x, float gamma) { return elementwise(x, "gamma_encode", [gamma](float a) { return shading::gamma_encode(a, gamma); }); },
      nb::arg("x"), nb::arg("gamma") = 2.2f,
      nb::sig("def gamma_encode(x: float | numpy.typing.NDArray[numpy.float32], gamma: float = 2.2) -> typing.Any"),
      "x^(1 / gamma) (elementwise; the seed's shader uses 2.2).");
}

}  // namespace gfxcore::py

// gfxcore.Texture (gfxcore/texture.h).
#include "arrays.h"

#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <gfxcore/shading.h>
#include <gfxcore/texture.h>

#include <algorithm>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace gfxcore::py {
namespace {

Wrap parse_wrap(const std::string& s) {
  if (s == "repeat") return Wrap::repeat;
  if (s == "clamp") return Wrap::clamp;
  if (s == "mirror") return Wrap::mirror;
  throw std::invalid_argument("Texture(): wrap must be 'repeat', 'clamp' or 'mirror', got '" + s + "'");
}

const char* wrap_name(Wrap w) { return w == Wrap::repeat ? "repeat" : w == Wrap::clamp ? "clamp" : "mirror"; }

// wrap= is one mode name for both axes or a (u, v) pair of names.
std::pair<Wrap, Wrap> parse_wraps(nb::handle wrap) {
  std::string one;
  if (nb::try_cast(wrap, one)) return {parse_wrap(one), parse_wrap(one)};
  nb::sequence seq;
  std::string u, v;
  if (!nb::try_cast(wrap, seq) || nb::len(seq) != 2 || !nb::try_cast(seq[0], u) || !nb::try_cast(seq[1], v)) {
    PyErr_SetString(PyExc_TypeError, ("Texture(): wrap must be a mode name or a (u, v) pair of mode names (got " +
                                      describe(wrap) + ")").c_str());
    throw nb::python_error();
  }
  return {parse_wrap(u), parse_wrap(v)};
}

Filter parse_filter(const std::string& s) {
  if (s == "nearest") return Filter::nearest;
  if (s == "bilinear") return Filter::bilinear;
  if (s == "trilinear") return Filter::trilinear;
  if (s == "anisotropic") return Filter::anisotropic;
  throw std::invalid_argument("sample(): filter must be 'nearest', 'bilinear', 'trilinear' or 'anisotropic', got '" + s + "'");
}

Texture make_texture(nb::handle image, nb::handle wrap, bool mipmaps, std::optional<bool> srgb) {
  nb::ndarray<nb::ro> probe;
  if (!nb::ndarray_check(image) || !nb::try_cast(image, probe, false)) {
    PyErr_SetString(PyExc_TypeError, ("Texture(): image must be an (H, W, C) or (H, W) uint8 or float32 array (got " +
                                      describe(image) + ")").c_str());
    throw nb::python_error();
  }
  const int ndim = int(probe.ndim());
  if (ndim != 2 && ndim != 3) {
    PyErr_SetString(PyExc_ValueError, ("Texture(): image must have shape (H, W, C) or (H, W) (got " + describe(image) + ")").c_str());
    throw nb::python_error();
  }
  const bool u8 = probe.dtype() == nb::dtype<std::uint8_t>();
  const ArraySpec spec{"Texture", "image", u8 ? nb::dtype<std::uint8_t>() : nb::dtype<float>(), "uint8 or float32", ndim, -1};
  const auto a = as_input(image, spec);
  const int h = int(a.shape(0)), w = int(a.shape(1)), c = ndim == 3 ? int(a.shape(2)) : 1;
  const auto [wu, wv] = parse_wraps(wrap);
  const bool decode = srgb.value_or(u8);  // 8-bit images are sRGB unless told otherwise
  nb::gil_scoped_release release;
  if (u8) return Texture::from_u8(static_cast<const std::uint8_t*>(a.data()), w, h, c, decode, wu, wv, mipmaps);
  if (!decode) return Texture(static_cast<const float*>(a.data()), w, h, c, wu, wv, mipmaps);
  std::vector<float> linear(static_cast<const float*>(a.data()), static_cast<const float*>(a.data()) + std::size_t(w) * h * c);
  for (std::size_t i = 0; i < linear.size(); ++i)
    if (int(i % std::size_t(c)) != 3) linear[i] = shading::srgb_decode(linear[i]);
  return Texture(linear.data(), w, h, c, wu, wv, mipmaps);
}

// (N, 2) float32 read in place, or one (2,) array-like repeated.
struct Coords {
  nb::ndarray<nb::ro, nb::device::cpu> array;
  Vec2f single{};
  StridedView<const Vec2f> view;
};

void coords(nb::handle obj, const char* name, Coords& out) {
  if (obj.is_none()) return;
  nb::ndarray<nb::ro> probe;
  if (nb::ndarray_check(obj) && nb::try_cast(obj, probe, false) && probe.ndim() == 2) {
    out.array = as_input(obj, float32_rows("sample", name, 2));
    out.view = {static_cast<const Vec2f*>(out.array.data()), out.array.shape(0)};
    return;
  }
  double v[2];
  nb::sequence seq;
  if (!nb::try_cast(obj, seq) || nb::len(seq) != 2 || !nb::try_cast(seq[0], v[0]) || !nb::try_cast(seq[1], v[1])) {
    PyErr_SetString(PyExc_TypeError, (std::string("sample(): ") + name + " must be an (N, 2) float32 array or one (u, v) pair (got " +
                                      describe(obj) + ")").c_str());
    throw nb::python_error();
  }
  out.single = {float(v[0]), float(v[1])};
  out.view = {&out.single, 1};
}

}  // namespace

void bind_texture(nb::module_& m) {
  nb::class_<Texture>(m, "Texture",
                      "A texture with a box-filtered mip pyramid, sampled nearest, bilinear, trilinear or "
                      "anisotropic (see gfxcore/texture.h for the exact conventions).")
      .def("__init__",
           [](Texture* self, nb::handle image, nb::handle wrap, bool mipmaps, std::optional<bool> srgb) {
             new (self) Texture(make_texture(image, wrap, mipmaps, srgb));
           },
           nb::arg("image"), nb::arg("wrap") = "repeat", nb::arg("mipmaps") = true, nb::arg("srgb") = nb::none(),
           nb::sig("def __init__(self, image: numpy.typing.NDArray[numpy.uint8] | numpy.typing.NDArray[numpy.float32], wrap: str | tuple[str, str] = 'repeat', mipmaps: bool = True, srgb: bool | None = None) -> None"),
           "From an (H, W, C) or (H, W) image, C in 1..4: uint8 (sRGB-encoded unless srgb=False; alpha "
           "is linear) or float32 (linear unless srgb=True). The texels are copied and decoded to linear "
           "float once. wrap: 'repeat', 'clamp' or 'mirror' for both axes, or a (u, v) pair of them "
           "(u along a row, v along a column; glTF's wrapS, wrapT).")
      .def_prop_ro("width", &Texture::width)
      .def_prop_ro("height", &Texture::height)
      .def_prop_ro("channels", &Texture::channels)
      .def_prop_ro(
          "wrap",
          [](const Texture& t) -> nb::object {
            if (t.wrap_u() == t.wrap_v()) return nb::str(wrap_name(t.wrap_u()));
            return nb::make_tuple(wrap_name(t.wrap_u()), wrap_name(t.wrap_v()));
          },
          nb::sig("def wrap(self) -> str | tuple[str, str]"),
          "The wrap mode: one name when both axes agree, else the (u, v) pair.")
      .def_prop_ro("wrap_u", [](const Texture& t) { return std::string(wrap_name(t.wrap_u())); })
      .def_prop_ro("wrap_v", [](const Texture& t) { return std::string(wrap_name(t.wrap_v())); })
      .def_prop_ro(
          "levels",
          [](nb::pointer_and_handle<Texture> self) {
            const Texture& t = *self.p;
            nb::list out;
            for (int k = 0; k < t.levels(); ++k) {
              const std::size_t shape[3] = {std::size_t(t.level_height(k)), std::size_t(t.level_width(k)), std::size_t(t.channels())};
              out.append(nb::ndarray<nb::numpy, const float>(t.level_data(k), 3, shape, self.h));
            }
            return out;
          },
          nb::sig("def levels(self) -> list[numpy.typing.NDArray[numpy.float32]]"),
          "The mip pyramid, level 0 first: (H_k, W_k, C) float32 linear texels, read-only views that keep "
          "the texture alive.")
      .def(
          "mip_level",
          [](const Texture& t, nb::handle dx, nb::handle dy) -> nb::object {
            Coords cx, cy;
            coords(dx, "duv_dx", cx);
            coords(dy, "duv_dy", cy);
            if (cx.view.empty() || cy.view.empty()) throw std::invalid_argument("mip_level(): give duv_dx and duv_dy");
            const std::size_t n = std::max(cx.view.size(), cy.view.size());
            if ((cx.view.size() != n && cx.view.size() != 1) || (cy.view.size() != n && cy.view.size() != 1))
              throw std::invalid_argument("mip_level(): duv_dx and duv_dy must have the same length or one element");
            auto at = [](const StridedView<const Vec2f>& v, std::size_t i) { return v.size() == 1 ? v[0] : v[i]; };
            if (cx.array.is_valid() || cy.array.is_valid()) {
              auto out = new_array<float, 1>({n});
              for (std::size_t i = 0; i < n; ++i) out.data()[i] = t.mip_level(at(cx.view, i), at(cy.view, i));
              return nb::cast(out);
            }
            return nb::float_(t.mip_level(cx.view[0], cy.view[0]));
          },
          nb::arg("duv_dx"), nb::arg("duv_dy"),
          nb::sig("def mip_level(self, duv_dx: numpy.typing.ArrayLike, duv_dy: numpy.typing.ArrayLike) -> typing.Any"),
          "lambda = log2(rho), rho the longer footprint in level-0 texels: a float for one (du, dv) pair, "
          "an (N,) float32 array for (N, 2) arrays.")
      .def(
          "sample",
          [](const Texture& t, nb::handle uv, nb::handle dx, nb::handle dy, const std::string& filter, int max_aniso) {
            Coords cu, cx, cy;
            coords(uv, "uv", cu);
            coords(dx, "duv_dx", cx);
            coords(dy, "duv_dy", cy);
            if (cu.view.empty()) throw std::invalid_argument("sample(): uv is required");
            const std::size_t n = std::max({cu.view.size(), cx.view.size(), cy.view.size()});
            auto out = new_array<float, 2>({n, std::size_t(t.channels())});
            const Filter f = parse_filter(filter);
            {
              nb::gil_scoped_release release;
              t.sample(n, cu.view, cx.view, cy.view, f, max_aniso, out.data());
            }
            return out;
          },
          nb::arg("uv"), nb::arg("duv_dx") = nb::none(), nb::arg("duv_dy") = nb::none(), nb::arg("filter") = "trilinear",
          nb::arg("max_anisotropy") = 16,
          nb::sig("def sample(self, uv: numpy.typing.ArrayLike, duv_dx: numpy.typing.ArrayLike | None = None, duv_dy: numpy.typing.ArrayLike | None = None, filter: str = 'trilinear', max_anisotropy: int = 16) -> numpy.typing.NDArray[numpy.float32]"),
          "Samples at texture coordinates uv ((N, 2) float32, read in place, or one pair): (N, C) float32 "
          "linear values. Trilinear and anisotropic filtering need the screen-space derivatives duv_dx and "
          "duv_dy ((N, 2) or one pair); max_anisotropy in 1..16. Releases the GIL.");
}

}  // namespace gfxcore::py

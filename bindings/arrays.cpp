#include "arrays.h"

#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace gfxcore::py {

namespace {
// str(x), as Python spells it.
std::string text(nb::handle x) {
  nb::object s = nb::steal(PyObject_Str(x.ptr()));
  if (!s.is_valid()) {
    PyErr_Clear();
    return "?";
  }
  const char* utf8 = PyUnicode_AsUTF8(s.ptr());
  if (utf8 == nullptr) {
    PyErr_Clear();
    return "?";
  }
  return utf8;
}
}  // namespace

std::string describe(nb::handle obj) {
  const std::string type = text(nb::getattr(obj.type(), "__name__", nb::str("object")));
  if (nb::hasattr(obj, "dtype") && nb::hasattr(obj, "shape")) {
    const std::string dtype = text(obj.attr("dtype"));
    const std::string shape = text(obj.attr("shape"));
    return type + " of dtype " + dtype + " and shape " + shape;
  }
  return type;
}

namespace {

std::string expected(const ArraySpec& s) {
  std::string shape = s.ndim == 1 ? "(N,)" : (s.cols < 0 ? "(N, K)" : "(N, " + std::to_string(s.cols) + ")");
  return std::string("a C-contiguous ") + s.dtype_name + " array of shape " + shape;
}

[[noreturn]] void raise(PyObject* type, const ArraySpec& s, const std::string& problem, nb::handle obj) {
  const std::string msg = std::string(s.fn) + "(): " + s.arg + " must be " + expected(s) + "; " +
                          problem + " (got " + describe(obj) + ")";
  PyErr_SetString(type, msg.c_str());
  throw nb::python_error();
}

// Checks dtype, shape and layout of an array that was imported without conversion.
template <class Array>
void check(const Array& a, const ArraySpec& s, nb::handle obj) {
  if (a.dtype() != s.dtype) raise(PyExc_TypeError, s, "wrong dtype", obj);
  if (a.device_type() != nb::device::cpu::value) raise(PyExc_ValueError, s, "not in CPU memory", obj);
  if (static_cast<int>(a.ndim()) != s.ndim) raise(PyExc_ValueError, s, "wrong number of dimensions", obj);
  if (s.cols >= 0 && static_cast<long>(a.shape(a.ndim() - 1)) != s.cols)
    raise(PyExc_ValueError, s, "wrong size of the last axis", obj);
  // C order: the last axis has stride 1, each earlier one spans the rest. Axes of
  // extent 1 may carry any stride, and an empty array is contiguous whatever its strides.
  for (std::size_t i = 0; i < a.ndim(); ++i)
    if (a.shape(i) == 0) return;
  std::int64_t expect = 1;
  for (std::size_t i = a.ndim(); i-- > 0;) {
    if (a.shape(i) != 1 && a.stride(i) != expect)
      raise(PyExc_ValueError, s, "not C-contiguous; pass numpy.ascontiguousarray(...)", obj);
    expect *= static_cast<std::int64_t>(a.shape(i));
  }
}

}  // namespace

nb::ndarray<nb::ro, nb::device::cpu> as_input(nb::handle obj, const ArraySpec& spec) {
  nb::ndarray<nb::ro> any;
  if (!nb::try_cast(obj, any, /*convert=*/false)) raise(PyExc_TypeError, spec, "not an array", obj);
  check(any, spec, obj);
  return nb::ndarray<nb::ro, nb::device::cpu>(any);
}

nb::ndarray<nb::device::cpu> as_output(nb::handle obj, const ArraySpec& spec) {
  nb::ndarray<nb::ro> any;
  if (!nb::try_cast(obj, any, /*convert=*/false)) raise(PyExc_TypeError, spec, "not an array", obj);
  check(any, spec, obj);
  nb::ndarray<> writable;
  if (!nb::try_cast(obj, writable, /*convert=*/false)) raise(PyExc_ValueError, spec, "it is read-only", obj);
  return nb::ndarray<nb::device::cpu>(writable);
}

namespace {

// Reads `count` numbers from a 1-D or 2-D array-like into `out` (row-major).
void read_numbers(nb::handle obj, std::size_t rows, std::size_t cols, double* out, const char* fn,
                  const char* arg) {
  const std::string want = rows == 1 ? "(" + std::to_string(cols) + ",)"
                                     : "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")";
  auto fail = [&](PyObject* type, const std::string& why) {
    const std::string msg = std::string(fn) + "(): " + arg + " must be an array-like of numbers of shape " +
                            want + "; " + why + " (got " + describe(obj) + ")";
    PyErr_SetString(type, msg.c_str());
    throw nb::python_error();
  };
  const std::size_t ndim = rows == 1 ? 1 : 2;
  nb::ndarray<nb::ro> a;
  if (nb::ndarray_check(obj) && nb::try_cast(obj, a, false)) {
    if (a.ndim() != ndim || (ndim == 2 && a.shape(0) != rows) || a.shape(ndim - 1) != cols)
      fail(PyExc_ValueError, "wrong shape");
    if (a.device_type() != nb::device::cpu::value) fail(PyExc_ValueError, "not in CPU memory");
    const auto code = static_cast<nb::dlpack::dtype_code>(a.dtype().code);
    const auto bits = a.dtype().bits;
    const auto* base = static_cast<const std::uint8_t*>(a.data());
    for (std::size_t r = 0; r < rows; ++r)
      for (std::size_t c = 0; c < cols; ++c) {
        const std::int64_t off = (ndim == 2 ? static_cast<std::int64_t>(r) * a.stride(0) : 0) +
                                 static_cast<std::int64_t>(c) * a.stride(ndim - 1);
        const std::uint8_t* p = base + off * static_cast<std::int64_t>(bits / 8);
        double v = 0.0;
        if (code == nb::dlpack::dtype_code::Float && bits == 64) v = *reinterpret_cast<const double*>(p);
        else if (code == nb::dlpack::dtype_code::Float && bits == 32) v = *reinterpret_cast<const float*>(p);
        else if (code == nb::dlpack::dtype_code::Int && bits == 64) v = static_cast<double>(*reinterpret_cast<const std::int64_t*>(p));
        else if (code == nb::dlpack::dtype_code::Int && bits == 32) v = *reinterpret_cast<const std::int32_t*>(p);
        else fail(PyExc_TypeError, "unsupported dtype (use float64, float32, int64 or int32)");
        out[r * cols + c] = v;
      }
    return;
  }
  if (!nb::isinstance<nb::sequence>(obj) || nb::isinstance<nb::str>(obj)) fail(PyExc_TypeError, "not a sequence");
  nb::sequence seq = nb::borrow<nb::sequence>(obj);
  if (nb::len(seq) != (ndim == 2 ? rows : cols)) fail(PyExc_ValueError, "wrong length");
  for (std::size_t r = 0; r < rows; ++r) {
    nb::object row = ndim == 2 ? nb::object(seq[r]) : nb::object(seq);
    if (ndim == 2 && (!nb::isinstance<nb::sequence>(row) || nb::len(row) != cols))
      fail(PyExc_ValueError, "wrong shape");
    for (std::size_t c = 0; c < cols; ++c) {
      double v = 0.0;
      if (!nb::try_cast(row[c], v, true)) fail(PyExc_TypeError, "an element is not a number");
      out[r * cols + c] = v;
    }
  }
}

}  // namespace

Mat4 as_mat4(nb::handle obj, const char* fn, const char* arg) {
  Mat4 m;
  read_numbers(obj, 4, 4, m.m.data(), fn, arg);
  return m;
}

template <std::size_t N>
std::array<double, N> as_doubles(nb::handle obj, const char* fn, const char* arg) {
  std::array<double, N> v{};
  read_numbers(obj, 1, N, v.data(), fn, arg);
  return v;
}
template std::array<double, 3> as_doubles<3>(nb::handle, const char*, const char*);
template std::array<double, 4> as_doubles<4>(nb::handle, const char*, const char*);

nb::ndarray<nb::numpy, double> to_numpy(const Mat4& m) {
  auto a = new_array<double, 2>({4, 4});
  for (std::size_t i = 0; i < 16; ++i) a.data()[i] = m.m[i];
  return a;
}

}  // namespace gfxcore::py

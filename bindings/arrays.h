// Conversions at the Python edge: validate once, then hand C++ a view of the caller's
// memory (no copy), or wrap C++-owned memory in an array whose owner frees it.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <gfxcore/math.h>

#include <array>
#include <cstddef>
#include <memory>
#include <string>

namespace gfxcore::py {

namespace nb = nanobind;

// "float64 array of shape (5, 3)", "list", ... for error messages.
std::string describe(nb::handle obj);

// What an array argument must be. The checks run in this order, and the first that
// fails raises: not an array -> TypeError, wrong dtype -> TypeError, wrong ndim or
// column count -> ValueError, not C-contiguous -> ValueError, read-only when writable
// was asked -> ValueError. Messages name the function, the argument, what was
// expected and what was given.
struct ArraySpec {
  const char* fn;        // e.g. "project"
  const char* arg;       // e.g. "points"
  nb::dlpack::dtype dtype;
  const char* dtype_name;  // e.g. "float32"
  int ndim;
  long cols;             // required size of the last axis, or -1 for any
};

// Returns a zero-copy read-only view of `obj`.
nb::ndarray<nb::ro, nb::device::cpu> as_input(nb::handle obj, const ArraySpec& spec);
// Returns a zero-copy writable view of `obj`.
nb::ndarray<nb::device::cpu> as_output(nb::handle obj, const ArraySpec& spec);

// Float32 (rows, cols) input read in place.
inline ArraySpec float32_rows(const char* fn, const char* arg, long cols) {
  return {fn, arg, nb::dtype<float>(), "float32", 2, cols};
}

// A NumPy array of `shape` that owns a new C++ buffer; the buffer lives as long as
// the array or any view of it (a capsule frees it).
template <class T, std::size_t N>
nb::ndarray<nb::numpy, T> new_array(const std::array<std::size_t, N>& shape) {
  std::size_t count = 1;
  for (std::size_t s : shape) count *= s;
  std::unique_ptr<T[]> buffer(new T[count]);
  nb::capsule owner(buffer.get(), [](void* p) noexcept { delete[] static_cast<T*>(p); });
  T* data = buffer.release();
  return nb::ndarray<nb::numpy, T>(data, N, shape.data(), owner);
}

// A 4x4 matrix from any (4, 4) array-like of numbers (NumPy array of any float or int
// dtype and any strides, or nested sequences): 16 numbers are copied by value.
Mat4 as_mat4(nb::handle obj, const char* fn, const char* arg);
// N numbers from an array-like of shape (N,).
template <std::size_t N>
std::array<double, N> as_doubles(nb::handle obj, const char* fn, const char* arg);

nb::ndarray<nb::numpy, double> to_numpy(const Mat4& m);

}  // namespace gfxcore::py

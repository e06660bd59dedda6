// gfxcore._core._testing: hooks that let the tests observe what the bindings do.
#include "arrays.h"

#include <cstdint>

namespace gfxcore::py {

void bind_testing(nb::module_& m) {
  nb::module_ t = m.def_submodule("_testing", "Test hooks; not part of the API.");
  t.def(
      "input_address",
      [](nb::handle points) {
        auto a = as_input(points, float32_rows("input_address", "points", 3));
        return reinterpret_cast<std::uintptr_t>(a.data());
      },
      nb::arg("points"),
      nb::sig("def input_address(points: numpy.typing.NDArray[numpy.float32]) -> int"),
      "The address at which the C++ side reads an (N, 3) float32 input, validated "
      "exactly as project() validates its points. Equal to points.ctypes.data when no "
      "copy is made.");
}

}  // namespace gfxcore::py

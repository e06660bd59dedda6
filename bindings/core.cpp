// Build information and ISA selection.
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>

#include <gfxcore/build_info.h>
#include <gfxcore/cpu.h>
#include <gfxcore/threads.h>

#include <string>

namespace nb = nanobind;

namespace gfxcore::py {

void bind_core(nb::module_& m) {
  // A misspelt GFXCORE_ISA would silently run scalar kernels: refuse to import instead.
  if (const std::string why = isa_environment_problem(); !why.empty()) {
    PyErr_SetString(PyExc_ImportError, why.c_str());
    throw nb::python_error();
  }
  // The largest `threads` that Rasterizer, Scene, Renderer and render accept (0: every core).
  m.attr("MAX_THREADS") = kMaxThreads;
  m.def("supported_isa", [] { return std::string(isa_name(supported_isa())); },
        "The best instruction set this CPU, OS and build can run: 'avx512', 'avx2' or 'scalar'.");
  m.def("active_isa", [] { return std::string(isa_name(active_isa())); },
        "The instruction set the kernels use now: min(supported_isa(), the cap).");
  m.def(
      "set_max_isa", [](const std::string& name) { set_max_isa(parse_isa(name.c_str())); },
      nb::arg("isa"),
      "Caps the instruction set ('scalar', 'avx2' or 'avx512'; only the shading pass has an "
      "AVX-512 variant, every other kernel runs its AVX2 one there); every ISA gives bit-identical "
      "results. The environment variable GFXCORE_ISA sets the initial cap. Raises "
      "ValueError for an unknown name.");
  m.def(
      "build_info",
      [] {
        const BuildInfo& b = build_info();
        nb::dict d;
        d["version"] = b.version;
        d["compiler"] = b.compiler;
        d["build_type"] = b.build_type;
        d["avx2_kernels"] = b.avx2_kernels;
        d["avx512_kernels"] = b.avx512_kernels;
        d["embree"] = b.embree;
        d["tbb"] = b.tbb;
        d["glm"] = b.glm;
        d["openimageio"] = b.openimageio;
        d["tinygltf"] = b.tinygltf;
        return d;
      },
      nb::sig("def build_info() -> dict[str, str | bool]"),
      "What libgfxcore was built with: version, compiler, build type, whether the AVX2 "
      "and AVX-512 kernels are compiled in, and the versions of its dependencies.");
  m.def("embree_runtime_version", [] { return std::string(embree_runtime_version()); },
        "The version the loaded Embree library reports ('' when built without Embree). "
        "Creates and releases an Embree device.");
}

}  // namespace gfxcore::py

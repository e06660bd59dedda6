// gfxcore/cpu.h: instruction-set selection.
//
// Every SIMD kernel exists once per ISA variant. The library detects, once, what the
// CPU and the operating system support (CPUID plus XGETBV for the AVX register state)
// and runs the best variant that is neither above that nor above a cap the user may
// set (set_max_isa, or the environment variable GFXCORE_ISA=scalar|avx2|avx512 read at
// the first query). A kernel without a variant for the active ISA runs the best one it
// has below it (only the shading pass has an AVX-512 variant). Every variant produces
// bit-identical results (NaN for NaN: only a NaN's sign and payload may differ); the cap
// exists for testing and for measuring. Thread safety: the queries are safe from any
// thread; set_max_isa should not race with running kernels (a kernel reads the ISA
// once, at its start).
#pragma once

#include <gfxcore/export.h>

#include <string>

namespace gfxcore {

enum class Isa : int {
  scalar = 0,  // portable C++, any CPU
  avx2 = 1,    // x86-64 AVX2 + FMA, 8 float lanes
  avx512 = 2,  // x86-64 AVX-512 F, VL, DQ and BW, 16 float lanes
};

// The best ISA this CPU, OS and build can run.
GFXCORE_API Isa supported_isa() noexcept;
// The ISA that kernels use now: min(supported_isa(), cap).
GFXCORE_API Isa active_isa() noexcept;
// Caps the ISA. Asking for more than supported_isa() is not an error: the active ISA
// is the lesser of the two (query active_isa() to see what you got).
GFXCORE_API void set_max_isa(Isa cap) noexcept;
// "scalar", "avx2" or "avx512".
GFXCORE_API const char* isa_name(Isa isa) noexcept;
// Inverse of isa_name; throws std::invalid_argument naming the accepted values.
GFXCORE_API Isa parse_isa(const char* name);
// What is wrong with the environment variable GFXCORE_ISA ("" when it is unset, empty or
// a valid name). An unknown value caps the ISA at scalar, the safe reading, and the Python
// module refuses to import with this message: a misspelt cap must not pass unnoticed.
GFXCORE_API std::string isa_environment_problem();

}  // namespace gfxcore

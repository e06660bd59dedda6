// ISA detection and the process-wide ISA cap (see gfxcore/cpu.h).
#include <gfxcore/cpu.h>

#include "build_config.h"

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

#if GFXCORE_HAVE_AVX2
#include <cpuid.h>
#endif

namespace gfxcore {
namespace {

#if GFXCORE_HAVE_AVX2
// XGETBV without -mxsave: reads the extended control register that tells which
// register states the OS saves on a context switch.
unsigned long long read_xcr0() {
  unsigned eax = 0, edx = 0;
  __asm__ volatile("xgetbv" : "=a"(eax), "=d"(edx) : "c"(0));
  return (static_cast<unsigned long long>(edx) << 32) | eax;
}

bool cpu_has_avx2_fma() {
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (!__get_cpuid(1, &eax, &ebx, &ecx, &edx)) return false;
  const bool fma = (ecx & bit_FMA) != 0;
  const bool osxsave = (ecx & bit_OSXSAVE) != 0;
  const bool avx = (ecx & bit_AVX) != 0;
  if (!(fma && osxsave && avx)) return false;
  if ((read_xcr0() & 0x6) != 0x6) return false;  // XMM and YMM state enabled by the OS
  if (!__get_cpuid_count(7, 0, &eax, &ebx, &ecx, &edx)) return false;
  return (ebx & bit_AVX2) != 0;
}

// On top of AVX2: AVX-512 F, DQ, BW and VL, and the OS saving the opmask and all 32
// zmm registers (XCR0 bits 5 to 7).
bool cpu_has_avx512() {
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (!__get_cpuid_count(7, 0, &eax, &ebx, &ecx, &edx)) return false;
  const unsigned need = bit_AVX512F | bit_AVX512DQ | bit_AVX512BW | bit_AVX512VL;
  if ((ebx & need) != need) return false;
  return (read_xcr0() & 0xe6) == 0xe6;
}
#endif

Isa detect() noexcept {
#if GFXCORE_HAVE_AVX2
  if (cpu_has_avx2_fma()) {
#if GFXCORE_HAVE_AVX512
    if (cpu_has_avx512()) return Isa::avx512;
#endif
    return Isa::avx2;
  }
#endif
  return Isa::scalar;
}

Isa initial_cap() noexcept {
  const char* env = std::getenv("GFXCORE_ISA");
  if (env == nullptr || *env == '\0') return Isa::avx512;
  try {
    return parse_isa(env);
  } catch (const std::invalid_argument&) {
    // Kernels must run on any CPU whatever the value; isa_environment_problem reports it.
    return Isa::scalar;
  }
}

std::atomic<int>& cap_storage() noexcept {
  static std::atomic<int> cap{static_cast<int>(initial_cap())};
  return cap;
}

}  // namespace

std::string isa_environment_problem() {
  const char* env = std::getenv("GFXCORE_ISA");
  if (env == nullptr || *env == '\0') return "";
  try {
    parse_isa(env);
  } catch (const std::invalid_argument& e) {
    return std::string("the environment variable GFXCORE_ISA: ") + e.what();
  }
  return "";
}

Isa supported_isa() noexcept {
  static const Isa supported = detect();
  return supported;
}

Isa active_isa() noexcept {
  const int cap = cap_storage().load(std::memory_order_relaxed);
  const int best = static_cast<int>(supported_isa());
  return static_cast<Isa>(cap < best ? cap : best);
}

void set_max_isa(Isa cap) noexcept {
  cap_storage().store(static_cast<int>(cap), std::memory_order_relaxed);
}

const char* isa_name(Isa isa) noexcept {
  switch (isa) {
    case Isa::scalar: return "scalar";
    case Isa::avx2: return "avx2";
    case Isa::avx512: return "avx512";
  }
  return "unknown";
}

Isa parse_isa(const char* name) {
  if (name != nullptr) {
    if (std::strcmp(name, "scalar") == 0) return Isa::scalar;
    if (std::strcmp(name, "avx2") == 0) return Isa::avx2;
    if (std::strcmp(name, "avx512") == 0) return Isa::avx512;
  }
  throw std::invalid_argument(std::string("unknown ISA '") + (name ? name : "(null)") +
                              "': expected 'scalar', 'avx2' or 'avx512'");
}

}  // namespace gfxcore

# Instruction-set variants. A kernel is written once against the lane types in
# cpp/src/simd and compiled once per ISA from a file named <kernel>_<isa>.cpp.
# Only *_avx2.cpp files get -mavx2 -mfma; the rest of the library is baseline x86-64,
# so the library loads and runs (scalar) on any x86-64 CPU. Each variant file is
# compiled with GFXCORE_ISA=<isa>, which puts everything it defines, including the
# inline lane types, into namespace gfxcore::<isa>: no AVX2 code can be merged into
# an inline function that baseline code calls.

if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(GFXCORE_HAVE_AVX2 ON)
else()
  set(GFXCORE_HAVE_AVX2 OFF)
endif()
message(STATUS "gfxcore: AVX2 kernels ${GFXCORE_HAVE_AVX2}")

# gfxcore_add_isa_kernels(<target> <kernel-path-without-suffix>...)
# adds <kernel>_scalar.cpp, and <kernel>_avx2.cpp where the target CPU family has AVX2.
function(gfxcore_add_isa_kernels target)
  foreach(kernel IN LISTS ARGN)
    set(scalar_src ${kernel}_scalar.cpp)
    target_sources(${target} PRIVATE ${scalar_src})
    set_source_files_properties(${scalar_src} PROPERTIES COMPILE_DEFINITIONS "GFXCORE_ISA=scalar")
    if(GFXCORE_HAVE_AVX2)
      set(avx2_src ${kernel}_avx2.cpp)
      target_sources(${target} PRIVATE ${avx2_src})
      set_source_files_properties(${avx2_src} PROPERTIES
        COMPILE_DEFINITIONS "GFXCORE_ISA=avx2"
        COMPILE_OPTIONS "-mavx2;-mfma")
    endif()
  endforeach()
endfunction()

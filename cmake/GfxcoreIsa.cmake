# Instruction-set variants. A kernel is written once against the lane types in
# cpp/src/simd and compiled once per ISA from a file named <kernel>_<isa>.cpp.
# Only *_avx2.cpp files get -mavx2 -mfma, and *_avx512.cpp files the AVX-512 flags; the
# rest of the library is baseline x86-64, so the library loads and runs (scalar) on any
# x86-64 CPU. Each variant file is compiled with GFXCORE_ISA=<isa>, which puts
# everything it defines, including the inline lane types, into namespace gfxcore::<isa>:
# no AVX code can be merged into an inline function that baseline code calls.

if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(GFXCORE_HAVE_AVX2 ON)
else()
  set(GFXCORE_HAVE_AVX2 OFF)
endif()
message(STATUS "gfxcore: AVX2 kernels ${GFXCORE_HAVE_AVX2}")

# AVX-512 (F, VL, DQ, BW) variants, for the kernels that have a <kernel>_avx512.cpp;
# every other kernel runs its AVX2 variant on an AVX-512 CPU.
set(GFXCORE_AVX512_FLAGS -mavx2 -mfma -mavx512f -mavx512vl -mavx512dq -mavx512bw)
set(GFXCORE_HAVE_AVX512 OFF)
if(GFXCORE_HAVE_AVX2)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag("-mavx512f -mavx512vl -mavx512dq -mavx512bw" GFXCORE_COMPILER_HAS_AVX512)
  if(GFXCORE_COMPILER_HAS_AVX512)
    set(GFXCORE_HAVE_AVX512 ON)
  endif()
  # GCC 12's AVX-512 headers initialize their "undefined" registers from themselves,
  # which -Wuninitialized reports at every inlined use (GCC bug 105593, fixed in 13).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    list(APPEND GFXCORE_AVX512_FLAGS -Wno-uninitialized -Wno-maybe-uninitialized)
  endif()
endif()
message(STATUS "gfxcore: AVX-512 kernels ${GFXCORE_HAVE_AVX512}")

# gfxcore_add_isa_kernels(<target> <kernel-path-without-suffix>...)
# adds <kernel>_scalar.cpp, <kernel>_avx2.cpp where the target CPU family has AVX2, and
# <kernel>_avx512.cpp where that file exists and the compiler has AVX-512.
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
    set(avx512_src ${CMAKE_CURRENT_SOURCE_DIR}/${kernel}_avx512.cpp)
    if(GFXCORE_HAVE_AVX512 AND EXISTS ${avx512_src})
      target_sources(${target} PRIVATE ${avx512_src})
      set_source_files_properties(${avx512_src} PROPERTIES
        COMPILE_DEFINITIONS "GFXCORE_ISA=avx512;GFXCORE_ISA_AVX512=1"
        COMPILE_OPTIONS "${GFXCORE_AVX512_FLAGS}")
    endif()
  endforeach()
endfunction()

# Fuzz targets (issue 22). Each target's LLVMFuzzerTestOneInput is linked two ways:
# - GFXCORE_BUILD_FUZZERS: with libFuzzer (clang, the libraries built with
#   GFXCORE_SANITIZE=fuzzer-no-link,address,undefined; scripts/fuzz.sh does all of it);
# - GFXCORE_BUILD_TESTS: with replay_main.cpp (any compiler), one ctest entry per target
#   that runs the seed corpus and every kept crash reproducer of regressions/<target>/.
set(GFXCORE_FUZZ_TARGETS gltf image)

if(GFXCORE_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GFXCORE_BUILD_FUZZERS needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  if(NOT GFXCORE_SANITIZE MATCHES "fuzzer-no-link")
    message(FATAL_ERROR "GFXCORE_BUILD_FUZZERS needs GFXCORE_SANITIZE to hold fuzzer-no-link "
                        "(e.g. fuzzer-no-link,address,undefined), got '${GFXCORE_SANITIZE}'")
  endif()
endif()

foreach(t IN LISTS GFXCORE_FUZZ_TARGETS)
  if(GFXCORE_BUILD_FUZZERS)
    add_executable(fuzz_${t} fuzz_${t}.cpp)
    target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(fuzz_${t} PRIVATE gfxcore::io)
  endif()
  if(GFXCORE_BUILD_TESTS)
    add_executable(replay_${t} fuzz_${t}.cpp replay_main.cpp)
    target_link_libraries(replay_${t} PRIVATE gfxcore::io)
    add_test(NAME fuzz_regressions_${t}
             COMMAND replay_${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
  endif()
endforeach()

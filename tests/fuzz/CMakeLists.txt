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
  # The glTF target links a copy of gfxcore_io's own sources against tinygltf compiled from
  # its header (tinygltf_impl.cpp), so the parser is instrumented too.
  option(GFXCORE_FUZZ_TINYGLTF_SOURCE "Fuzz tinygltf compiled with the fuzz flags (needs nlohmann-json3-dev)" ON)
  set(gfxcore_fuzz_io gfxcore::io)
  if(GFXCORE_FUZZ_TINYGLTF_SOURCE)
    find_package(nlohmann_json 3 REQUIRED)
    add_library(gfxcore_fuzz_tinygltf STATIC tinygltf_impl.cpp)
    target_compile_definitions(gfxcore_fuzz_tinygltf PUBLIC TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE)
    target_link_libraries(gfxcore_fuzz_tinygltf PUBLIC nlohmann_json::nlohmann_json)
    target_compile_options(gfxcore_fuzz_tinygltf PRIVATE -w)  # third-party code: its warnings are not ours
    get_target_property(io_sources gfxcore_io SOURCES)
    get_target_property(io_dir gfxcore_io SOURCE_DIR)
    list(TRANSFORM io_sources PREPEND ${io_dir}/)
    add_library(gfxcore_fuzz_io STATIC ${io_sources})
    target_link_libraries(gfxcore_fuzz_io PUBLIC gfxcore PRIVATE PkgConfig::OIIO gfxcore_fuzz_tinygltf)
    set(gfxcore_fuzz_io gfxcore_fuzz_io)
  endif()
endif()

foreach(t IN LISTS GFXCORE_FUZZ_TARGETS)
  if(GFXCORE_BUILD_FUZZERS)
    add_executable(fuzz_${t} fuzz_${t}.cpp)
    target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(fuzz_${t} PRIVATE ${gfxcore_fuzz_io})
  endif()
  if(GFXCORE_BUILD_TESTS)
    add_executable(replay_${t} fuzz_${t}.cpp replay_main.cpp)
    target_link_libraries(replay_${t} PRIVATE gfxcore::io)
    # regressions/<target>/ exists once the target has a kept reproducer (re-run cmake then).
    set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
      list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
    endif()
    add_test(NAME fuzz_regressions_${t} COMMAND replay_${t} ${inputs})
  endif()
endforeach()

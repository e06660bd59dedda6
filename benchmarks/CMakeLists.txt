# Google Benchmark suites, one per module. Run with --benchmark_format=json for
# dashboards; benchmarks/RESULTS.md records figures with their command and machine.
add_executable(bench_transform bench_transform.cpp)
target_link_libraries(bench_transform PRIVATE gfxcore::gfxcore benchmark::benchmark)
add_executable(bench_raster bench_raster.cpp)
target_include_directories(bench_raster PRIVATE ${PROJECT_SOURCE_DIR}/tests/cpp)  # icosphere.h
target_link_libraries(bench_raster PRIVATE gfxcore::gfxcore benchmark::benchmark)
# One steady-state draw per run, for callgrind (RESULTS.md: instructions per triangle).
add_executable(profile_raster profile_raster.cpp)
target_include_directories(profile_raster PRIVATE ${PROJECT_SOURCE_DIR}/tests/cpp)  # icosphere.h
target_link_libraries(profile_raster PRIVATE gfxcore::gfxcore)
# Draws on request, for ab_draws.py's paired A/B runs of two builds of the library.
add_executable(ab_draws ab_draws.cpp)
target_include_directories(ab_draws PRIVATE ${PROJECT_SOURCE_DIR}/tests/cpp)  # icosphere.h
target_link_libraries(ab_draws PRIVATE gfxcore::gfxcore)

add_executable(bench_shading bench_shading.cpp)
target_link_libraries(bench_shading PRIVATE gfxcore::gfxcore benchmark::benchmark TBB::tbb)

add_executable(bench_bvh bench_bvh.cpp)
target_include_directories(bench_bvh PRIVATE ${PROJECT_SOURCE_DIR}/tests/cpp)  # icosphere.h
target_link_libraries(bench_bvh PRIVATE gfxcore::gfxcore benchmark::benchmark)

if(GFXCORE_BUILD_TESTS)
  # The suite runs and its JSON carries the counters dashboards read.
  add_test(NAME bench_transform_json
    COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:bench_transform>
      -DOUT=${CMAKE_CURRENT_BINARY_DIR}/bench_transform.json
      -P ${CMAKE_CURRENT_SOURCE_DIR}/check_json.cmake)
  # The ray tracing suite on its small workloads (GFXCORE_BENCH_SMALL), for speed.
  add_test(NAME bench_bvh_json
    COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:bench_bvh>
      -DOUT=${CMAKE_CURRENT_BINARY_DIR}/bench_bvh.json
      -P ${CMAKE_CURRENT_SOURCE_DIR}/check_json.cmake)
  set_tests_properties(bench_bvh_json PROPERTIES ENVIRONMENT GFXCORE_BENCH_SMALL=1)
endif()

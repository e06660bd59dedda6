# One test executable per module, each one ctest entry (few processes: cheap to start).
function(gfxcore_add_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE gfxcore::gfxcore GTest::gtest_main)
  add_test(NAME ${name} COMMAND ${name})
endfunction()

gfxcore_add_test(test_math)
gfxcore_add_test(test_cpu)
gfxcore_add_test(test_raster)
gfxcore_add_test(test_raster_api)
gfxcore_add_test(test_shading)
gfxcore_add_test(test_bvh)
gfxcore_add_test(test_bvh_build)
gfxcore_add_test(test_scene_packets)
gfxcore_add_test(test_render)
gfxcore_add_test(test_scene_desc)
gfxcore_add_test(test_threads)
gfxcore_add_test(test_gltf)
target_link_libraries(test_gltf PRIVATE gfxcore::io)
target_compile_definitions(test_gltf PRIVATE GFXCORE_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data")

# The C++ package as a user meets it: install this tree into a staging prefix, then
# configure, build and run tests/consumer (and the README's C++ example) against it
# with find_package(gfxcore).
add_test(NAME consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}/tests/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
    -DGENERATOR=${CMAKE_GENERATOR}
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    -DSANITIZE=${GFXCORE_SANITIZE}
    -DREADME=${PROJECT_SOURCE_DIR}/README.md
    -P ${PROJECT_SOURCE_DIR}/tests/consumer/run_consumer.cmake)

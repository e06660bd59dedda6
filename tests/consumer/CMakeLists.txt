# A C++ application that uses an installed gfxcore, as any user's would.
cmake_minimum_required(VERSION 3.18)
project(gfxcore_consumer LANGUAGES CXX)

find_package(gfxcore 0.1 REQUIRED)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE gfxcore::gfxcore gfxcore::io)

# The README's C++ section as written there: its CMake block and its program, built as
# one more directory of this project so that the README cannot drift from the API.
if(NOT DEFINED GFXCORE_README)
  message(FATAL_ERROR "tests/consumer: GFXCORE_README (the path of README.md) is not set")
endif()
file(READ ${GFXCORE_README} readme)
string(REGEX MATCH "```cmake\n([^`]*)```" unused "${readme}")
set(readme_cmake "${CMAKE_MATCH_1}")
string(REGEX MATCH "```cpp\n([^`]*)```" unused "${readme}")
set(readme_cpp "${CMAKE_MATCH_1}")
if(readme_cmake STREQUAL "" OR readme_cpp STREQUAL "")
  message(FATAL_ERROR "tests/consumer: no ```cmake and ```cpp block in ${GFXCORE_README}")
endif()
file(WRITE ${CMAKE_BINARY_DIR}/readme/CMakeLists.txt "${readme_cmake}")
file(WRITE ${CMAKE_BINARY_DIR}/readme/main.cpp "${readme_cpp}")
add_subdirectory(${CMAKE_BINARY_DIR}/readme ${CMAKE_BINARY_DIR}/readme-build)

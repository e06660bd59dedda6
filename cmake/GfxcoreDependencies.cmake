# Every external dependency is found here, through the package's own CMake config
# (or pkg-config where the config is broken). No hand-written paths.

find_package(Threads REQUIRED)
find_package(TBB REQUIRED)                 # TBB::tbb, the one thread pool
find_package(glm REQUIRED)                 # glm::glm, header-only, used inside cpp/src only

# Embree: Debian 12 ships 3.13, Debian 13 ships 4.x. This is the only place where
# the build tells them apart; the C++ side sees GFXCORE_EMBREE_MAJOR, read only by
# cpp/src/embree/.
set(GFXCORE_EMBREE_MAJOR 0)
set(GFXCORE_EMBREE_VERSION "")
if(GFXCORE_WITH_EMBREE)
  find_package(embree 4 QUIET)
  if(NOT embree_FOUND)
    find_package(embree 3 REQUIRED)
  endif()
  set(GFXCORE_EMBREE_VERSION ${embree_VERSION})
  string(REGEX MATCH "^[0-9]+" GFXCORE_EMBREE_MAJOR "${embree_VERSION}")
  message(STATUS "gfxcore: Embree ${embree_VERSION}")
endif()

# Image I/O and glTF (used by the io module). OpenImageIO's CMake config is broken on
# Debian 12 (it demands openimageio-tools and OpenCV headers), so use its pkg-config file.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(TinyGLTF REQUIRED)            # TinyGLTF::TinyGLTF, a compiled library

if(GFXCORE_BUILD_TESTS)
  find_package(GTest REQUIRED)             # GTest::gtest_main
endif()
if(GFXCORE_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)         # benchmark::benchmark
endif()

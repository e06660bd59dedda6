include(GenerateExportHeader)

add_library(gfxcore SHARED
  src/core/cpu.cpp
  src/core/build_info.cpp
  src/core/thread_pool.cpp
  src/core/threads.cpp
  src/math/transform.cpp
  src/math/project.cpp
  src/raster/clip.cpp
  src/raster/rasterizer.cpp
  src/raster/setup.cpp
  src/shading/brdf.cpp
  src/shading/shade.cpp
  src/shading/encode.cpp
  src/shading/material.cpp
  src/texture/texture.cpp
  src/bvh/bvh.cpp
  src/bvh/build_binned.cpp
  src/bvh/build_sweep.cpp
  src/bvh/intersect.cpp
  src/bvh/wide_bvh.cpp
  src/scene/scene.cpp
  src/scene/native_backend.cpp
  src/scene_desc/render_scene.cpp
  src/render/renderer.cpp)
add_library(gfxcore::gfxcore ALIAS gfxcore)
gfxcore_add_isa_kernels(gfxcore src/math/project src/raster/setup src/raster/tile src/raster/vertex src/shading/brdf src/shading/shade
  src/scene/trace)
gfxcore_add_isa_kernels(gfxcore src/raster/resolve)
if(GFXCORE_WITH_EMBREE)
  target_sources(gfxcore PRIVATE src/embree/embree_device.cpp src/embree/embree_backend.cpp)
  target_link_libraries(gfxcore PRIVATE embree)
endif()

# std::sort over the builder's 32-byte aligned references makes GCC print a note about an
# ABI change of GCC 4.6 for such arguments; the type never crosses a library boundary.
set_source_files_properties(src/bvh/build_binned.cpp PROPERTIES COMPILE_OPTIONS -Wno-psabi)

generate_export_header(gfxcore BASE_NAME GFXCORE EXPORT_MACRO_NAME GFXCORE_API
  EXPORT_FILE_NAME ${CMAKE_CURRENT_BINARY_DIR}/include/gfxcore/export.h)
configure_file(include/gfxcore/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/gfxcore/version.h @ONLY)
configure_file(src/core/build_config.h.in ${CMAKE_CURRENT_BINARY_DIR}/private/build_config.h @ONLY)

target_include_directories(gfxcore
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  PRIVATE
    ${CMAKE_CURRENT_SOURCE_DIR}/src
    ${CMAKE_CURRENT_BINARY_DIR}/private)
target_compile_features(gfxcore PUBLIC cxx_std_17)
target_compile_options(gfxcore PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  # Calls between the library's own exported functions may be inlined (no interposition).
  -fno-semantic-interposition)
target_link_libraries(gfxcore PRIVATE TBB::tbb glm::glm Threads::Threads)

if(SKBUILD)
  # Wheels hold no symlinks: one file, found by the extension through $ORIGIN.
  set_target_properties(gfxcore PROPERTIES INSTALL_RPATH "$ORIGIN")
else()
  set_target_properties(gfxcore PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
endif()

# Image and glTF files: a library of its own, so that only programs that read or write images load
# OpenImageIO (which maps a few hundred shared libraries at start-up).
add_library(gfxcore_io SHARED src/io/image.cpp src/io/gltf.cpp src/io/gltf_accessor.cpp src/io/gltf_container.cpp src/io/gltf_files.cpp src/io/file_access.cpp)
add_library(gfxcore::io ALIAS gfxcore_io)
set_target_properties(gfxcore_io PROPERTIES EXPORT_NAME io)
target_link_libraries(gfxcore_io PUBLIC gfxcore PRIVATE PkgConfig::OIIO TinyGLTF::TinyGLTF)
target_compile_options(gfxcore_io PRIVATE -Wall -Wextra)
if(SKBUILD)
  set_target_properties(gfxcore_io PROPERTIES INSTALL_RPATH "$ORIGIN")
else()
  set_target_properties(gfxcore_io PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
endif()

find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
if(NOT SKBUILD AND NOT nanobind_DIR)
  # Plain CMake builds: ask the Python that will import the module where nanobind is.
  execute_process(COMMAND ${Python_EXECUTABLE} -m nanobind --cmake_dir
    OUTPUT_VARIABLE nanobind_DIR OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
endif()
find_package(nanobind CONFIG REQUIRED)

nanobind_add_module(_core NB_STATIC
  module.cpp
  arrays.cpp
  core.cpp
  math.cpp
  raster.cpp
  scene.cpp
  shading.cpp
  texture.cpp
  testing.cpp)
target_link_libraries(_core PRIVATE gfxcore)
target_compile_options(_core PRIVATE -Wall -Wextra)

# Type stubs, generated from the built module on every build, installed beside it.
nanobind_add_stub(gfxcore_stub
  MODULE _core
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/_core.pyi
  PYTHON_PATH $<TARGET_FILE_DIR:_core>
  DEPENDS _core)

if(SKBUILD)
  set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN")
  install(TARGETS _core LIBRARY DESTINATION gfxcore)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/_core.pyi DESTINATION gfxcore)
endif()

# gfxcore._io: image files (OpenImageIO), a module of its own so that `import gfxcore`
# does not load OpenImageIO; gfxcore.read_image / write_image import it on first use.
nanobind_add_module(_io NB_STATIC io.cpp arrays.cpp)
target_link_libraries(_io PRIVATE gfxcore_io)
target_compile_options(_io PRIVATE -Wall -Wextra)
nanobind_add_stub(gfxcore_io_stub
  MODULE _io
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/_io.pyi
  PYTHON_PATH $<TARGET_FILE_DIR:_io>
  DEPENDS _io)
if(SKBUILD)
  set_target_properties(_io PROPERTIES INSTALL_RPATH "$ORIGIN")
  install(TARGETS _io LIBRARY DESTINATION gfxcore)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/_io.pyi DESTINATION gfxcore)
endif()

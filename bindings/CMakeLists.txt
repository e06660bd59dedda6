find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
if(NOT SKBUILD AND NOT nanobind_DIR)
  # Plain CMake builds: ask the Python that will import the module where nanobind is.
  execute_process(COMMAND ${Python_EXECUTABLE} -m nanobind --cmake_dir
    OUTPUT_VARIABLE nanobind_DIR OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
endif()
find_package(nanobind CONFIG REQUIRED)

# gfxcore_add_python_module(<name> LINK <library> SOURCES <file>...): the extension
# gfxcore.<name>, its type stubs (generated from the built module on every build) and,
# in a wheel, both installed in the package beside libgfxcore (found through $ORIGIN).
function(gfxcore_add_python_module name)
  cmake_parse_arguments(ARG "" "LINK" "SOURCES" ${ARGN})
  nanobind_add_module(${name} NB_STATIC ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LINK})
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  nanobind_add_stub(${name}_stub
    MODULE ${name}
    OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/${name}.pyi
    PYTHON_PATH $<TARGET_FILE_DIR:${name}>
    DEPENDS ${name})
  if(SKBUILD)
    set_target_properties(${name} PROPERTIES INSTALL_RPATH "$ORIGIN")
    install(TARGETS ${name} LIBRARY DESTINATION gfxcore)
    install(FILES ${CMAKE_CURRENT_BINARY_DIR}/${name}.pyi DESTINATION gfxcore)
  endif()
endfunction()

gfxcore_add_python_module(_core LINK gfxcore SOURCES
  module.cpp arrays.cpp core.cpp interrupt.cpp math.cpp raster.cpp render.cpp render_scene.cpp scene.cpp shading.cpp texture.cpp testing.cpp)

# gfxcore._files: image files (OpenImageIO) and glTF (tinygltf), a module of its own so that
# `import gfxcore` does not load OpenImageIO; gfxcore.read_image, write_image and load_gltf
# import it on first use.
gfxcore_add_python_module(_files LINK gfxcore_io SOURCES io.cpp arrays.cpp)

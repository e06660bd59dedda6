# Installation and the exported CMake package, so that a C++ application can say
#   find_package(gfxcore REQUIRED)  target_link_libraries(app PRIVATE gfxcore::gfxcore)
#
# Two layouts:
# - a plain CMake install (cmake --install): the usual GNU layout under the prefix;
# - a wheel (scikit-build-core): everything inside the Python package folder, so a pip
#   install also serves C++ users (gfxcore.cmake_dir() tells where the config is).
include(CMakePackageConfigHelpers)

if(SKBUILD)
  set(GFXCORE_INSTALL_LIBDIR gfxcore)
  set(GFXCORE_INSTALL_INCLUDEDIR gfxcore/include)
  set(GFXCORE_INSTALL_CMAKEDIR gfxcore/cmake/gfxcore)
else()
  set(GFXCORE_INSTALL_LIBDIR ${CMAKE_INSTALL_LIBDIR})
  set(GFXCORE_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR})
  set(GFXCORE_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/gfxcore)
endif()

install(TARGETS gfxcore gfxcore_io EXPORT gfxcoreTargets
  LIBRARY DESTINATION ${GFXCORE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${GFXCORE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${GFXCORE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${GFXCORE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/cpp/include/gfxcore ${PROJECT_BINARY_DIR}/cpp/include/gfxcore
  DESTINATION ${GFXCORE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
install(EXPORT gfxcoreTargets NAMESPACE gfxcore:: DESTINATION ${GFXCORE_INSTALL_CMAKEDIR})

configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/gfxcoreConfig.cmake.in
  ${PROJECT_BINARY_DIR}/gfxcoreConfig.cmake INSTALL_DESTINATION ${GFXCORE_INSTALL_CMAKEDIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/gfxcoreConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/gfxcoreConfig.cmake ${PROJECT_BINARY_DIR}/gfxcoreConfigVersion.cmake
  DESTINATION ${GFXCORE_INSTALL_CMAKEDIR})

# ctest driver (cmake -P): install the build tree at BUILD_DIR into a staging prefix,
# configure and build the consumer against it with find_package(gfxcore), found the
# way a user finds it (CMAKE_PREFIX_PATH=<prefix>; both install layouts), and run it and
# the README's C++ example.
foreach(var BUILD_DIR SOURCE_DIR WORK_DIR GENERATOR CXX_COMPILER README)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run_consumer.cmake: ${var} is not set")
  endif()
endforeach()

set(prefix ${WORK_DIR}/prefix)
file(REMOVE_RECURSE ${WORK_DIR})

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}")
  endif()
endfunction()

run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
set(flags "")
if(SANITIZE)
  set(flags "-fsanitize=${SANITIZE}")
endif()
run(${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}/build -G ${GENERATOR}
    -DCMAKE_CXX_COMPILER=${CXX_COMPILER} -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_PREFIX_PATH=${prefix} -DGFXCORE_README=${README}
    "-DCMAKE_CXX_FLAGS=${flags}" "-DCMAKE_EXE_LINKER_FLAGS=${flags}")
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run(${WORK_DIR}/build/consumer ${WORK_DIR})
# What the README says its example prints, worked by hand: v0 + u (v1 - v0) + v (v2 - v0)
# = (2u, 2v, -3 - u - v) equals the ray's (0.5, 0.5, -t) for u = v = 0.25, t = 3.5.
execute_process(COMMAND ${WORK_DIR}/build/readme-build/app RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0 OR NOT out STREQUAL "t 3.5, u 0.25, v 0.25\n")
  message(FATAL_ERROR "the README's C++ example exited with ${rc} and printed '${out}', "
                      "not 't 3.5, u 0.25, v 0.25'")
endif()

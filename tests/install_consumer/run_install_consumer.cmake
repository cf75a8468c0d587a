# ctest test `install_consumer`: install the build into a fresh prefix, then configure,
# build and run tests/install_consumer against that prefix only, and check its output.
#
#   cmake -DBUILD_DIR=... -DWORK_DIR=... -DCONSUMER_DIR=... -DCONFIG=... -DGENERATOR=...
#         [-DLINK_FLAGS=...] -P run_install_consumer.cmake
foreach(var BUILD_DIR WORK_DIR CONSUMER_DIR GENERATOR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run_install_consumer.cmake: -D${var}=... is required")
  endif()
endforeach()
if(NOT CONFIG)
  set(CONFIG RelWithDebInfo)
endif()

set(prefix ${WORK_DIR}/prefix)
set(consumer_build ${WORK_DIR}/build)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

function(run step)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "install_consumer: ${step} failed (${rc}):\n${out}\n${err}")
  endif()
  set(step_output "${out}" PARENT_SCOPE)
endfunction()

run("install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix} --config ${CONFIG})
if(NOT EXISTS ${prefix}/include/dexphase/control/core/cdf.hpp OR NOT EXISTS ${prefix}/include/dexphase/record/run_outputs.hpp)
  message(FATAL_ERROR "install_consumer: headers not installed under ${prefix}/include")
endif()
file(GLOB config_file ${prefix}/lib*/cmake/dexphase/dexphaseConfig.cmake)
if(NOT config_file)
  message(FATAL_ERROR "install_consumer: no lib*/cmake/dexphase/dexphaseConfig.cmake under ${prefix}")
endif()

# only the fresh prefix (and the system) may provide dexphase
run("configure" ${CMAKE_COMMAND} -S ${CONSUMER_DIR} -B ${consumer_build} -G ${GENERATOR}
    -DCMAKE_BUILD_TYPE=${CONFIG} -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
    "-DCMAKE_EXE_LINKER_FLAGS=${LINK_FLAGS}")
run("build" ${CMAKE_COMMAND} --build ${consumer_build} --config ${CONFIG})
find_program(consumer consumer PATHS ${consumer_build} ${consumer_build}/${CONFIG} NO_DEFAULT_PATH)
if(NOT consumer)
  message(FATAL_ERROR "install_consumer: the consumer program was not built in ${consumer_build}")
endif()
run("run" ${consumer})

set(expected "ramp(0.05 -> 0.3)(0.175) = 0.500\nhand one_finger: 1 dof, finger finger\n")
if(NOT step_output STREQUAL expected)
  message(FATAL_ERROR "install_consumer: the consumer printed\n${step_output}\nexpected\n${expected}")
endif()
message(STATUS "install_consumer: ${step_output}")

# The tests mirror the source tree: tests/control/core/ holds the tests of
# control/src/core/, tests/sim/ those of sim/, and so on (docs/architecture.md). Shared
# helpers are in tests/support/ (included as "support/..."), data files in tests/data/.
find_package(GTest REQUIRED)
include(GoogleTest)
# Debian's interpreter: the Python packages the tests use (h5py, numpy) are Debian's
# (scripts/debian-packages.txt), installed for it and not for another Python on the PATH
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the tests run with")
endif()
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter)
set(DEXPHASE_TESTS_DIR ${CMAKE_CURRENT_SOURCE_DIR})

# dexphase_add_test(<name> SOURCES <files...> [LIBS <targets...>] [TIMEOUT <s>] [LABEL <label>])
# One GoogleTest binary, its cases registered with ctest one by one (LABEL on each: ctest -L).
function(dexphase_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT;LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    DEXPHASE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DEXPHASE_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes"
    DEXPHASE_SHARED_DIR="${DEXPHASE_SHARED_DIR}")
  # tests include their helpers as "support/...": the tests' root
  target_include_directories(${name} PRIVATE ${DEXPHASE_TESTS_DIR})
  dexphase_target_options(${name})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  set(_properties TIMEOUT ${ARG_TIMEOUT})
  if(ARG_LABEL)
    list(APPEND _properties LABELS ${ARG_LABEL})
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${_properties})
endfunction()

add_subdirectory(control)
add_subdirectory(record)
add_subdirectory(sim)
add_subdirectory(hil)
# the CAN bridge: codec tests on the host, integration tests inside user-mode Linux
if(TARGET dexphase::bridge_can)
  add_subdirectory(bridge/can)
endif()
# the DDS bridge and HIL sessions between real processes
if(TARGET dexphase::bridge_dds)
  add_subdirectory(bridge/dds)
endif()
add_subdirectory(apps)
add_subdirectory(bench)

# the whole tree. The dependency rule: control/ never includes Bullet, DDS or CAN headers, and so on
add_test(NAME layering_test
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/layering_test.py ${PROJECT_SOURCE_DIR})
add_test(NAME layering_test.self_test
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/layering_test.py --self-test)

# `cmake --install` into a fresh prefix, then build and run tests/install_consumer against it
get_property(_multi_config GLOBAL PROPERTY GENERATOR_IS_MULTI_CONFIG)
if(_multi_config)
  set(_consumer_config $<CONFIG>)
else()
  set(_consumer_config ${CMAKE_BUILD_TYPE})
endif()
# a sanitized static library needs the sanitizer runtime in the consumer's link too
set(_consumer_link_flags "")
if(DEXPHASE_SANITIZE)
  set(_consumer_link_flags "-fsanitize=address,undefined")
endif()
add_test(NAME install_consumer
         COMMAND ${CMAKE_COMMAND}
                 -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer
                 -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/install_consumer
                 -DCONFIG=${_consumer_config}
                 -DGENERATOR=${CMAKE_GENERATOR}
                 -DLINK_FLAGS=${_consumer_link_flags}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer/run_install_consumer.cmake)
set_tests_properties(install_consumer PROPERTIES TIMEOUT 600)

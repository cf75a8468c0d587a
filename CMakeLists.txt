cmake_minimum_required(VERSION 3.22)
project(dexphase VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Event-driven dextrous manipulation: phases, events, confidences")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# programs land in build/bin, libraries in build/lib
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

option(DEXPHASE_BUILD_TESTS "Build the test suite" ON)
option(DEXPHASE_BUILD_BENCH "Build the benchmarks" ON)
option(DEXPHASE_WERROR "Treat warnings as errors on dexphase's own targets" ON)
option(DEXPHASE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DEXPHASE_TSAN "Build with ThreadSanitizer (not with DEXPHASE_SANITIZE)" OFF)
# Third-party test data beside the project (public robot-hand models in hands/): tests and
# benchmarks read it from here and never copy it. Tests that need it skip, saying why,
# when the folder is absent.
set(DEXPHASE_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
    "Folder of third-party test data (hands/ with public robot-hand models)")
get_filename_component(DEXPHASE_SHARED_DIR "${DEXPHASE_SHARED_DIR}" ABSOLUTE)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(DexphaseTargets)
include(GNUInstallDirs)
include(DexphaseInstall)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
# apps/: the command line and its JSON output
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 2 REQUIRED)

# the layers, each one library target (see docs/ and tests/layering_test.py), then the CLI
add_subdirectory(control)
add_subdirectory(record)
add_subdirectory(sim)
foreach(layer bridge hil)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()
add_subdirectory(apps)

if(DEXPHASE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DEXPHASE_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# find_package(dexphase) for other projects (tests/install_consumer checks it)
dexphase_install_package()

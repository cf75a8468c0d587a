# Benchmarks (Google Benchmark). Each prints its figures and, where it has one, the
# baseline measured in the same run. Not part of ctest: the machines are shared and noisy.
find_package(benchmark REQUIRED)

function(dexphase_add_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} benchmark::benchmark)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE DEXPHASE_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")
  dexphase_target_options(${name})
endfunction()

dexphase_add_bench(tick_bench SOURCES tick_bench.cpp LIBS dexphase::control)
dexphase_add_bench(sim_bench SOURCES sim_bench.cpp LIBS dexphase::sim)
dexphase_add_bench(geometry_bench SOURCES geometry_bench.cpp LIBS dexphase::control fcl)
dexphase_add_bench(can_bench SOURCES can_bench.cpp LIBS dexphase::bridge_can)
dexphase_add_bench(dds_bench SOURCES dds_bench.cpp LIBS dexphase::bridge_dds dexphase::sim)
# the public hand models beside the project (DEXPHASE_SHARED_DIR, as for the tests)
dexphase_add_bench(real_hands_bench SOURCES real_hands_bench.cpp LIBS dexphase::sim)
target_compile_definitions(real_hands_bench PRIVATE DEXPHASE_SHARED_DIR="${DEXPHASE_SHARED_DIR}")
# the peer: the same worlds in MuJoCo (Debian's libmujoco-dev), timed against Bullet in one
# run. Found by hand: the mujoco::mujoco target of Debian's CMake package names
# /usr/include/libqhull_r/, a folder of libqhull-dev, which libmujoco-dev does not depend on.
find_path(DEXPHASE_MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
find_library(DEXPHASE_MUJOCO_LIBRARY mujoco)
if(DEXPHASE_MUJOCO_INCLUDE_DIR AND DEXPHASE_MUJOCO_LIBRARY)
  dexphase_add_bench(mujoco_bench SOURCES mujoco_bench.cpp LIBS dexphase::sim ${DEXPHASE_MUJOCO_LIBRARY})
  target_include_directories(mujoco_bench SYSTEM PRIVATE ${DEXPHASE_MUJOCO_INCLUDE_DIR})
  target_compile_definitions(mujoco_bench PRIVATE DEXPHASE_SHARED_DIR="${DEXPHASE_SHARED_DIR}")
else()
  set(dexphase_mujoco_missing "")
  if(NOT DEXPHASE_MUJOCO_INCLUDE_DIR)
    list(APPEND dexphase_mujoco_missing "header mujoco/mujoco.h")
  endif()
  if(NOT DEXPHASE_MUJOCO_LIBRARY)
    list(APPEND dexphase_mujoco_missing "library libmujoco")
  endif()
  list(JOIN dexphase_mujoco_missing " and no " dexphase_mujoco_missing)
  message(STATUS "mujoco_bench skipped: MuJoCo not found (no ${dexphase_mujoco_missing}; "
                 "Debian: apt-get install libmujoco-dev)")
endif()

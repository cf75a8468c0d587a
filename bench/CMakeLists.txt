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

find_package(GTest REQUIRED)
include(GoogleTest)

# dexphase_add_test(<name> SOURCES <files...> [LIBS <targets...>] [TIMEOUT <s>] [LABEL <label>])
# One GoogleTest binary, its cases registered with ctest one by one (LABEL on each: ctest -L).
function(dexphase_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT;LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    DEXPHASE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DEXPHASE_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")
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

dexphase_add_test(cdf_test SOURCES cdf_test.cpp LIBS dexphase::control)
dexphase_add_test(task_graph_test SOURCES task_graph_test.cpp LIBS dexphase::record)
dexphase_add_test(hand_model_test SOURCES hand_model_test.cpp LIBS dexphase::control)
dexphase_add_test(executive_test SOURCES executive_test.cpp LIBS dexphase::control)
dexphase_add_test(index_test SOURCES index_test.cpp LIBS dexphase::control)
# control::make_executive: period, gravity in B, layout and geometry as the scene says
dexphase_add_test(make_executive_test SOURCES make_executive_test.cpp LIBS dexphase::control)
# apps/lab without the command line: the experiment's statistics, ground truth and design
dexphase_add_test(lab_test SOURCES lab_test.cpp LIBS dexphase_lab)
dexphase_add_test(hand_backend_test SOURCES hand_backend_test.cpp LIBS dexphase::control)

include(tree_tests.cmake)
dexphase_add_test(tick_alloc_test SOURCES tick_alloc_test.cpp LIBS dexphase::control)
dexphase_add_test(scene_loader_test SOURCES scene_loader_test.cpp LIBS dexphase::control)
# the scene format's keys declared once (spec/fields.hpp): reading, --set paths, round trips
dexphase_add_test(spec_fields_test SOURCES spec_fields_test.cpp LIBS dexphase::control)
dexphase_add_test(task_check_test SOURCES task_check_test.cpp LIBS dexphase::control)
dexphase_add_test(manifest_test SOURCES manifest_test.cpp LIBS dexphase::control)
dexphase_add_test(loader_fuzz_test SOURCES loader_fuzz_test.cpp LIBS dexphase::control TIMEOUT 600)
# every scene number finite and in range; `check` accepts exactly what `run` builds
dexphase_add_test(scene_values_test SOURCES scene_values_test.cpp LIBS dexphase::control)
dexphase_add_test(check_run_agree_test SOURCES check_run_agree_test.cpp LIBS dexphase::sim TIMEOUT 600)
dexphase_add_test(geometry_test SOURCES geometry_test.cpp LIBS dexphase::control)
dexphase_add_test(geometry_bullet_test SOURCES geometry_bullet_test.cpp LIBS dexphase::sim)
dexphase_add_test(run_outputs_test SOURCES run_outputs_test.cpp LIBS dexphase::record)
dexphase_add_test(grasp_test SOURCES grasp_test.cpp LIBS dexphase::control)
dexphase_add_test(transition_metrics_test SOURCES transition_metrics_test.cpp LIBS dexphase::record)
dexphase_add_test(sim_kinematics_test SOURCES sim_kinematics_test.cpp LIBS dexphase::sim)
dexphase_add_test(sim_world_test SOURCES sim_world_test.cpp LIBS dexphase::sim)
dexphase_add_test(sim_simulation_test SOURCES sim_simulation_test.cpp LIBS dexphase::sim)
dexphase_add_test(acquire_lift_replace_test SOURCES acquire_lift_replace_test.cpp LIBS dexphase::sim dexphase::record TIMEOUT 900)
dexphase_add_test(control_laws_test
  SOURCES control_laws_test.cpp control_motion_test.cpp control_params_test.cpp control_alloc_test.cpp
  LIBS dexphase::control)
dexphase_add_test(sim_sensors_test SOURCES sim_sensors_test.cpp LIBS dexphase::sim)
dexphase_add_test(sim_hand_test SOURCES sim_hand_test.cpp LIBS dexphase::sim)
# the plant's command check, the simulated hand's and the plant session's refusals, the
# controller's fault on a non-finite frame
dexphase_add_test(command_guard_test SOURCES command_guard_test.cpp LIBS dexphase::sim dexphase::hil LABEL hil)
dexphase_add_test(sim_determinism_test SOURCES sim_determinism_test.cpp LIBS dexphase::sim)
# `dexphase run`: one ctest test per case of run_cli_test.py (the three output files, exit codes)
foreach(case IN ITEMS grasp_cube_success duration_aborts_with_exit_1 failure_exits_1 default_out_folder
                      clearance_signals_with_geometry backend_can_no_interface backend_can_over_budget bad_scene
                      unknown_obstacle help_run run_time_nan_is_a_fault sigint_stops_cleanly sigterm_stops_cleanly
                      experiment_stops_cleanly reused_out_is_cleared failed_write_names_the_file
                      full_disk_keeps_the_previous_summary bad_seed_and_duration)
  add_test(NAME run_cli_test.${case}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/run_cli_test.py $<TARGET_FILE:dexphase>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/run_cli_test ${case})
  set_tests_properties(run_cli_test.${case} PROPERTIES TIMEOUT 300)
endforeach()
dexphase_add_test(sim_alloc_test SOURCES sim_alloc_test.cpp LIBS dexphase::sim)
dexphase_add_test(sim_non_finite_test SOURCES sim_non_finite_test.cpp LIBS dexphase::sim)
# the CAN bridge: codec tests on the host, integration tests inside user-mode Linux
if(TARGET dexphase::bridge_can)
  include(can_tests.cmake)
endif()
# the DDS bridge and HIL sessions between real processes
if(TARGET dexphase::bridge_dds)
  include(dds_tests.cmake)
  # a rogue writer on the command topic: nothing it sends is applied (domains 57, 58)
  dexphase_add_test(hil_command_attack_test SOURCES hil_command_attack_test.cpp
                    LIBS dexphase::bridge_dds dexphase::sim TIMEOUT 180 LABEL bridge)
endif()
# the short-time energy features on synthetic signals
dexphase_add_test(energy_features_test SOURCES energy_features_test.cpp LIBS dexphase::control)
# the suite runner, the obstacle and constraint-violation suites, the contact constraints
include(suite_tests.cmake)
# the paper's Figure 4 experiment through `dexphase experiment figure4`, the default matrix
dexphase_add_test(figure4_test SOURCES figure4_test.cpp LIBS nlohmann_json::nlohmann_json TIMEOUT 600)
target_compile_definitions(figure4_test PRIVATE DEXPHASE_BIN="$<TARGET_FILE:dexphase>"
                                                DEXPHASE_TEST_OUT="${CMAKE_CURRENT_BINARY_DIR}")
add_dependencies(figure4_test dexphase)

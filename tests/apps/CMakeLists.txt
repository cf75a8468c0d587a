# apps/: the `dexphase` program as a user runs it, and its lab library
# apps/lab without the command line: the experiment's statistics, ground truth and design
dexphase_add_test(lab_test SOURCES lab_test.cpp LIBS dexphase_lab)

# `dexphase run`: one ctest test per case of run_cli_test.py (the three output files, exit codes)
foreach(case IN ITEMS grasp_cube_success duration_aborts_with_exit_1 failure_exits_1 default_out_folder
                      clearance_signals_with_geometry backend_can_no_interface backend_can_over_budget bad_scene
                      unknown_obstacle help_run run_time_nan_is_a_fault sigint_stops_cleanly sigterm_stops_cleanly
                      experiment_stops_cleanly reused_out_is_cleared failed_write_names_the_file
                      full_disk_keeps_the_previous_summary bad_seed_and_duration
                      signals_h5_holds_what_csv_holds signals_task_and_none killed_h5_run_stays_readable)
  add_test(NAME run_cli_test.${case}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/run_cli_test.py $<TARGET_FILE:dexphase>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/run_cli_test ${case})
  set_tests_properties(run_cli_test.${case} PROPERTIES TIMEOUT 300)
endforeach()

# the CLI: one ctest test per case of cli_test.py, and `check` on every example scene
set(DEXPHASE_CLI_CASES
  no_arguments unknown_subcommand unknown_option missing_scene scene_file_not_found
  graph_needs_output graph_bad_extension malformed_set
  help_main help_check help_graph version
  check_valid check_invalid check_set_valid check_set_makes_invalid check_set_unknown_path
  graph_dot graph_svg graph_invalid graph_without_the_hand graph_svg_without_dot check_hand)
foreach(case IN LISTS DEXPHASE_CLI_CASES)
  add_test(NAME cli_test.${case}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.py $<TARGET_FILE:dexphase>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/cli_test ${case})
  set_tests_properties(cli_test.${case} PROPERTIES TIMEOUT 120)
endforeach()
file(GLOB DEXPHASE_EXAMPLE_SCENES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenes/examples/*.yaml)
foreach(scene IN LISTS DEXPHASE_EXAMPLE_SCENES)
  get_filename_component(name ${scene} NAME_WE)
  add_test(NAME cli_test.example.${name}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.py $<TARGET_FILE:dexphase>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/cli_test example:${scene})
  set_tests_properties(cli_test.example.${name} PROPERTIES TIMEOUT 120)
endforeach()

# the regrasp scene (scenes/regrasp/) through check, graph and run
add_test(NAME regrasp_cli_test
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/regrasp_cli_test.py $<TARGET_FILE:dexphase>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/regrasp_cli_test)
set_tests_properties(regrasp_cli_test PROPERTIES TIMEOUT 120)

# `dexphase plot`: one ctest test per case of plot_cli_test.py (PNGs of a real and of
# hand-written runs, exit codes; the run-folder reader's own test is in tests/record/)
set(DEXPHASE_PLOT_CASES
  grasp_cube_plots transition_from_events transition_from_metrics killed_run_without_summary
  missing_run_dir run_dir_without_signals malformed_signals unknown_phase_or_object gnuplot_missing help_plot)
foreach(case IN LISTS DEXPHASE_PLOT_CASES)
  add_test(NAME plot_cli_test.${case}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/plot_cli_test.py $<TARGET_FILE:dexphase>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/plot_cli_test ${case})
  set_tests_properties(plot_cli_test.${case} PROPERTIES TIMEOUT 120)
endforeach()

# `dexphase suite` itself (suite_cli_test.py: a tiny suite with a failing case, shards,
# filters, JUnit), and the two suites of scenes/suites/ run as ctest tests
foreach(case IN ITEMS failing_case_report shard_partition filter_glob junit_well_formed bad_suite_file
                      check_suite_file sweep_expansion help_suite unsafe_names foreign_folder_kept grid_cap jobs_range
                      can_backend_args interrupt_sigint interrupt_sigterm)
  add_test(NAME suite_cli_test.${case}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/suite_cli_test.py $<TARGET_FILE:dexphase>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/suite_cli_test ${case})
  set_tests_properties(suite_cli_test.${case} PROPERTIES TIMEOUT 300 LABELS suite)
endforeach()

# apps/lab/suite_run without the command line: a tiny suite's verdicts, summary and files
dexphase_add_test(suite_run_test SOURCES suite_run_test.cpp LIBS dexphase_lab nlohmann_json::nlohmann_json LABEL suite)
target_compile_definitions(suite_run_test PRIVATE DEXPHASE_BIN="$<TARGET_FILE:dexphase>")
add_dependencies(suite_run_test dexphase)

# the suites: each case a `dexphase run`, two at a time, into a folder emptied first (case
# folders of builds older than the suite's .dexphase-suite-case marker would be refused)
foreach(suite IN ITEMS obstacles constraints)
  add_test(NAME suite.${suite}.clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${CMAKE_CURRENT_BINARY_DIR}/suites/${suite})
  set_tests_properties(suite.${suite}.clean PROPERTIES FIXTURES_SETUP suite_out_${suite})
  add_test(NAME suite.${suite}
           COMMAND $<TARGET_FILE:dexphase> suite ${PROJECT_SOURCE_DIR}/scenes/suites/${suite}.suite.yaml --jobs 2
                   --out ${CMAKE_CURRENT_BINARY_DIR}/suites/${suite}
                   --junit ${CMAKE_CURRENT_BINARY_DIR}/suites/${suite}.junit.xml)
  set_tests_properties(suite.${suite} PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE FIXTURES_REQUIRED suite_out_${suite} LABELS suite)
endforeach()

# the same two suites against plants over DDS (--backend dds, lockstep, one domain per job:
# 140-141 and 142-143): the simulation's verdicts, check by check
set(_domain 140)
foreach(suite IN ITEMS obstacles constraints)
  add_test(NAME suite_backend_test.${suite}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/suite_backend_test.py $<TARGET_FILE:dexphase>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/suite_backend_test ${suite} ${_domain})
  set_tests_properties(suite_backend_test.${suite} PROPERTIES TIMEOUT 1500 RUN_SERIAL TRUE LABELS "suite;hil")
  math(EXPR _domain "${_domain} + 2")
endforeach()

# the paper's Figure 4 experiment through `dexphase experiment figure4`, the default matrix
dexphase_add_test(figure4_test SOURCES figure4_test.cpp LIBS nlohmann_json::nlohmann_json TIMEOUT 600)
target_compile_definitions(figure4_test PRIVATE DEXPHASE_BIN="$<TARGET_FILE:dexphase>"
                                                DEXPHASE_TEST_OUT="${CMAKE_CURRENT_BINARY_DIR}")
add_dependencies(figure4_test dexphase)

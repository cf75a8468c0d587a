# The contact and workspace constraints, `dexphase suite` itself (suite_cli_test.py: a
# tiny suite with a failing case, shards, filters, JUnit), and the two suites of
# scenes/suites/ run as ctest tests. Included by tests/CMakeLists.txt.
dexphase_add_test(contact_constraints_test SOURCES contact_constraints_test.cpp LIBS dexphase::control)

foreach(case IN ITEMS failing_case_report shard_partition filter_glob junit_well_formed bad_suite_file
                      sweep_expansion help_suite unsafe_names foreign_folder_kept grid_cap jobs_range
                      interrupt_sigint interrupt_sigterm)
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

# Tests of the whole tree beyond the GoogleTest suites: the layering rule on the
# includes, the `dexphase` program as a user runs it, and an installed dexphase used by
# another CMake project. Included by tests/CMakeLists.txt.
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter)

# the dependency rule: control/ never includes Bullet, DDS or CAN headers, and so on
add_test(NAME layering_test
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/layering_test.py ${PROJECT_SOURCE_DIR})
add_test(NAME layering_test.self_test
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/layering_test.py --self-test)

# the CLI: one ctest test per case of cli_test.py, and `check` on every example scene
set(DEXPHASE_CLI_CASES
  no_arguments unknown_subcommand unknown_option missing_scene scene_file_not_found
  graph_needs_output graph_bad_extension malformed_set
  help_main help_check help_graph version
  check_valid check_invalid check_set_valid check_set_makes_invalid check_set_unknown_path
  graph_dot graph_svg graph_invalid graph_svg_without_dot)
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

# `dexphase plot`: one ctest test per case of plot_cli_test.py (PNGs of a real and of
# hand-written runs, exit codes), and the run-folder reader behind it
set(DEXPHASE_PLOT_CASES
  grasp_cube_plots transition_from_events transition_from_metrics killed_run_without_summary
  missing_run_dir run_dir_without_signals malformed_signals unknown_phase_or_object gnuplot_missing help_plot)
foreach(case IN LISTS DEXPHASE_PLOT_CASES)
  add_test(NAME plot_cli_test.${case}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/plot_cli_test.py $<TARGET_FILE:dexphase>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/plot_cli_test ${case})
  set_tests_properties(plot_cli_test.${case} PROPERTIES TIMEOUT 120)
endforeach()
dexphase_add_test(run_reader_test SOURCES run_reader_test.cpp LIBS dexphase::record)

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

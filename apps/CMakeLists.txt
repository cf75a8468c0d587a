# apps/: the `dexphase` command line. One file per subcommand (check, graph, and later
# run, plot, experiment, plant, suite); each registers itself with the app in main.cpp.
add_executable(dexphase
  main.cpp
  scene_args.cpp
  check_command.cpp
  graph_command.cpp)
target_link_libraries(dexphase PRIVATE dexphase::control dexphase::record CLI11::CLI11)
# option validators and the path-safe name check the subcommands share
target_sources(dexphase PRIVATE cli_checks.cpp)
# `dexphase run` drives the Bullet world
target_sources(dexphase PRIVATE run_command.cpp run_report.cpp)
target_link_libraries(dexphase PRIVATE dexphase::sim)
# `dexphase plot` draws a run's figures with gnuplot
target_sources(dexphase PRIVATE plot_command.cpp plot_figures.cpp)
# `dexphase experiment` runs the paper's experiments in this process (the Bullet world)
target_sources(dexphase PRIVATE experiment_command.cpp)
target_link_libraries(dexphase PRIVATE nlohmann_json::nlohmann_json)
# `dexphase suite` runs suites of cases as child processes and judges their outputs
target_sources(dexphase PRIVATE suite_command.cpp suite_spec.cpp suite_eval.cpp)
target_link_libraries(dexphase PRIVATE nlohmann_json::nlohmann_json)
# `dexphase plant` and `dexphase run --backend dds|can`: HIL sessions over Cyclone DDS and SocketCAN
target_sources(dexphase PRIVATE dds_args.cpp plant_command.cpp run_hil.cpp run_dds.cpp run_can.cpp)
target_link_libraries(dexphase PRIVATE dexphase::bridge_dds dexphase::bridge_can)
# `dexphase monitor`: a controller's events as they happen, from the bus
target_sources(dexphase PRIVATE monitor_command.cpp)
target_compile_definitions(dexphase PRIVATE DEXPHASE_VERSION="${PROJECT_VERSION}")
dexphase_target_options(dexphase)
# GCC 12 reports a false -Wnull-dereference inside CLI11's string helpers once inlined
# (CLI/StringTools.hpp split()); the warning stays on for every other target
target_compile_options(dexphase PRIVATE -Wno-null-dereference)

install(TARGETS dexphase RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

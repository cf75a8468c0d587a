# apps/: the `dexphase` command line (docs/architecture.md):
#   main.cpp    the program; cli.cpp the app, where every subcommand registers
#   commands/   one thin file per subcommand (check, graph, run, plant, plot, monitor,
#               suite, experiment): its options, and the calls into backends/ and lab/
#   backends/   where the hand is: the backend table (sim, dds, can) and the HIL runners
#   lab/        what the commands compute, without the command line: the experiments'
#               design, ground truth and statistics, suites, figures, run reports

# lab/: a library of its own, so that tests call it directly
add_library(dexphase_lab STATIC
  lab/run_report.cpp
  lab/plot_figures.cpp
  lab/plot_render.cpp
  lab/suite_spec.cpp
  lab/suite_eval.cpp
  lab/suite_run.cpp
  lab/experiment_design.cpp
  lab/experiment_run.cpp
  lab/experiment_stats.cpp
  lab/experiment_plot.cpp
  lab/experiment_matrix.cpp
  cli_checks.cpp)
target_include_directories(dexphase_lab PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dexphase_lab PUBLIC dexphase::control dexphase::record dexphase::sim dexphase::hil
                                          nlohmann_json::nlohmann_json CLI11::CLI11)
dexphase_target_options(dexphase_lab)

add_executable(dexphase
  main.cpp
  cli.cpp
  scene_args.cpp
  commands/check_command.cpp
  commands/graph_command.cpp)
target_link_libraries(dexphase PRIVATE dexphase_lab dexphase::control dexphase::record CLI11::CLI11)
# `dexphase run` drives the Bullet world, or a hand on a bus (the backend table)
target_sources(dexphase PRIVATE commands/run_command.cpp backends/backends.cpp backends/run_sim.cpp)
target_link_libraries(dexphase PRIVATE dexphase::sim)
# `dexphase plot` draws a run's figures with gnuplot
target_sources(dexphase PRIVATE commands/plot_command.cpp)
# `dexphase experiment` runs the paper's experiments in this process (the Bullet world)
target_sources(dexphase PRIVATE commands/experiment_command.cpp)
target_link_libraries(dexphase PRIVATE nlohmann_json::nlohmann_json)
# `dexphase suite` runs suites of cases as child processes and judges their outputs
target_sources(dexphase PRIVATE commands/suite_command.cpp)
# `dexphase plant` and `dexphase run --backend dds|can`: HIL sessions over Cyclone DDS and SocketCAN
target_sources(dexphase PRIVATE commands/plant_command.cpp backends/run_plant.cpp backends/plant_buses.cpp
                                backends/dds_args.cpp backends/run_hil.cpp backends/run_dds.cpp backends/run_can.cpp)
target_link_libraries(dexphase PRIVATE dexphase::bridge_dds dexphase::bridge_can)
# `dexphase monitor`: a controller's events as they happen, from the bus
target_sources(dexphase PRIVATE commands/monitor_command.cpp)
target_include_directories(dexphase PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(dexphase PRIVATE DEXPHASE_VERSION="${PROJECT_VERSION}")
dexphase_target_options(dexphase)
# GCC 12 reports a false -Wnull-dereference inside CLI11's string helpers once inlined
# (CLI/StringTools.hpp split()); the warning stays on for every other target
target_compile_options(dexphase PRIVATE -Wno-null-dereference)
target_compile_options(dexphase_lab PRIVATE -Wno-null-dereference)

install(TARGETS dexphase RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

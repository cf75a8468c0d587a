// The command line: every subcommand registers here (cli.hpp).
#include "cli.hpp"

#include <exception>
#include <iostream>
#include <vector>

#include "command.hpp"

namespace dexphase::apps {

int run_cli(int argc, char** argv) {
  CLI::App app{"dexphase: event-driven dextrous manipulation (phases, events, confidences)", "dexphase"};
  app.require_subcommand(1);
  app.set_version_flag("--version", DEXPHASE_VERSION);

  const std::vector<Command> commands = {
      add_check_command(app),
      add_graph_command(app),
      add_run_command(app),
      add_plot_command(app),
      add_experiment_command(app),
      add_plant_command(app),
      add_suite_command(app),
      add_monitor_command(app),
  };

  // parse; help on stdout (exit 0), usage of the failing (sub)command on stderr (exit 2)
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return kExitOk;
  } catch (const CLI::CallForAllHelp&) {
    std::cout << app.help("", CLI::AppFormatMode::All);
    return kExitOk;
  } catch (const CLI::CallForVersion&) {
    std::cout << DEXPHASE_VERSION << "\n";
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    std::cerr << "dexphase: error: " << e.what() << "\n\n" << app.help();
    return kExitBadInput;
  }

  try {
    for (const Command& command : commands)
      if (command.app->parsed()) return command.run();
  } catch (const std::exception& e) {
    std::cerr << "dexphase: error: " << e.what() << "\n";
    return kExitFailure;
  }
  std::cerr << app.help();
  return kExitBadInput;
}

}  // namespace dexphase::apps

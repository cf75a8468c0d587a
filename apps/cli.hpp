// The `dexphase` command line as a function: parse argv (argv[0] the program's name, then a
// subcommand and its arguments), run the subcommand, return the exit code (0 success, 1 a
// failure while running, 2 bad arguments or a scene with errors, 130 stopped). main()
// is this; `dexphase suite` calls it in children forked from itself, so that a case
// pays for neither exec nor the dynamic linker (suite_run.hpp, SuiteRunOptions::in_process).
#pragma once

namespace dexphase::apps {

int run_cli(int argc, char** argv);

}  // namespace dexphase::apps

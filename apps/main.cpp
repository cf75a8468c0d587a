// dexphase: the command line (cli.cpp). Each subcommand lives in its own file and
// registers there.
//
// Exit codes: 0 success, 1 a failure while running (I/O, a missing tool), 2 bad
// arguments or a scene with errors.
#include "cli.hpp"

int main(int argc, char** argv) { return dexphase::apps::run_cli(argc, argv); }

// `dexphase suite FILE [--jobs N] [--shard I/N] [--filter GLOB] [--junit OUT.xml]
// [--out DIR] [--list] [--backend sim|dds|can] [--domain N] [--iface A,B] [--fd]`: run a suite's cases (docs/suites.md) as parallel `dexphase run`
// child processes, each into its own folder, and judge each from its outputs.
//
// Exit codes: 0 every case passed; 1 a case failed (or an output could not be written);
// 2 bad input (arguments, a suite file with errors, no case left after --filter/--shard,
// a case folder in --out the suite did not make); 130 stopped by SIGINT or SIGTERM (the
// running cases were stopped, results.json and JUnit hold the cases that finished).
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <thread>

#include "cli_checks.hpp"
#include "cli.hpp"
#include "command.hpp"
#include "lab/suite_run.hpp"
#include "lab/suite_spec.hpp"

namespace dexphase::apps {
namespace {

// the first words of `dexphase suite --help`
constexpr const char* kHelp =
    "Run a suite of cases (docs/suites.md) as parallel `dexphase run` processes and check each "
    "against its expectations; exit 0 when every case passes, 1 when one fails, 2 on bad input";

namespace fs = std::filesystem;

// Cyclone's largest domain id (232 on the standard port mapping)
constexpr int kMaxDdsDomain = 232;

struct SuiteArgs {
  std::string file;
  int jobs = 0;
  std::string shard;
  std::string filter;
  std::string junit;
  std::string out;
  bool list = false;
  std::string backend = "sim";
  int domain = 0;
  std::string ifaces;  // --backend can: the interfaces, one per job slot
  bool fd = false;
};

// "vcan0,vcan2" -> {"vcan0", "vcan2"}; empty names are an error (returned empty)
std::vector<std::string> split_ifaces(const std::string& list) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : list + ",") {
    if (ch != ',') {
      cur += ch;
      continue;
    }
    if (cur.empty()) return {};
    out.push_back(cur);
    cur.clear();
  }
  return out;
}

std::string stamp() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", &tm);
  return buf;
}

int run_suite(const SuiteArgs& args) {
  control::Diagnostics diags;
  Suite suite = load_suite(args.file, diags);
  for (const control::Diagnostic& d : diags.items()) std::cerr << d.str() << "\n";
  if (diags.has_errors()) {
    std::cerr << args.file << ": " << diags.error_count() << " error(s)\n";
    return kExitBadInput;
  }

  // filter, then shard
  std::vector<SuiteCase> cases;
  for (const SuiteCase& c : suite.cases)
    if (args.filter.empty() || glob_match(args.filter, c.name)) cases.push_back(c);
  std::string shard;
  if (!args.shard.empty()) {
    int i = 0, n = 0;
    char extra = 0;
    if (std::sscanf(args.shard.c_str(), "%d/%d%c", &i, &n, &extra) != 2 || n < 1 || i < 1 || i > n) {
      std::cerr << "dexphase suite: error: --shard " << args.shard << ": expected I/N with 1 <= I <= N\n";
      return kExitBadInput;
    }
    cases = shard_cases(cases, i, n);
    shard = args.shard;
  }
  if (cases.empty()) {
    std::cerr << "dexphase suite: error: no case of " << suite.file << " is left"
              << (args.filter.empty() ? "" : " after --filter " + args.filter)
              << (shard.empty() ? "" : " in shard " + shard) << "\n";
    return kExitBadInput;
  }
  if (args.list) {
    for (const SuiteCase& c : cases) {
      std::cout << c.name;
      for (const std::string& p : c.params) std::cout << "  " << p;
      std::cout << "\n";
    }
    return kExitOk;
  }

  const int jobs =
      args.jobs > 0 ? args.jobs : std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 1, kMaxSuiteJobs);
  SuiteRunOptions options;
  options.jobs = jobs;
  options.out = args.out.empty() ? (fs::path("suite-runs") / (suite.name + "-" + stamp())).string() : args.out;
  options.shard = shard;
  options.junit = args.junit;
  options.progress = isatty(STDERR_FILENO) != 0;
  // a case is this program's `run`, in a child forked from this process
  options.in_process = [](std::vector<std::string>& argv) {
    std::vector<char*> p;
    for (std::string& a : argv) p.push_back(a.data());
    p.push_back(nullptr);
    return run_cli(static_cast<int>(argv.size()), p.data());
  };
  options.backend = args.backend;
  options.domain = args.domain;
  if (args.backend == "can") {
    options.ifaces = split_ifaces(args.ifaces);
    options.fd = args.fd;
    if (options.ifaces.empty()) {
      std::cerr << "dexphase suite: error: --backend can needs --iface NAME[,NAME...] (one CAN interface per job; "
                << (args.ifaces.empty() ? std::string("none given") : "got `" + args.ifaces + "`") << ")\n";
      return kExitBadInput;
    }
    if (static_cast<int>(options.ifaces.size()) < jobs) {
      std::cerr << "dexphase suite: error: --jobs " << jobs << " needs " << jobs << " CAN interfaces (a bus per "
                << "case), --iface gives " << options.ifaces.size() << " (" << args.ifaces << "); use --jobs "
                << options.ifaces.size() << " or name more\n";
      return kExitBadInput;
    }
  } else if (!args.ifaces.empty() || args.fd) {
    std::cerr << "dexphase suite: error: --iface and --fd are options of --backend can\n";
    return kExitBadInput;
  }
  if (args.backend == "dds" && args.domain + jobs - 1 > kMaxDdsDomain) {
    std::cerr << "dexphase suite: error: --domain " << args.domain << " with --jobs " << jobs << " needs domains up to "
              << args.domain + jobs - 1 << ", more than " << kMaxDdsDomain << "\n";
    return kExitBadInput;
  }
  return run_suite_cases(suite, cases, options, std::cout, std::cerr).exit_code;
}

void add_suite_options(CLI::App& sub, SuiteArgs& args) {
  sub.add_option("FILE", args.file, "Suite file (YAML)")->required()->check(CLI::ExistingFile);
  sub.add_option("--jobs,-j", args.jobs, "Cases run at once (default: the number of cores)")
      ->check(whole_number_in(1, kMaxSuiteJobs));
  sub.add_option("--shard", args.shard, "Run only shard I of N (1-based): every N-th case from the I-th on")
      ->type_name("I/N");
  sub.add_option("--filter", args.filter, "Run only the cases whose name matches this glob (`*`, `?`, `[...]`)")
      ->type_name("GLOB");
  sub.add_option("--junit", args.junit, "Also write the results as JUnit XML to this file")->type_name("OUT.xml");
  sub.add_option("--out", args.out, "Output folder: a run folder per case and results.json "
                                    "(default: suite-runs/<suite>-<YYYYmmdd-HHMMSS>)");
  sub.add_option("--backend", args.backend,
                 "sim: each case against the scene's own world; dds, can: each case against its own `dexphase "
                 "plant` process over DDS or CAN, in lockstep (docs/suites.md)")
      ->default_val("sim")
      ->check(CLI::IsMember({"sim", "dds", "can"}));
  sub.add_option("--domain", args.domain,
                 "--backend dds: the first DDS domain; job slot j (0..jobs-1) uses domain + j")
      ->default_val(0)
      ->check(whole_number_in(0, kMaxDdsDomain));
  sub.add_option("--iface", args.ifaces,
                 "--backend can: the CAN interfaces, comma-separated, one per job slot (a bus per case)")
      ->type_name("NAME[,NAME...]");
  sub.add_flag("--fd", args.fd, "--backend can: CAN FD (a scene's phase-relative parts need it: docs/can-protocol.md)");
  sub.add_flag("--list", args.list, "Print the cases (after --filter and --shard) and exit without running them");
}

}  // namespace

Command add_suite_command(CLI::App& app) {
  return add_command(app, "suite", kHelp, add_suite_options, run_suite);
}

}  // namespace dexphase::apps

// `dexphase experiment figure4 [--scene FILE] [--speeds LIST] [--objects hard,soft]
// [--seeds N] [--out DIR] [--set PATH=VALUE]... [--signals] [--world-model M]`: the paper's Figure 4
// experiment (docs/event-detection.md). Two fingers carry the cube downward at each
// speed, hard and soft, and each of the four events (or none) happens during the carry;
// every run is simulated in this process (sim::Simulation), the true event time comes
// from the simulation's ground truth, and the committed event and its latency from the
// task's own events. Writes DIR/results.json, DIR/figure4_<object>_<speed>.png (one
// panel per true event: each event's confidence against time, the event at 50 ms, the
// thresholds drawn) and DIR/figure4.png (the middle speed, hard object, first seed).
//
// SIGINT and SIGTERM stop the matrix: results.json is written for the runs that finished,
// with `"outcome": "interrupted"` (else "complete"), and no figures.
//
// Exit codes: 0 the matrix ran (whatever it detected); 1 a run failed or an output could
// not be written; 2 bad input; 130 stopped by SIGINT or SIGTERM.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "lab/experiment.hpp"
#include "lab/run_report.hpp"
#include "dexphase/hil/operator_stop.hpp"

namespace dexphase::apps {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace experiment;

int figure4(const Figure4Args& args) {
  const auto wall0 = std::chrono::steady_clock::now();
  // arguments
  Matrix m;
  m.cases = kEvents;
  m.cases.push_back(kNone);
  for (const std::string& e : kEvents) m.runs.push_back({e, ""});
  for (const Case& c : kVariants) m.runs.push_back(c);
  m.runs.push_back({kNone, ""});
  if (!world_model_yaml(args.world_model)) {
    std::cerr << "dexphase experiment figure4: error: --world-model: `" << args.world_model
              << "` is not known, unknown or offset:DX,DY,DZ (m, each within 1)\n";
    return kExitBadInput;
  }
  std::vector<double>& speeds = m.speeds;
  for (const std::string& s : split(args.speeds, ',')) {
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0' || !(v > 0.0) || v > 1.0) {
      std::cerr << "dexphase experiment figure4: error: --speeds: `" << s << "` is not a speed in (0, 1] m/s\n";
      return kExitBadInput;
    }
    speeds.push_back(v);
  }
  std::vector<std::string>& objects = m.objects = split(args.objects, ',');
  for (const std::string& o : objects)
    if (o != "hard" && o != "soft") {
      std::cerr << "dexphase experiment figure4: error: --objects: `" << o << "` is not hard or soft\n";
      return kExitBadInput;
    }
  if (speeds.empty() || objects.empty() || args.seeds < 1) {
    std::cerr << "dexphase experiment figure4: error: need at least one speed, one object and one seed\n";
    return kExitBadInput;
  }
  if (!fs::exists(args.scene)) {
    std::cerr << "dexphase experiment figure4: error: " << args.scene << ": no such scene file\n";
    return kExitBadInput;
  }
  for (const std::string& s : args.sets) {
    try {
      control::parse_override(s);
    } catch (const std::invalid_argument& e) {
      std::cerr << "dexphase experiment figure4: error: --set " << s << ": " << e.what() << "\n";
      return kExitBadInput;
    }
  }
  std::string error;
  std::optional<Thresholds> thresholds = load_thresholds(args, speeds[0], objects[0], error);
  if (!thresholds) {
    std::cerr << error;
    return kExitBadInput;
  }
  m.thresholds = *thresholds;
  const fs::path out(args.out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) {
    std::cerr << "dexphase experiment figure4: error: cannot create " << out << ": " << ec.message() << "\n";
    return kExitFailure;
  }

  // where the carry starts, per object
  std::map<std::string, CarryStart> starts;
  for (const std::string& o : objects) {
    auto c = probe(args, o, error);
    if (!c) {
      std::cerr << "dexphase experiment figure4: error: probe (" << o << "): " << error << "\n";
      return kExitFailure;
    }
    starts[o] = *c;
  }

  // the matrix; SIGINT and SIGTERM end it after the run in progress stops
  const std::atomic<bool>& stop = hil::install_operator_stop();
  bool failed = false;
  const std::vector<RunResult> results = run_matrix(args, m, starts, out, stop, [&](const RunResult& res) {
    if (!res.ok) {
      std::cerr << "dexphase experiment figure4: error: run " << res.spec.id() << ": " << res.error << "\n";
      failed = true;
    }
    std::printf("%-44s committed %-24s latency %s\n", res.spec.id().c_str(),
                res.committed.empty() ? "-" : res.committed.c_str(),
                res.committed.empty() || !res.ok ? "-" : (num((res.commit_sim_t - res.true_t) * 1e3) + " ms").c_str());
    std::fflush(stdout);
  });

  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const bool interrupted = stop.load();
  const json doc = results_json(args, m, results, wall, interrupted);
  if (!write_output("experiment figure4", out.string(), "results.json", doc.dump(2) + "\n")) return kExitFailure;
  if (interrupted) {
    std::printf("\ninterrupted (%s) after %zu runs; wrote %s\n", hil::operator_stop_signal_name(), results.size(),
                (out / "results.json").string().c_str());
    return kExitInterrupted;
  }
  if (!plot_matrix(out, m, results, error)) {
    std::cerr << "dexphase experiment figure4: error: " << error << "\n";
    return kExitFailure;
  }

  // the confusion matrix and the latency table on the terminal
  const Tally counts = tally(results);
  const json& confusion = doc["confusion"];
  const std::vector<std::string>& cases = m.cases;
  std::printf("\nconfusion (rows: true event; columns: committed)\n%-24s", "");
  for (const std::string& c : cases) std::printf(" %8.8s", c.c_str());
  std::printf("\n");
  for (const std::string& ev : cases) {
    std::printf("%-24s", ev.c_str());
    for (const std::string& c : cases) std::printf(" %8d", counts.count(ev, c));
    std::printf("\n");
  }
  std::printf("\nlatency (ms)             n   median     mean      min      max\n");
  for (const std::string& ev : kEvents) {
    const json st = confusion[ev]["latency_s"];
    auto ms = [](const json& x) { return x.is_null() ? std::nan("") : x.get<double>() * 1e3; };
    std::printf("%-24s %2d %8.2f %8.2f %8.2f %8.2f\n", ev.c_str(), st["n"].get<int>(), ms(st["median"]),
                ms(st["mean"]), ms(st["min"]), ms(st["max"]));
  }
  std::printf("\n%zu runs in %.1f s wall; wrote %s\n", results.size(), wall, (out / "results.json").string().c_str());
  return failed ? kExitFailure : kExitOk;
}

}  // namespace

Command add_experiment_command(CLI::App& app) {
  CLI::App* sub = app.add_subcommand("experiment", "Run one of the paper's experiments in the Bullet world");
  sub->require_subcommand(1);
  auto args = std::make_shared<Figure4Args>();
  CLI::App* f4 = sub->add_subcommand(
      "figure4", "Event detection in cooperative motion (the paper's Figure 4): the four events and none, at each "
                 "speed, hard and soft objects, N noise seeds; writes DIR/results.json and Figure 4 PNGs");
  f4->add_option("--scene", args->scene, "The carry scene")->default_val(args->scene);
  f4->add_option("--speeds", args->speeds, "Carry speeds, m/s, comma separated")->default_val(args->speeds);
  f4->add_option("--objects", args->objects, "Objects: hard, soft or hard,soft")->default_val(args->objects);
  f4->add_option("--seeds", args->seeds, "Noise seeds per case (1..N)")->default_val(args->seeds)->check(whole_number_in(1, 1000));
  f4->add_option("--out", args->out, "Output folder")->default_val(args->out);
  f4->add_option("--set", args->sets, "Override a scene value for every run: PATH=VALUE (repeatable)")
      ->type_name("PATH=VALUE")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  f4->add_flag("--signals", args->signals, "Also write DIR/runs/<run>/signals.csv for every run");
  f4->add_option("--world-model", args->world_model,
                 "What the controller's world model holds of the wall and the post: unknown, known or "
                 "offset:DX,DY,DZ (known, displaced by that many m)")
      ->default_val(args->world_model);
  return {sub, [args, f4]() {
            if (f4->parsed()) return figure4(*args);
            return kExitBadInput;
          }};
}

}  // namespace dexphase::apps

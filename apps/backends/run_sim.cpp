// `dexphase run SCENE [--set PATH=VALUE]... [--seed N] [--duration S] [--out DIR]
// [--backend sim]`: run the scene's task in closed loop against the Bullet world and
// write DIR/summary.json, DIR/events.jsonl and DIR/signals.csv (docs/outputs.md).
//
// The outcome is printed before the files are written; events.jsonl and summary.json are
// each written whole or not at all (a temporary file and a rename). SIGINT and SIGTERM stop
// the run between two ticks: its outputs are written with outcome `interrupted`.
//
// Exit codes: 0 the task ended in success; 1 it ended in failure or was aborted (its
// duration ran out, the safe phase, a fault), or the outputs could not be written; 2 bad
// input; 130 stopped by SIGINT or SIGTERM.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <limits>
#include <optional>

#include "command.hpp"
#include "lab/run_report.hpp"
#include "backends/backends.hpp"
#include "lab/transition_probe.hpp"
#include "backends/ground_truth_columns.hpp"
#include "dexphase/control/model/geometry.hpp"
#include "dexphase/control/model/geometry_check.hpp"
#include "dexphase/record/run_outputs.hpp"
#include "dexphase/record/signal_log.hpp"
#include "dexphase/record/task_signals.hpp"
#include "dexphase/hil/operator_stop.hpp"
#include "dexphase/sim/simulation.hpp"

namespace dexphase::apps {
namespace {

namespace fs = std::filesystem;
using record::SignalLog;

// a simulation's signal ring: the writer is woken when it is half full, and when it is
// full the simulation waits; 1024 rows (800 KB of 98 columns) rather than more, since
// each page of it costs (signal_sink.hpp, PageBuffer)
constexpr std::size_t kSimRingRows = 1024;

// A one-line progress report on a terminal, once the run has taken a couple of seconds.
class Progress {
 public:
  explicit Progress(double duration_s) : duration_s_(duration_s), enabled_(isatty(STDERR_FILENO) != 0) {}
  void tick(const sim::Simulation& s) {
    if (!enabled_ || (s.ticks() & 127) != 0) return;
    const auto now = std::chrono::steady_clock::now();
    const double wall = std::chrono::duration<double>(now - start_).count();
    if (wall < 2.0 || now - last_ < std::chrono::milliseconds(500)) return;
    last_ = now;
    shown_ = true;
    std::string phase = s.executive().active_summary();
    if (phase.size() > 40) phase = phase.substr(0, 37) + "...";
    std::fprintf(stderr, "\r\033[K  t = %.2f / %.2f s  %s  (%.1fx real time)", s.time_s(), duration_s_, phase.c_str(),
                 s.time_s() / wall);
    std::fflush(stderr);
  }
  void done() {
    if (shown_) std::fprintf(stderr, "\r\033[K");
  }
  double wall_s() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

 private:
  double duration_s_;
  bool enabled_;
  bool shown_ = false;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace

int run_sim(const RunRequest& args) {
  std::optional<control::LoadedScene> scene = load_checked_scene(args.scene, std::cerr);
  if (!scene) return kExitBadInput;
  control::Diagnostics geometry_diags;
  control::check_geometry_names(scene->spec, geometry_diags);
  if (geometry_diags.has_errors()) {
    for (const control::Diagnostic& d : geometry_diags.items()) std::cerr << d.str() << "\n";
    return kExitBadInput;
  }
  if (args.seed) scene->spec.physics.seed = *args.seed;

  // the closed loop (with the geometry when the task reads it)
  sim::SimulationOptions options;
  options.duration_s = args.duration_s;
  std::unique_ptr<sim::Simulation> simulation;
  try {
    simulation = std::make_unique<sim::Simulation>(*scene, options);
  } catch (const control::LoadError& e) {
    for (const control::Diagnostic& d : e.diagnostics().items()) std::cerr << d.str() << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "dexphase run: error: " << args.scene.file << ": " << e.what() << "\n";
    return kExitBadInput;
  }
  sim::Simulation& s = *simulation;
  const control::Geometry* geometry = s.geometry();

  // outputs: the signal log runs while the task does; an earlier run's files go first
  const std::string out = args.out.empty() ? default_out_dir(scene->spec.name) : args.out;
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) {
    std::cerr << "dexphase run: error: cannot create " << out << ": " << ec.message() << "\n";
    return kExitFailure;
  }
  const SignalArgs& signal_args = args.signals;
  std::vector<std::string> keep = {"summary.json", "events.jsonl"};
  if (signal_args.enabled()) keep.push_back(signal_args.file_name());
  if (!clear_out_dir("run", out, keep)) return kExitFailure;
  // a simulation loses no row: its tick waits for the writer when the ring is full, and
  // the ring holds the run's rows at most
  record::SignalLogOptions log_options;
  log_options.format = signal_args.signal_format();
  log_options.wait_when_full = true;
  log_options.capacity_rows = record::signal_ring_rows(s.duration_s(), scene->spec.task.control_rate_hz, kSimRingRows);
  SignalLog log(log_options);
  record::TaskSignals signals(s.executive(), log, signal_args.signal_columns());
  std::optional<GroundTruthColumns> truth;
  if (signal_args.signal_columns() == record::SignalColumns::kAll) truth.emplace(s.world(), log);
  const bool recording = signal_args.enabled();
  try {
    if (recording) log.open((fs::path(out) / signal_args.file_name()).string());
  } catch (const std::runtime_error& e) {
    std::cerr << "dexphase run: error: " << e.what() << "\n";
    return kExitFailure;
  }

  Progress progress(s.duration_s());
  TransitionProbe transition(scene->spec, s);
  double min_clearance = std::numeric_limits<double>::infinity();
  s.on_tick([&](const sim::Simulation& sim) {
    const control::DataManager& dm = sim.executive().data();
    transition.sample(sim.ground_truth());
    if (recording) {
      signals.sample(std::chrono::nanoseconds(std::llround(dm.t_s() * 1e9)));
      if (truth) truth->sample(sim.ground_truth());
      log.commit();
    }
    if (geometry) min_clearance = std::min(min_clearance, geometry->min_clearance());
    progress.tick(sim);
  });
  // SIGINT and SIGTERM only set a flag; the loop looks at it before every tick
  const std::atomic<bool>& stop = hil::install_operator_stop();
  while (!stop.load(std::memory_order_relaxed) && s.step()) {
  }
  const bool interrupted = !s.finished();
  progress.done();
  std::string log_error;
  try {
    log.close();
  } catch (const std::runtime_error& e) {
    log_error = e.what();
  }

  // events and summary
  const control::Executive& exec = s.executive();
  record::RunInfo info;
  info.scene = scene->spec.name;
  info.seed = scene->spec.physics.seed;
  info.duration_s = std::round(s.time_s() * 1e9) / 1e9;  // whole ns: 2.002, not 2.0020000000000002
  if (interrupted) {
    info.interrupted = true;
    info.stopped_reason = std::string("operator stop (") + hil::operator_stop_signal_name() + ")";
  } else if (s.outcome() == sim::Outcome::kAborted && exec.status() == control::Executive::Status::kRunning) {
    info.stopped_reason = "duration_s (" + fixed(s.duration_s(), 3) + " s) reached before the task ended";
  }
  const double wall = progress.wall_s();
  const double real_time_factor = wall > 0.0 ? s.time_s() / wall : 0.0;
  info.metrics = {{"ticks", static_cast<double>(s.ticks())},
                  {"wall_time_s", wall},
                  {"real_time_factor", real_time_factor},
                  {"signal_rows", static_cast<double>(log.written())},
                  {"signal_rows_dropped", static_cast<double>(log.dropped())}};
  for (std::size_t i = 0; i < s.world().scene().objects.size(); ++i) {
    const control::ObjectSpec& o = s.world().scene().objects[i];
    const Eigen::Vector3d moved = s.ground_truth().objects[i].X_WO.translation() - o.pose.position;
    info.metrics.push_back({"object." + o.name + ".displacement_m", moved.norm()});
    info.metrics.push_back({"object." + o.name + ".lift_m", moved.z()});
  }
  if (geometry) info.metrics.push_back({"min_clearance_m", min_clearance});
  // commands the executive saturated into the hand's limits, and those the hand refused
  info.metrics.push_back({"commands.saturated_ticks", static_cast<double>(exec.saturated_ticks())});
  info.metrics.push_back({"commands.refused", static_cast<double>(s.hand().refused())});
  transition.append_metrics(exec, info.metrics);
  info.notes = {{"backend", "sim"}, {"scene_file", scene->spec.file}};
  info.triggers = world_triggers(scene->spec, exec, s.time_s(), std::cerr);

  // the outcome first, so that it is on the terminal whatever happens to the files
  print_sequence(exec, std::cout);
  const std::string result = record::run_outcome(exec, info);
  std::cout << "outcome: " << result;
  if (exec.status() == control::Executive::Status::kFinished && exec.outcome_name() != result)
    std::cout << " (task outcome " << exec.outcome_name() << ")";
  else if (!info.stopped_reason.empty())
    std::cout << " (" << info.stopped_reason << ")";
  else if (exec.status() == control::Executive::Status::kSafe && exec.safe_reason())
    std::cout << " (safe phase: " << exec.safe_reason() << ")";
  std::cout << " after " << fixed(s.time_s(), 3) << " s, " << fixed(real_time_factor, 1) << "x real time"
            << std::endl;
  if (!exec.fault().empty()) std::cerr << "dexphase run: fault: " << exec.fault() << "\n";

  // each file whole or not at all, the summary last; a signal log that could not be
  // written is reported, and the rest is written all the same
  if (!log_error.empty()) std::cerr << "dexphase run: error: " << log_error << "\n";
  if (!write_output("run", out, "events.jsonl", record::events_jsonl(exec)) ||
      !write_output("run", out, "summary.json", record::summary_json(exec, info)) || !log_error.empty())
    return kExitFailure;
  std::cout << "wrote " << out << "\n";
  if (interrupted) return kExitInterrupted;
  return result == "success" ? kExitOk : kExitFailure;
}


}  // namespace dexphase::apps

#include "backends/run_hil.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>

#include "lab/run_report.hpp"
#include "dexphase/control/core/executive.hpp"
#include "dexphase/control/model/geometry_check.hpp"
#include "dexphase/control/setup/make_executive.hpp"
#include "dexphase/record/run_outputs.hpp"
#include "dexphase/record/signal_log.hpp"
#include "dexphase/record/task_signals.hpp"
#include "dexphase/hil/controller_session.hpp"
#include "dexphase/hil/operator_stop.hpp"

namespace dexphase::apps {
namespace {

namespace fs = std::filesystem;

// per-tick timing columns next to the task's signals
struct TimingColumns {
  TimingColumns(record::SignalLog& log)
      : wake(log.add_column("hil.wake_latency_us")),
        compute(log.add_column("hil.compute_us")),
        rtt(log.add_column("hil.round_trip_us")),
        missed(log.add_column("hil.missed_deadlines")) {}
  int wake, compute, rtt, missed;
};

// A control rate the scene's plant can run: the physics and the skin accelerometer rates
// whole multiples of it. Empty when it can, else why not.
std::string rate_problem(const control::SceneSpec& spec, double rate) {
  auto whole = [&](double r) {
    const double k = r / rate;
    return k >= 1.0 - 1e-9 && std::abs(k - std::round(k)) < 1e-9;
  };
  char buf[256];
  if (!whole(spec.physics.rate_hz)) {
    std::snprintf(buf, sizeof buf, "--rate %g Hz: the scene's physics rate (%g Hz) must be a whole multiple of it",
                  rate, spec.physics.rate_hz);
    return buf;
  }
  if (!whole(spec.sensors.skin_accel_rate_hz)) {
    std::snprintf(buf, sizeof buf,
                  "--rate %g Hz: the scene's skin accelerometer rate (%g Hz) must be a whole multiple of it", rate,
                  spec.sensors.skin_accel_rate_hz);
    return buf;
  }
  return {};
}

}  // namespace

void add_hil_options(CLI::App& sub, HilArgs& args) {
  add_dds_options(sub, args.dds, "backend dds: ");
  sub.add_option("--iface", args.iface, "backend can: the SocketCAN interface (docs/can-protocol.md)")
      ->default_val("vcan0");
  sub.add_flag("--fd", args.fd, "backend can: CAN FD frames (64-byte payloads); default classic CAN (8 bytes)");
  sub.add_option("--rate", args.rate_hz,
                 "HIL: control rate over the bus in Hz (default: the task's control_rate_hz); the plant must run "
                 "the same")
      ->check(number_in(0.0, 100000.0, true, "Hz"));
  sub.add_flag("--realtime", args.realtime, "HIL: SCHED_FIFO and mlockall (a warning when not permitted)");
  sub.add_option("--state-timeout", args.state_timeout_s, "HIL watchdog: longest time without a fresh frame (s)")
      ->default_val(0.05)
      ->check(number_in(0.0, 60.0, true, "s"));
  sub.add_option("--safe-hold", args.safe_hold_s, "HIL: time commanding the safe phase before the session ends (s)")
      ->default_val(0.25)
      ->check(number_in(0.0, 60.0, false, "s"));
  sub.add_option("--handshake-timeout", args.handshake_timeout_s, "HIL: wait this long for the hand to answer (s)")
      ->default_val(10.0)
      ->check(number_in(0.0, 3600.0, true, "s"));
  sub.add_flag("--lockstep", args.lockstep,
               "HIL: against a plant in lockstep (`dexphase plant --lockstep`): tick on the frame answering each "
               "command, not the wall clock; the outputs then equal a simulation run's (docs/hil.md)");
  sub.add_option("--lockstep-timeout", args.lockstep_timeout_s,
                 "HIL lockstep: wait this long for the frame answering a command, then the safe phase (s)")
      ->default_val(5.0)
      ->check(number_in(0.0, 3600.0, true, "s"));
}

int run_hil(const SceneArgs& scene_args, double duration_s, const std::string& out_arg, const SignalArgs& signal_args,
            const HilArgs& args, HilTransport& transport) {
  std::optional<control::LoadedScene> scene = load_checked_scene(scene_args, std::cerr);
  if (!scene) return kExitBadInput;
  if (!scene->hand) {
    std::cerr << "dexphase run: error: " << scene_args.file << ": the scene has no hand model\n";
    return kExitBadInput;
  }
  control::Diagnostics geometry_diags;
  control::check_geometry_names(scene->spec, geometry_diags);
  if (geometry_diags.has_errors()) {
    for (const control::Diagnostic& d : geometry_diags.items()) std::cerr << d.str() << "\n";
    return kExitBadInput;
  }
  if (args.rate_hz > 0) {
    const std::string problem = rate_problem(scene->spec, args.rate_hz);
    if (!problem.empty()) {
      std::cerr << "dexphase run: error: " << problem << "\n";
      return kExitBadInput;
    }
    scene->spec.task.control_rate_hz = args.rate_hz;
  }
  const control::SceneSpec& spec = scene->spec;
  const control::HandModel& model = *scene->hand;
  const double rate = spec.task.control_rate_hz;
  const control::SensorLayout layout = control::sensor_layout(spec, model);

  // the executive, as the simulation builds it
  control::SceneExecutive built;
  try {
    built = control::make_executive(spec, model, layout);
  } catch (const control::LoadError& e) {
    for (const control::Diagnostic& d : e.diagnostics().items()) std::cerr << d.str() << "\n";
    return kExitBadInput;
  }
  const std::unique_ptr<control::Executive>& exec = built.executive;

  // real-time set-up before the transport starts any thread, so that they inherit it
  if (args.realtime) {
    const std::string warning = hil::apply_realtime(hil::RtOptions{true, 80});
    if (!warning.empty()) std::cerr << "dexphase run: warning: " << warning << "\n";
  }
  int open_code = kExitFailure;
  hil::ControllerLink* bus = transport.open(HilSession{spec, model, layout, exec->task(), args}, open_code);
  if (!bus) return open_code;

  const std::string out = out_arg.empty() ? default_out_dir(spec.name) : out_arg;
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) {
    std::cerr << "dexphase run: error: cannot create " << out << ": " << ec.message() << "\n";
    return kExitFailure;
  }
  std::vector<std::string> keep = {"summary.json", "events.jsonl", "session.jsonl"};
  if (signal_args.enabled()) keep.push_back(signal_args.file_name());
  if (!clear_out_dir("run", out, keep)) return kExitFailure;

  // logs: the signal log and session.jsonl run while the session does; a lockstep session
  // is paced by the plant, not the wall clock, and waits for the signal writer rather
  // than lose a row
  record::SignalLogOptions log_options;
  log_options.format = signal_args.signal_format();
  log_options.wait_when_full = args.lockstep;
  record::SignalLog log(log_options);
  record::TaskSignals signals(*exec, log, signal_args.signal_columns());
  TimingColumns timing_cols(log);
  const bool recording = signal_args.enabled();
  hil::SessionLog session_log;
  session_log.set_task(&exec->task());
  try {
    if (recording) log.open((fs::path(out) / signal_args.file_name()).string());
    session_log.open((fs::path(out) / "session.jsonl").string());
  } catch (const std::runtime_error& e) {
    std::cerr << "dexphase run: error: " << e.what() << "\n";
    return kExitFailure;
  }

  hil::ControllerOptions co;
  co.duration_s = duration_s > 0 ? duration_s : spec.duration_s;
  co.state_timeout = std::chrono::nanoseconds(std::llround(args.state_timeout_s * 1e9));
  co.handshake_timeout = std::chrono::nanoseconds(std::llround(args.handshake_timeout_s * 1e9));
  co.safe_hold_s = args.safe_hold_s;
  co.lockstep = args.lockstep;
  co.lockstep_timeout = std::chrono::nanoseconds(std::llround(args.lockstep_timeout_s * 1e9));
  hil::Hello hello = hil::make_hello(hil::Role::kController,
                                     "controller " + spec.name + " (pid " + std::to_string(getpid()) + ")", model,
                                     layout, rate);
  hil::ControllerSession session(*bus, *exec, hello, co, &session_log);
  session.on_tick([&](std::chrono::nanoseconds t, const hil::TimingStats& timing) {
    if (!recording) return;
    signals.sample(t);
    log.set(timing_cols.wake, timing.last_wake_latency_us());
    log.set(timing_cols.compute, timing.last_compute_us());
    log.set(timing_cols.rtt, timing.last_round_trip_us());
    log.set(timing_cols.missed, static_cast<double>(timing.missed()));
    log.commit();
  });
  const std::atomic<bool>& stop = hil::install_operator_stop();
  std::cout << "run " << spec.name << ": waiting for a hand on " << transport.where() << std::endl;
  const hil::ControllerResult result = session.run(&stop);
  std::string log_error;
  try {
    log.close();
  } catch (const std::runtime_error& e) {
    log_error = e.what();
  }

  if (result.end == hil::SessionEnd::kRefused || result.end == hil::SessionEnd::kNoPeer) {
    session_log.close(result.reason, "\"end\":\"" + std::string(hil::to_string(result.end)) + "\"");
    std::cerr << "dexphase run: error: " << result.reason << "\n";
    return result.end == hil::SessionEnd::kRefused ? kExitBadInput : kExitFailure;
  }

  record::RunInfo info;
  info.scene = spec.name;
  info.seed = spec.physics.seed;
  info.duration_s = std::round(result.session_s * 1e9) / 1e9;
  if (result.end == hil::SessionEnd::kDuration) info.stopped_reason = result.reason;
  info.metrics = {{"ticks", static_cast<double>(result.ticks)},
                  {"wall_time_s", result.wall_s},
                  {"real_time_factor", result.wall_s > 0 ? result.session_s / result.wall_s : 0.0},
                  {"signal_rows", static_cast<double>(log.written())},
                  {"signal_rows_dropped", static_cast<double>(log.dropped())}};
  for (const auto& m : result.timing.metrics()) info.metrics.push_back(m);
  info.metrics.push_back({"hil.stale_cycles", static_cast<double>(result.stale_cycles)});
  info.metrics.push_back({"hil.safe_phase_latency_s", result.safe_phase_latency_s});
  info.metrics.push_back({"hil.lockstep", result.lockstep ? 1.0 : 0.0});
  if (result.lockstep)
    info.metrics.push_back({"hil.lockstep_unanswered", static_cast<double>(result.lockstep_unanswered)});
  // commands: those the executive saturated into the hand's limits, and those the hand side
  // refused (its own count, where the transport carries it)
  info.metrics.push_back({"commands.saturated_ticks", static_cast<double>(exec->saturated_ticks())});
  if (result.hand_commands_refused >= 0)
    info.metrics.push_back({"hil.hand_commands_refused", static_cast<double>(result.hand_commands_refused)});
  transport.add_metrics(info.metrics);
  info.notes = {{"backend", transport.backend()},
                {"scene_file", spec.file},
                {"session_end", hil::to_string(result.end)},
                {"session_reason", result.reason},
                {"hand", result.peer.name}};
  info.triggers = world_triggers(spec, *exec, result.session_s, std::cerr);
  // an operator stop (SIGINT, SIGTERM) went through the safe phase and is an interruption
  info.interrupted = result.end == hil::SessionEnd::kOperatorStop;
  const std::string outcome = record::run_outcome(*exec, info);

  // the outcome first, so that it is on the terminal whatever happens to the files
  print_sequence(*exec, std::cout);
  std::cout << "outcome: " << outcome << " (" << hil::to_string(result.end) << ": " << result.reason << ") after "
            << fixed(result.session_s, 3) << " s against " << result.peer.name << "\n"
            << result.timing.table();
  const std::string stats = transport.stats();
  if (!stats.empty()) std::cout << stats << "\n";
  std::cout.flush();
  if (!exec->fault().empty()) std::cerr << "dexphase run: fault: " << exec->fault() << "\n";

  // as a simulation run: each file whole or not at all, the summary last
  if (!log_error.empty()) std::cerr << "dexphase run: error: " << log_error << "\n";
  const bool written = write_output("run", out, "events.jsonl", record::events_jsonl(*exec)) &&
                       write_output("run", out, "summary.json", record::summary_json(*exec, info)) &&
                       log_error.empty();
  session_log.close(result.reason, "\"end\":\"" + std::string(hil::to_string(result.end)) + "\",\"outcome\":\"" +
                                       outcome + "\"");
  if (!written) return kExitFailure;
  std::cout << "wrote " << out << "\n";
  if (info.interrupted) return kExitInterrupted;
  return outcome == "success" ? kExitOk : kExitFailure;
}

}  // namespace dexphase::apps

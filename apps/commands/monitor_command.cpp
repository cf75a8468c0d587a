// `dexphase monitor [--domain N] [--prefix P | --naming ros2 --namespace NS] [--out FILE] [--once]
// [--idle-timeout S]`:
// watch the sessions of a controller on the bus (`dexphase run --backend dds`, or any
// program using the DDS bridge): the phase/event sequence as it happens, printed as
// `dexphase run` prints it afterwards, and optionally written as JSON lines with the keys
// of events.jsonl (docs/hil.md, "Watching a session").
//
// Exit codes: 0 the monitor ended normally (--once: the session it watched ended; an
// operator stop); 1 DDS could not start, --out cannot be written, or --idle-timeout passed
// without anything heard; 2 bad arguments.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "backends/dds_args.hpp"
#include "lab/run_report.hpp"
#include "dexphase/bridge/dds/event_monitor.hpp"
#include "dexphase/hil/handshake.hpp"
#include "dexphase/hil/operator_stop.hpp"

namespace dexphase::apps {
namespace {

// the first words of `dexphase monitor --help`
constexpr const char* kHelp =
    "Watch a controller's sessions on the bus: its events as they happen (docs/hil.md)";

using Json = nlohmann::ordered_json;
using Item = bridge::dds::DdsEventMonitor::Item;

struct MonitorArgs {
  DdsArgs dds;
  std::string out;
  bool once = false;
  double idle_timeout_s = 0.0;
};


Json number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }
Json name(const std::string& s) { return s.empty() ? Json(nullptr) : Json(s); }

// the keys of events.jsonl (control/run_outputs.cpp), plus the session id
Json event_json(const bridge::dds::EventSample& e) {
  Json j;
  j["kind"] = control::to_string(e.kind);
  j["t"] = std::chrono::duration<double>(e.t).count();
  switch (e.kind) {
    case control::RecordKind::kCommit:
      j["event"] = name(e.event);
      j["confidence"] = number(e.confidence);
      j["phase"] = name(e.phase);
      j["to"] = name(e.to);
      break;
    case control::RecordKind::kAlert:
    case control::RecordKind::kAlertCancel:
    case control::RecordKind::kBudgetSpent:
      j["event"] = name(e.event);
      j["confidence"] = number(e.confidence);
      j["phase"] = name(e.phase);
      break;
    case control::RecordKind::kStartupEnd: j["phase"] = name(e.phase); break;
    case control::RecordKind::kViolation:
      j["phase"] = name(e.phase);
      j["constraint"] = name(e.constraint);
      j["value"] = number(e.value);
      j["limit"] = number(e.limit);
      j["limit_kind"] = e.hard ? "hard" : "soft";
      j["event"] = name(e.event);
      break;
    case control::RecordKind::kSafePhase:
      j["phase"] = name(e.phase);
      j["reason"] = name(e.reason);
      break;
    case control::RecordKind::kTaskEnd:
      j["phase"] = name(e.phase);
      j["outcome"] = name(e.to);
      break;
  }
  j["session_id"] = hil::hex_id(e.session_id);
  return j;
}

// one line as `dexphase run` prints the sequence (apps/run_report.cpp)
std::string event_line(const bridge::dds::EventSample& e) {
  const std::string t = seconds(std::chrono::duration<double>(e.t).count());
  switch (e.kind) {
    case control::RecordKind::kCommit:
      return t + "  " + e.phase + " -(" + e.event + " " + fixed(e.confidence, 2) + ")-> " + e.to;
    case control::RecordKind::kAlert: return t + "  alert  " + e.event + " " + fixed(e.confidence, 2) + " in " + e.phase;
    case control::RecordKind::kAlertCancel:
      return t + "  alert cancelled  " + e.event + " " + fixed(e.confidence, 2) + " in " + e.phase;
    case control::RecordKind::kViolation:
      return t + "  " + (e.hard ? "hard" : "soft") + " violation  " + e.constraint + " in " + e.phase + ": " +
             fixed(e.value, 4) + " past " + fixed(e.limit, 4);
    case control::RecordKind::kBudgetSpent: return t + "  retries spent  " + e.event + " in " + e.phase;
    case control::RecordKind::kSafePhase: return t + "  safe phase  " + e.phase + ": " + e.reason;
    case control::RecordKind::kTaskEnd: return t + "  end  " + e.phase + ": " + e.to;
    case control::RecordKind::kStartupEnd: return t + "  startup end  " + e.phase;
  }
  return t;
}

int run_monitor(const MonitorArgs& args) {
  const std::string problem = dds_security_problem(args.dds);
  if (!problem.empty()) {
    std::cerr << problem << "\n";
    return kExitBadInput;
  }
  const std::string naming = dds_naming_problem(args.dds, "dexphase monitor");
  if (!naming.empty()) {
    std::cerr << naming << "\n";
    return kExitBadInput;
  }
  std::ofstream out;
  if (!args.out.empty()) {
    out.open(args.out, std::ios::out | std::ios::trunc);
    if (!out) {
      std::cerr << "dexphase monitor: error: cannot write " << args.out << "\n";
      return kExitFailure;
    }
  }
  const bridge::dds::DdsOptions dds = dds_options(args.dds);
  std::unique_ptr<bridge::dds::DdsEventMonitor> monitor;
  try {
    monitor = std::make_unique<bridge::dds::DdsEventMonitor>(dds);
  } catch (const std::runtime_error& e) {
    std::cerr << "dexphase monitor: error: DDS: " << e.what() << "\n";
    return kExitFailure;
  }
  const std::atomic<bool>& stop = hil::install_operator_stop();
  std::cout << "monitor: watching " << dds_where(dds) << " on DDS domain " << args.dds.domain << std::endl;

  std::uint64_t watched = 0;  // the session being watched (its start was seen), 0: none yet
  std::vector<std::uint64_t> task_ended;  // sessions whose task end was heard
  bool heard = false;
  // --once, after the watched session's stop: until its task end is heard, or nothing
  // came for kQuiet (a session that ended in the safe phase has no task end), at most
  // kDrain: the records travel on another topic than the stop, which may overtake them
  std::optional<std::chrono::steady_clock::time_point> draining;
  constexpr auto kQuiet = std::chrono::milliseconds(250);
  constexpr auto kDrain = std::chrono::seconds(2);
  auto last = std::chrono::steady_clock::now();
  const auto idle = std::chrono::duration<double>(args.idle_timeout_s);
  while (!stop.load()) {
    if (draining) {
      const auto now = std::chrono::steady_clock::now();
      if (std::find(task_ended.begin(), task_ended.end(), watched) != task_ended.end() || now - last > kQuiet ||
          now - *draining > kDrain) {
        std::cout << "monitor: session " << hil::hex_id(watched) << " ended" << std::endl;
        break;
      }
    }
    const std::optional<Item> item = monitor->next(std::chrono::milliseconds(draining ? 20 : 100));
    if (!item) {
      if (args.idle_timeout_s > 0 && std::chrono::steady_clock::now() - last > idle) {
        std::cerr << "dexphase monitor: " << (heard ? "nothing more" : "nothing") << " heard for "
                  << args.idle_timeout_s << " s\n";
        return heard ? kExitOk : kExitFailure;
      }
      continue;
    }
    heard = true;
    last = std::chrono::steady_clock::now();
    Json j;
    if (item->kind == Item::Kind::kEvent) {
      std::cout << event_line(item->event) << "\n";
      j = event_json(item->event);
      if (item->event.kind == control::RecordKind::kTaskEnd) task_ended.push_back(item->event.session_id);
    } else {
      const hil::SessionMessage& m = item->session;
      const char* from = m.from == hil::Role::kController ? "controller" : "plant";
      std::cout << "session " << hil::hex_id(m.session_id) << ": " << hil::to_string(m.kind) << " from " << from
                << (m.reason.empty() ? "" : " (" + m.reason + ")") << "\n";
      j["kind"] = "session";
      j["message"] = hil::to_string(m.kind);
      j["from"] = from;
      j["session_id"] = hil::hex_id(m.session_id);
      j["reason"] = name(m.reason);
      // the session starts with the controller's activate (the plant's answer to it may be
      // printed first: DDS orders each writer's samples, not samples of different writers).
      // Not the plant's accept: a monitor that joins late gets the plant's latest answer
      // (transient-local), which may be the accept of a session that ended long ago.
      const bool starts = (m.kind == hil::SessionMessage::Kind::kActivate && m.from == hil::Role::kController) ||
                          m.kind == hil::SessionMessage::Kind::kRefuse;  // a refused handshake starts and ends one
      if (watched == 0 && starts) watched = m.session_id;
    }
    std::cout.flush();
    if (out) {
      out << j.dump() << "\n";
      out.flush();
    }
    if (args.once && item->kind == Item::Kind::kSession && watched != 0 && item->session.session_id == watched) {
      if (item->session.kind == hil::SessionMessage::Kind::kRefuse) {  // refused: no records follow
        std::cout << "monitor: session " << hil::hex_id(watched) << " ended" << std::endl;
        break;
      }
      if (item->session.kind == hil::SessionMessage::Kind::kStop && !draining)
        draining = std::chrono::steady_clock::now();
    }
  }
  if (monitor->bad_samples() > 0)
    std::cerr << "dexphase monitor: " << monitor->bad_samples() << " event sample(s) of an unknown kind ignored\n";
  return kExitOk;
}

void add_monitor_options(CLI::App& sub, MonitorArgs& args) {
  add_dds_options(sub, args.dds);
  sub.add_option("--out", args.out, "Also write every record as a JSON line (the keys of events.jsonl)");
  sub.add_flag("--once", args.once, "End when the first session seen starting ends (stop or refusal)");
  sub.add_option("--idle-timeout", args.idle_timeout_s, "End when nothing was heard for this long (s; 0: never)")
      ->default_val(0.0)
      ->check(CLI::NonNegativeNumber);
}

}  // namespace

Command add_monitor_command(CLI::App& app) {
  return add_command(app, "monitor", kHelp, add_monitor_options, run_monitor);
}

}  // namespace dexphase::apps

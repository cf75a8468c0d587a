#include "run_report.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>

#include "dexphase/control/action_phase.hpp"

namespace dexphase::apps {

namespace fs = std::filesystem;

// runs/<scene>-<YYYYmmdd-HHMMSS>
std::string default_out_dir(const std::string& scene) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &tm);
  return (fs::path("runs") / (scene + "-" + stamp)).string();
}

std::string seconds(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%8.3f s", t);
  return buf;
}

std::string fixed(double v, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// the phase/event sequence, one line per record
void print_sequence(const control::Executive& exec, std::ostream& out) {
  const control::Task& task = exec.task();
  auto phase = [&](int i) {
    return i >= 0 && i < static_cast<int>(task.phases().size()) ? task.phases()[static_cast<std::size_t>(i)]->name()
                                                                 : std::string("-");
  };
  auto event = [&](int i) { return i >= 0 ? task.event_name(i) : std::string("-"); };
  const control::ManagerPhase& root = task.root();
  std::string entry;
  for (const control::Chain* c : root.chains())
    if (c->entry()) entry += (entry.empty() ? "" : ", ") + c->entry()->name();
  out << seconds(0.0) << "  start  " << root.name() << " -> " << entry << "\n";
  for (const control::Record& r : exec.recorder().records()) {
    const double t = std::chrono::duration<double>(r.t).count();
    switch (r.kind) {
      case control::RecordKind::kCommit:
        out << seconds(t) << "  " << phase(r.phase) << " -(" << event(r.event) << " " << fixed(r.confidence, 2)
            << ")-> " << (r.phase_to >= 0 ? phase(r.phase_to) : "[" + task.outcome_name(r.outcome) + "]") << "\n";
        break;
      case control::RecordKind::kAlert:
        out << seconds(t) << "  alert  " << event(r.event) << " " << fixed(r.confidence, 2) << " in " << phase(r.phase)
            << "\n";
        break;
      case control::RecordKind::kViolation: {
        const auto* a = dynamic_cast<const control::ActionPhase*>(task.phases()[static_cast<std::size_t>(r.phase)].get());
        const std::string name = a ? a->constraints()[static_cast<std::size_t>(r.constraint)].name() : "?";
        out << seconds(t) << "  " << (r.hard ? "hard" : "soft") << " violation  " << name << " in " << phase(r.phase)
            << ": " << r.value << " past " << r.limit << "\n";
        break;
      }
      case control::RecordKind::kBudgetSpent:
        out << seconds(t) << "  retries spent  " << event(r.event) << " in " << phase(r.phase) << "\n";
        break;
      case control::RecordKind::kSafePhase:
        out << seconds(t) << "  safe phase  " << phase(r.phase) << ": " << (exec.safe_reason() ? exec.safe_reason() : "")
            << "\n";
        break;
      case control::RecordKind::kTaskEnd:
        out << seconds(t) << "  end  " << phase(r.phase) << ": " << task.outcome_name(r.outcome) << "\n";
        break;
      case control::RecordKind::kStartupEnd: break;  // in events.jsonl
    }
  }
}

}  // namespace dexphase::apps

#include "lab/run_report.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <limits>
#include <stdexcept>

#include "dexphase/control/core/action_phase.hpp"
#include "dexphase/control/model/world_triggers.hpp"
#include "dexphase/record/run_outputs.hpp"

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

CLI::Validator number_in(double lo, double hi, bool lo_open, const std::string& unit) {
  char range[128];
  std::snprintf(range, sizeof range, "a number %s %g and <= %g%s", lo_open ? ">" : ">=", lo, hi,
                unit.empty() ? "" : (" (" + unit + ")").c_str());
  const std::string expected = range;
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        const bool number = !text.empty() && end && *end == '\0';
        if (number && std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi) return {};
        return "expected " + expected + ", got `" + text + "`";
      },
      expected, "");
}

CLI::Validator whole_number_in(unsigned long long lo, unsigned long long hi) {
  const std::string expected = "a whole number from " + std::to_string(lo) + " to " + std::to_string(hi);
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const bool digits = !text.empty() && text.size() <= 20 && text.find_first_not_of("0123456789") == std::string::npos;
        if (digits) {
          errno = 0;
          const unsigned long long v = std::strtoull(text.c_str(), nullptr, 10);
          if (errno == 0 && v >= lo && v <= hi) return {};
        }
        return "expected " + expected + ", got `" + text + "`";
      },
      expected, "");
}

bool write_output(const std::string& command, const std::string& dir, const std::string& name,
                  const std::string& text) {
  try {
    record::write_text_file((fs::path(dir) / name).string(), text);
    return true;
  } catch (const std::runtime_error& e) {
    std::cerr << "dexphase " << command << ": error: " << e.what() << "\n";
    return false;
  }
}

bool clear_out_dir(const std::string& command, const std::string& dir, const std::vector<std::string>& keep) {
  try {
    record::clear_run_folder(dir, keep);
    return true;
  } catch (const std::runtime_error& e) {
    std::cerr << "dexphase " << command << ": error: " << e.what() << "\n";
    return false;
  }
}

std::vector<record::RunInfo::Trigger> world_triggers(const control::SceneSpec& scene, const control::Executive& exec,
                                                     double run_s, std::ostream& err) {
  std::vector<record::RunInfo::Trigger> out;
  const std::vector<control::WorldAnchor> anchors = control::world_anchors(scene);
  auto add = [&](const std::string& element, const control::TriggerSpec& at) {
    if (!at.present()) return;
    const control::WorldAnchor a{at.anchor, at.name};
    const auto i = static_cast<std::size_t>(std::find(anchors.begin(), anchors.end(), a) - anchors.begin());
    record::RunInfo::Trigger t;
    t.element = element;
    t.anchor = control::to_string(a);
    t.after_s = at.after_s;
    const bool happened = i < exec.world_anchor_count() && (exec.marks() >> i & 1u);
    t.anchor_t_s = happened ? std::chrono::duration<double>(exec.mark_t(i)).count()
                            : std::numeric_limits<double>::quiet_NaN();
    t.started = happened && t.anchor_t_s + t.after_s < run_s;
    if (!happened)
      err << "dexphase run: warning: " << element << " never started: its anchor, " << t.anchor << ", never "
          << (at.anchor == control::TriggerSpec::Anchor::kPhase ? "became active" : "committed") << "\n";
    else if (!t.started)
      err << "dexphase run: warning: " << element << " never started: " << t.anchor << " at " << fixed(t.anchor_t_s, 3)
          << " s plus " << fixed(t.after_s, 3) << " s is past the run's end (" << fixed(run_s, 3) << " s)\n";
    out.push_back(t);
  };
  for (const control::DisturbanceSpec& d : scene.disturbances) add("disturbances." + d.name, d.at);
  for (const control::ObstacleSpec& o : scene.obstacles) add("obstacles." + o.name, o.at);
  return out;
}

// the phase/event sequence, one line per record
void print_sequence(const control::Executive& exec, std::ostream& out) {
  const control::Task& task = exec.task();
  auto phase = [&](int i) {
    return i >= 0 && i < static_cast<int>(task.phases().size()) ? task.phases()[static_cast<std::size_t>(i)]->name()
                                                                 : std::string("-");
  };
  auto event = [&](control::EventIndex i) { return i.is_valid() ? task.event_name(i) : std::string("-"); };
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
      case control::RecordKind::kAlertCancel:
        out << seconds(t) << "  alert cancelled  " << event(r.event) << " " << fixed(r.confidence, 2) << " in "
            << phase(r.phase) << "\n";
        break;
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

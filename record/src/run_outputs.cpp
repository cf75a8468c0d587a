#include "dexphase/record/run_outputs.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace dexphase::record {

using namespace control;  // the framework's types, whose runs this records
namespace {

using Json = nlohmann::ordered_json;

// mkstemp's template: NAME.tmp-XXXXXX
constexpr const char* kTemporarySuffix = ".tmp-XXXXXX";

double seconds(std::chrono::nanoseconds t) { return std::chrono::duration<double>(t).count(); }

Json number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

Json phase_name(const Task& task, int i) {
  if (i < 0 || i >= static_cast<int>(task.phases().size())) return nullptr;
  return task.phases()[static_cast<std::size_t>(i)]->name();
}

Json event_name(const Task& task, EventIndex i) {
  if (!i.is_valid() || i >= static_cast<int>(task.event_names().size())) return nullptr;
  return task.event_name(i);
}

// where a commit led: the phase's name, or "outcome:NAME"
Json target(const Task& task, const Record& r) {
  if (r.phase_to >= 0) return phase_name(task, r.phase_to);
  if (r.outcome >= 0) return "outcome:" + task.outcome_name(r.outcome);
  return nullptr;
}

Json constraint_name(const Task& task, const Record& r) {
  if (r.phase < 0 || r.phase >= static_cast<int>(task.phases().size())) return nullptr;
  const auto* a = dynamic_cast<const ActionPhase*>(task.phases()[static_cast<std::size_t>(r.phase)].get());
  if (!a || r.constraint < 0 || r.constraint >= static_cast<int>(a->constraints().size())) return nullptr;
  return a->constraints()[static_cast<std::size_t>(r.constraint)].name();
}

Json record_json(const Executive& exec, const Record& r) {
  const Task& task = exec.task();
  Json j;
  j["kind"] = to_string(r.kind);
  j["t"] = seconds(r.t);
  switch (r.kind) {
    case RecordKind::kCommit:
      j["event"] = event_name(task, r.event);
      j["confidence"] = number(r.confidence);
      j["phase"] = phase_name(task, r.phase);
      j["to"] = target(task, r);
      break;
    case RecordKind::kAlert:
    case RecordKind::kAlertCancel:
    case RecordKind::kBudgetSpent:
      j["event"] = event_name(task, r.event);
      j["confidence"] = number(r.confidence);
      j["phase"] = phase_name(task, r.phase);
      break;
    case RecordKind::kStartupEnd:
      j["phase"] = phase_name(task, r.phase);
      break;
    case RecordKind::kViolation:
      j["phase"] = phase_name(task, r.phase);
      j["constraint"] = constraint_name(task, r);
      j["value"] = number(r.value);
      j["limit"] = number(r.limit);
      j["limit_kind"] = r.hard ? "hard" : "soft";
      j["event"] = event_name(task, r.event);
      break;
    case RecordKind::kSafePhase:
      j["phase"] = phase_name(task, r.phase);
      j["reason"] = exec.safe_reason() ? Json(exec.safe_reason()) : Json(nullptr);
      j["fault"] = exec.fault().empty() ? Json(nullptr) : Json(exec.fault());
      break;
    case RecordKind::kTaskEnd:
      j["phase"] = phase_name(task, r.phase);
      j["outcome"] = r.outcome >= 0 ? Json(task.outcome_name(r.outcome)) : Json(nullptr);
      break;
  }
  return j;
}

}  // namespace

std::string run_outcome(const Executive& exec, const RunInfo& info) {
  if (info.interrupted && exec.status() != Executive::Status::kFinished) return "interrupted";
  switch (exec.status()) {
    case Executive::Status::kFinished:
      return exec.outcome() == exec.task().success_outcome() ? "success" : "failure";
    case Executive::Status::kSafe: return "aborted";
    case Executive::Status::kRunning: return info.stopped_reason.empty() ? "running" : "aborted";
  }
  return "running";
}

std::string events_jsonl(const Executive& exec) {
  std::string out;
  for (const Record& r : exec.recorder().records()) {
    out += record_json(exec, r).dump();
    out += '\n';
  }
  return out;
}

std::string summary_json(const Executive& exec, const RunInfo& info) {
  const Task& task = exec.task();
  Json s;
  s["outcome"] = run_outcome(exec, info);
  s["task_outcome"] = exec.status() == Executive::Status::kFinished ? Json(exec.outcome_name()) : Json(nullptr);
  Json reason = nullptr;
  if (exec.status() == Executive::Status::kSafe) reason = exec.safe_reason() ? exec.safe_reason() : "safe phase";
  else if (exec.status() == Executive::Status::kRunning && !info.stopped_reason.empty()) reason = info.stopped_reason;
  s["reason"] = reason;
  s["fault"] = exec.fault().empty() ? Json(nullptr) : Json(exec.fault());
  Json non_finite = nullptr;
  if (exec.non_finite_column()) {
    non_finite = Json::object();
    non_finite["column"] = exec.non_finite_column();
    non_finite["t"] = seconds(exec.non_finite_t());
  }
  s["non_finite"] = non_finite;
  s["duration_s"] = info.duration_s;
  s["scene"] = info.scene;
  s["seed"] = info.seed;

  Json transitions = Json::array(), alerts = Json::array(), violations = Json::array();
  for (const Record& r : exec.recorder().records()) {
    if (r.kind == RecordKind::kCommit) {
      Json j;
      j["t"] = seconds(r.t);
      j["from"] = phase_name(task, r.phase);
      j["to"] = target(task, r);
      j["event"] = event_name(task, r.event);
      j["confidence"] = number(r.confidence);
      transitions.push_back(j);
    } else if (r.kind == RecordKind::kAlert) {
      Json j;
      j["t"] = seconds(r.t);
      j["phase"] = phase_name(task, r.phase);
      j["event"] = event_name(task, r.event);
      j["confidence"] = number(r.confidence);
      alerts.push_back(j);
    } else if (r.kind == RecordKind::kViolation) {
      Json j;
      j["t"] = seconds(r.t);
      j["phase"] = phase_name(task, r.phase);
      j["constraint"] = constraint_name(task, r);
      j["value"] = number(r.value);
      j["limit"] = number(r.limit);
      j["kind"] = r.hard ? "hard" : "soft";
      violations.push_back(j);
    }
  }
  s["transitions"] = transitions;
  s["alerts"] = alerts;
  s["violations"] = violations;
  if (!info.triggers.empty()) {
    Json triggers = Json::array();
    for (const RunInfo::Trigger& t : info.triggers) {
      Json j;
      j["element"] = t.element;
      j["anchor"] = t.anchor;
      j["after_s"] = number(t.after_s);
      j["anchor_t"] = number(t.anchor_t_s);
      j["start_t"] = number(t.anchor_t_s + t.after_s);
      j["started"] = t.started;
      triggers.push_back(j);
    }
    s["triggers"] = triggers;
  }

  Json metrics = Json::object();
  for (const auto& [k, v] : info.metrics) metrics[k] = number(v);
  metrics["records"] = exec.recorder().records().size();
  metrics["records_dropped"] = exec.recorder().dropped();
  s["metrics"] = metrics;

  // the name table of the signal log's phase columns (Task::phases order)
  Json phases = Json::array();
  for (const auto& p : task.phases()) phases.push_back(p->name());
  s["phases"] = phases;
  // every event (the conf.<event> columns' order) with the thresholds its exits use; the
  // built-in binary sources have no preparatory threshold (null)
  Json events = Json::array();
  for (const std::string& name : task.event_names()) {
    Exit x;
    x.event = task.find_event(name);
    Json j;
    j["name"] = name;
    j["preparatory"] = number(x.preparatory());
    j["commitment"] = number(x.commitment());
    events.push_back(j);
  }
  s["events"] = events;
  for (const auto& [k, v] : info.notes) s[k] = v;
  return s.dump(2) + "\n";
}

void write_text_file(const std::string& path, const std::string& text) {
  // a temporary beside the file (the same file system, so the rename is atomic)
  std::string tmp = path + kTemporarySuffix;
  const int fd = ::mkstemp(tmp.data());
  if (fd < 0) throw std::runtime_error(path + ": cannot create: " + std::strerror(errno));
  auto fail = [&](const char* what) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": " + what + ": " + std::strerror(err));
  };
  std::size_t off = 0;
  while (off < text.size()) {
    const ssize_t w = ::write(fd, text.data() + off, text.size() - off);
    if (w < 0) {
      if (errno == EINTR) continue;
      fail("write failed");
    }
    off += static_cast<std::size_t>(w);
  }
  if (::fchmod(fd, 0644) != 0) fail("chmod failed");
  if (::fsync(fd) != 0) fail("write failed");
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": write failed: " + std::strerror(err));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": cannot replace: " + std::strerror(err));
  }
}

const std::vector<std::string>& run_folder_files() {
  static const std::vector<std::string> files = {"summary.json",  "events.jsonl",   "signals.csv",   "signals.h5",
                                                 "session.jsonl", "confidence.png", "transition.png"};
  return files;
}

std::vector<std::string> clear_run_folder(const std::string& dir, const std::vector<std::string>& keep) {
  namespace fs = std::filesystem;
  std::vector<std::string> removed;
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot list: " + ec.message());
  const std::string suffix = std::string(kTemporarySuffix).substr(0, std::strlen(kTemporarySuffix) - 6);
  for (const fs::directory_entry& e : it) {
    const std::string name = e.path().filename().string();
    const auto& own = run_folder_files();
    bool ours = std::find(own.begin(), own.end(), name) != own.end() &&
                std::find(keep.begin(), keep.end(), name) == keep.end();
    // a temporary a killed run left behind: NAME.tmp-XXXXXX
    for (const std::string& f : own)
      if (name.size() == f.size() + suffix.size() + 6 && name.compare(0, f.size() + suffix.size(), f + suffix) == 0)
        ours = true;
    if (!ours || !e.is_regular_file(ec)) continue;
    if (!fs::remove(e.path(), ec) || ec)
      throw std::runtime_error(e.path().string() + ": cannot remove: " + ec.message());
    removed.push_back(name);
  }
  std::sort(removed.begin(), removed.end());
  return removed;
}

}  // namespace dexphase::record

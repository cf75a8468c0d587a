#include "dexphase/record/run_reader.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string_view>

#include "signal_sink.hpp"

namespace dexphase::record {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string read_text(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw RunReadError(path.string() + ": cannot be read");
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

double number_or_nan(const Json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : kNaN;
}

std::string string_or_empty(const Json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}

RunSummary parse_summary(const std::string& text, const std::string& file) {
  Json j;
  try {
    j = Json::parse(text);
  } catch (const Json::parse_error& e) {
    throw RunReadError(file + ": not JSON: " + e.what());
  }
  if (!j.is_object()) throw RunReadError(file + ": expected a JSON object");
  RunSummary s;
  s.outcome = string_or_empty(j, "outcome");
  s.scene = string_or_empty(j, "scene");
  if (const auto p = j.find("phases"); p != j.end()) {
    if (!p->is_array()) throw RunReadError(file + ": phases: expected a list of names");
    for (const Json& n : *p) {
      if (!n.is_string()) throw RunReadError(file + ": phases: expected a list of names");
      s.phases.push_back(n.get<std::string>());
    }
  }
  if (const auto e = j.find("events"); e != j.end()) {
    if (!e->is_array()) throw RunReadError(file + ": events: expected a list of {name, preparatory, commitment}");
    for (const Json& x : *e) {
      if (!x.is_object() || !x.contains("name") || !x["name"].is_string())
        throw RunReadError(file + ": events: expected a list of {name, preparatory, commitment}");
      EventThresholds t;
      t.name = x["name"].get<std::string>();
      // null preparatory: a built-in source that never alerts
      const double prep = number_or_nan(x, "preparatory");
      t.preparatory = std::isnan(prep) ? std::numeric_limits<double>::infinity() : prep;
      const double commit = number_or_nan(x, "commitment");
      if (!std::isnan(commit)) t.commitment = commit;
      s.events.push_back(t);
    }
  }
  if (const auto m = j.find("metrics"); m != j.end() && m->is_object())
    for (const auto& [k, v] : m->items()) s.metrics[k] = v.is_number() ? v.get<double>() : kNaN;
  return s;
}

std::vector<RunRecord> parse_records(const std::string& text, const std::string& file) {
  std::vector<RunRecord> out;
  std::stringstream in(text);
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    if (line.empty()) continue;
    Json j;
    try {
      j = Json::parse(line);
    } catch (const Json::parse_error& e) {
      throw RunReadError(file + ":" + std::to_string(line_no) + ": not JSON: " + e.what());
    }
    if (!j.is_object() || !j.contains("kind") || !j.contains("t") || !j["t"].is_number())
      throw RunReadError(file + ":" + std::to_string(line_no) + ": expected an object with `kind` and `t`");
    RunRecord r;
    r.kind = string_or_empty(j, "kind");
    r.t = j["t"].get<double>();
    r.event = string_or_empty(j, "event");
    r.confidence = number_or_nan(j, "confidence");
    r.phase = string_or_empty(j, "phase");
    r.to = string_or_empty(j, "to");
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace

std::optional<double> parse_number(const std::string& text) {
  const char* b = text.data();
  const char* e = b + text.size();
  if (b != e && *b == '+') ++b;  // from_chars takes no leading '+'
  double v = 0.0;
  const auto [end, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || end != e || b == e) return std::nullopt;
  return v;
}

Signals Signals::parse(const std::string& text, const std::string& file) {
  Signals s;
  s.file_ = file;
  std::size_t pos = 0;
  int line_no = 0;
  // the next line, without its newline; false at the end or on a last line with no newline
  auto next_line = [&](std::string_view& line) {
    if (pos >= text.size()) return false;
    const std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) return false;
    line = std::string_view(text).substr(pos, nl - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = nl + 1;
    ++line_no;
    return true;
  };
  auto fields = [](std::string_view line, auto&& f) {
    std::size_t start = 0;
    for (;;) {
      const std::size_t comma = line.find(',', start);
      f(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
  };

  std::string_view line;
  if (!next_line(line) || line.empty()) throw RunReadError(file + ":1: expected a header line of column names");
  fields(line, [&](std::string_view name) {
    const std::string n(name);
    if (n.empty()) throw RunReadError(file + ":1: an empty column name");
    if (!s.index_.emplace(n, static_cast<int>(s.names_.size())).second)
      throw RunReadError(file + ":1: column `" + n + "` appears twice");
    s.names_.push_back(n);
  });
  s.data_.resize(s.names_.size());

  std::string cell;
  while (next_line(line)) {
    if (line.empty()) continue;
    std::size_t c = 0;
    fields(line, [&](std::string_view f) {
      if (c >= s.names_.size()) {
        ++c;
        return;
      }
      cell.assign(f);
      const std::optional<double> v = parse_number(cell);
      if (!v)
        throw RunReadError(file + ":" + std::to_string(line_no) + ": column `" + s.names_[c] + "`: expected a number, got `" +
                           cell + "`");
      s.data_[c].push_back(*v);
      ++c;
    });
    if (c != s.names_.size())
      throw RunReadError(file + ":" + std::to_string(line_no) + ": " + std::to_string(c) + " values, the header has " +
                         std::to_string(s.names_.size()) + " columns");
    ++s.rows_;
  }
  return s;
}

int Signals::column(const std::string& name) const {
  const auto it = index_.find(name);
  return it == index_.end() ? -1 : it->second;
}

const std::vector<double>& Signals::at(const std::string& name) const {
  const int c = column(name);
  if (c < 0) throw RunReadError(file_ + ": no column `" + name + "`");
  return data_[static_cast<std::size_t>(c)];
}

const EventThresholds* RunSummary::event(const std::string& name) const {
  for (const EventThresholds& e : events)
    if (e.name == name) return &e;
  return nullptr;
}

std::optional<double> RunSummary::metric(const std::string& name) const {
  const auto it = metrics.find(name);
  if (it == metrics.end() || std::isnan(it->second)) return std::nullopt;
  return it->second;
}

std::string Run::phase_name(int i) const {
  if (i < 0) return "";
  if (i < static_cast<int>(summary.phases.size())) return summary.phases[static_cast<std::size_t>(i)];
  return "#" + std::to_string(i);
}

std::vector<PhaseSegment> Run::phase_segments(const std::string& column) const {
  const std::vector<double>& t = signals.at("t");
  const std::vector<double>& p = signals.at(column);
  std::vector<PhaseSegment> out;
  for (std::size_t r = 0; r < p.size(); ++r) {
    const int phase = std::isfinite(p[r]) ? static_cast<int>(p[r]) : -1;
    if (!out.empty() && out.back().phase == phase) {
      out.back().t1 = t[r];
      continue;
    }
    if (!out.empty()) out.back().t1 = t[r];
    out.push_back({t[r], t[r], phase});
  }
  return out;
}

std::vector<std::string> Run::phase_columns() const {
  std::vector<std::string> out;
  for (const std::string& n : signals.names())
    if (n == "phase" || n.rfind("phase.", 0) == 0) out.push_back(n);
  return out;
}

std::optional<Transition> Run::find_transition(const std::string& phase) const {
  if (phase.empty()) {
    const auto commit = summary.metric("figure5.commit_t");
    if (commit) {
      Transition tr;
      tr.from_metrics = true;
      tr.commit_t = commit;
      tr.alert_t = summary.metric("figure5.alert_t");
      tr.startup_end_t = summary.metric("figure5.startup_end_t");
      // the commit record at that time names the phase and the event
      for (const RunRecord& r : records)
        if (r.kind == "commit" && std::abs(r.t - *commit) < 1e-9) {
          tr.phase = r.to;
          tr.event = r.event;
        }
      return tr;
    }
  }

  std::string target = phase;
  if (target.empty()) {
    // the phase of the first startup_end after the last alert
    const RunRecord* last_alert = nullptr;
    for (const RunRecord& r : records)
      if (r.kind == "alert") last_alert = &r;
    if (!last_alert) return std::nullopt;
    for (const RunRecord& r : records)
      if (r.kind == "startup_end" && r.t >= last_alert->t) {
        target = r.phase;
        break;
      }
    if (target.empty()) return std::nullopt;
  }

  const RunRecord* commit = nullptr;
  for (const RunRecord& r : records)
    if (r.kind == "commit" && r.to == target) commit = &r;
  if (!commit) return std::nullopt;
  Transition tr;
  tr.phase = target;
  tr.event = commit->event;
  tr.commit_t = commit->t;
  const RunRecord* alert = nullptr;
  const RunRecord* alert_same_phase = nullptr;
  for (const RunRecord& r : records) {
    if (r.kind != "alert" || r.t > commit->t) continue;
    alert = &r;
    if (r.phase == commit->phase) alert_same_phase = &r;
  }
  if (alert_same_phase) alert = alert_same_phase;
  if (alert) tr.alert_t = alert->t;
  for (const RunRecord& r : records)
    if (r.kind == "startup_end" && r.phase == target && r.t >= commit->t) {
      tr.startup_end_t = r.t;
      break;
    }
  return tr;
}

Signals Signals::read_h5(const std::string& file) {
  Signals s;
  s.file_ = file;
  try {
    detail::read_h5_table(file, s.names_, s.data_);
  } catch (const std::runtime_error& e) {
    throw RunReadError(e.what());
  }
  for (std::size_t i = 0; i < s.names_.size(); ++i)
    if (!s.index_.emplace(s.names_[i], static_cast<int>(i)).second)
      throw RunReadError(file + ": column `" + s.names_[i] + "` twice");
  s.rows_ = s.data_.empty() ? 0 : s.data_.front().size();
  return s;
}

Run read_run(const std::string& dir) {
  const fs::path d(dir);
  std::error_code ec;
  if (!fs::is_directory(d, ec)) throw RunReadError(dir + ": no such run directory");
  const fs::path csv = d / "signals.csv", h5 = d / "signals.h5";
  const bool is_h5 = !fs::exists(csv, ec) && fs::exists(h5, ec);
  if (!is_h5 && !fs::exists(csv, ec))
    throw RunReadError(csv.string() + ": not found, nor signals.h5 (is " + dir +
                       " a `dexphase run` folder? A run with `--signals none` has no signals to read)");
  Run run;
  run.dir = dir;
  run.signals = is_h5 ? Signals::read_h5(h5.string()) : Signals::parse(read_text(csv), csv.string());
  const std::string file = is_h5 ? h5.string() : csv.string() + ":1";
  if (!run.signals.has("t")) throw RunReadError(file + ": no column `t`");
  const fs::path summary = d / "summary.json";
  if (fs::exists(summary, ec)) {
    run.summary = parse_summary(read_text(summary), summary.string());
    run.has_summary = true;
  }
  const fs::path events = d / "events.jsonl";
  if (fs::exists(events, ec)) {
    run.records = parse_records(read_text(events), events.string());
    run.has_events = true;
  }
  return run;
}

}  // namespace dexphase::record

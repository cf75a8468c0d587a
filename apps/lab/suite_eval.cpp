#include "lab/suite_eval.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "dexphase/control/spec/yaml_reader.hpp"

namespace dexphase::apps {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string at(double t) { return "t = " + num(t) + " s"; }

double number_of(const json& j, double def = std::numeric_limits<double>::quiet_NaN()) {
  return j.is_number() ? j.get<double>() : def;
}
std::string string_of(const json& j) { return j.is_string() ? j.get<std::string>() : std::string(); }

std::string join(const std::vector<std::string>& v, const std::string& sep = ", ") {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

// The columns of signals.csv that the checks need, as numbers per row.
struct Signals {
  std::vector<std::string> header;
  std::map<std::string, std::vector<double>> columns;
  std::string error;
};

Signals read_signals(const std::string& file, const std::set<std::string>& wanted, bool phase_columns) {
  Signals s;
  std::ifstream in(file);
  if (!in) {
    s.error = "cannot read " + file;
    return s;
  }
  std::string line;
  if (!std::getline(in, line)) {
    s.error = file + " is empty";
    return s;
  }
  {
    std::stringstream ss(line);
    std::string name;
    while (std::getline(ss, name, ',')) s.header.push_back(name);
  }
  std::vector<int> keep;  // header index -> kept
  std::vector<std::vector<double>*> dest;
  for (std::size_t i = 0; i < s.header.size(); ++i) {
    const std::string& h = s.header[i];
    if (h == "t" || wanted.count(h) || (phase_columns && (h == "phase" || h.rfind("phase.", 0) == 0))) {
      keep.push_back(static_cast<int>(i));
      dest.push_back(&s.columns[h]);
    }
  }
  std::vector<double> row(s.header.size());
  while (std::getline(in, line)) {
    const char* p = line.c_str();
    std::size_t n = 0;
    while (*p && n < row.size()) {
      char* end = nullptr;
      row[n++] = std::strtod(p, &end);
      p = end;
      if (*p == ',') ++p;
      else break;
    }
    if (n != row.size()) continue;  // a row cut short
    for (std::size_t k = 0; k < keep.size(); ++k) dest[k]->push_back(row[static_cast<std::size_t>(keep[k])]);
  }
  return s;
}

// The stat of a column over a window, and where its extreme was.
struct Stat {
  double value = std::numeric_limits<double>::quiet_NaN();
  double t = std::numeric_limits<double>::quiet_NaN();
  std::size_t rows = 0;
};

Stat compute(const std::vector<double>& t, const std::vector<double>& x, const SignalExpect& e) {
  Stat s;
  double sum = 0.0;
  for (std::size_t i = 0; i < x.size() && i < t.size(); ++i) {
    if (t[i] < e.from_s || (e.to_s && t[i] > *e.to_s)) continue;
    const double v = e.stat == "abs_max" ? std::fabs(x[i]) : x[i];
    ++s.rows;
    if (std::isnan(v)) {  // a NaN fails every bound: report it
      s.value = v;
      s.t = t[i];
      break;
    }
    const bool first = s.rows == 1;
    if (e.stat == "max" || e.stat == "abs_max" || e.stat == "reaches") {
      if (first || v > s.value) s.value = v, s.t = t[i];
    } else if (e.stat == "min") {
      if (first || v < s.value) s.value = v, s.t = t[i];
    } else if (e.stat == "final") {
      s.value = v, s.t = t[i];
    } else {  // mean
      sum += v;
      s.value = sum / static_cast<double>(s.rows);
    }
  }
  return s;
}

std::string window(const SignalExpect& e) {
  if (e.from_s == 0.0 && !e.to_s) return "";
  return " over t in [" + num(e.from_s) + ", " + (e.to_s ? num(*e.to_s) : std::string("end")) + "] s";
}

std::string bound_text(const Bound& b) {
  if (b.min && b.max) return "in [" + num(*b.min) + ", " + num(*b.max) + "]";
  if (b.min) return ">= " + num(*b.min);
  return "<= " + num(*b.max);
}

bool within(const Bound& b, double v) {
  if (std::isnan(v)) return false;
  return (!b.min || v >= *b.min) && (!b.max || v <= *b.max);
}

std::string transition_text(const json& tr) {
  return at(number_of(tr["t"])) + " " + string_of(tr["from"]) + " -(" + string_of(tr["event"]) + ")-> " +
         string_of(tr["to"]);
}

std::string transitions_text(const json& trs) {
  std::vector<std::string> v;
  for (const json& tr : trs) v.push_back(transition_text(tr));
  return v.empty() ? "no commits" : "commits: " + join(v, "; ");
}

std::string violation_text(const json& v) {
  return string_of(v["constraint"]) + " " + string_of(v["kind"]) + " in " + string_of(v["phase"]) + " at " +
         at(number_of(v["t"])) + ": value " + num(number_of(v["value"])) + ", limit " + num(number_of(v["limit"]));
}

}  // namespace

std::vector<Check> evaluate_case(const SuiteCase& c, const std::string& run_dir) {
  std::vector<Check> checks;
  const Expectations& e = c.expect;
  auto add = [&](std::string what, bool ok, std::string detail, const std::string& where) {
    checks.push_back({std::move(what), ok, std::move(detail), where});
  };

  // summary.json (and the phase columns of signals.csv for `entered`)
  json summary;
  {
    std::ifstream in(fs::path(run_dir) / "summary.json");
    try {
      if (!in) throw std::runtime_error("missing");
      in >> summary;
    } catch (const std::exception&) {
      add("summary.json", false, "no readable summary.json in the run folder (the run did not finish)", c.where);
      return checks;
    }
  }
  const json& transitions = summary["transitions"];
  const json& violations = summary["violations"];

  std::set<std::string> wanted;
  for (const SignalExpect& s : e.signals) wanted.insert(s.column);
  const bool need_phases = !e.entered.empty() || !e.never_entered.empty();
  Signals sig;
  if (!wanted.empty() || need_phases) sig = read_signals((fs::path(run_dir) / "signals.csv").string(), wanted, need_phases);
  // a case run against a plant (--backend dds|can): the controller has no ground truth, the
  // plant's world wrote it (plant_truth.csv, a row per step, lockstep: row k is tick k)
  const fs::path truth_file = fs::path(run_dir) / kPlantTruthFile;
  if (sig.error.empty() && fs::exists(truth_file)) {
    std::set<std::string> missing;
    for (const std::string& w : wanted)
      if (!sig.columns.count(w)) missing.insert(w);
    Signals truth = read_signals(truth_file.string(), missing, false);
    if (!truth.error.empty()) {
      sig.error = truth.error;
    } else {
      const std::vector<double>& t = sig.columns["t"];
      const std::vector<double>& tp = truth.columns["t"];
      for (std::size_t i = 0; i < std::min(t.size(), tp.size()); ++i)
        if (std::fabs(t[i] - tp[i]) > 1e-6) {
          sig.error = std::string(kPlantTruthFile) + " row " + std::to_string(i + 1) + " is the plant's step at t = " +
                      num(tp[i]) + " s, signals.csv's row the tick at t = " + num(t[i]) +
                      " s: not a lockstep session";
          break;
        }
      for (const std::string& h : truth.header)
        if (h != "t") sig.header.push_back(h);
      for (auto& [name, col] : truth.columns) {
        if (name == "t") continue;
        if (col.size() > t.size()) col.resize(t.size());
        sig.columns[name] = std::move(col);
      }
    }
  }

  if (!e.outcome.empty()) {
    const std::string got = string_of(summary["outcome"]);
    std::string detail = "expected " + e.outcome + ", got " + got;
    if (!string_of(summary["reason"]).empty()) detail += " (" + string_of(summary["reason"]) + ")";
    if (!string_of(summary["fault"]).empty()) detail += " (fault: " + string_of(summary["fault"]) + ")";
    add("outcome: " + e.outcome, got == e.outcome, detail + "; " + transitions_text(transitions), e.where);
  }
  if (!e.task_outcome.empty()) {
    const std::string got = summary["task_outcome"].is_string() ? string_of(summary["task_outcome"]) : "none";
    add("task_outcome: " + e.task_outcome, got == e.task_outcome, "expected " + e.task_outcome + ", got " + got,
        e.where);
  }

  // phases entered: targets and sources of commits, and every phase the signals show active
  if (need_phases) {
    std::map<std::string, double> first;  // phase -> first time seen
    auto see = [&](const std::string& p, double t) {
      if (p.empty() || p.rfind("outcome:", 0) == 0) return;
      auto it = first.find(p);
      if (it == first.end() || t < it->second) first[p] = t;
    };
    for (const json& tr : transitions) {
      see(string_of(tr["to"]), number_of(tr["t"]));
      see(string_of(tr["from"]), number_of(tr["t"]));  // active until then; the signals say since when
    }
    const json& names = summary["phases"];
    const std::vector<double>& t = sig.columns["t"];
    for (const auto& [col, values] : sig.columns) {
      if (col != "phase" && col.rfind("phase.", 0) != 0) continue;
      for (std::size_t i = 0; i < values.size() && i < t.size(); ++i) {
        const int k = static_cast<int>(values[i]);
        if (k >= 0 && k < static_cast<int>(names.size())) see(string_of(names[static_cast<std::size_t>(k)]), t[i]);
      }
    }
    std::vector<std::string> seen;
    for (const auto& [p, t0] : first) seen.push_back(p);
    for (const std::string& p : e.entered) {
      auto it = first.find(p);
      add("entered: " + p, it != first.end(),
          it != first.end() ? "entered at " + at(it->second) : "never entered; entered: " + join(seen), e.where);
    }
    for (const std::string& p : e.never_entered) {
      auto it = first.find(p);
      std::string detail = "not entered";
      if (it != first.end()) {
        detail = "entered at " + at(it->second);
        for (const json& tr : transitions)
          if (string_of(tr["to"]) == p) {
            detail = "entered: " + transition_text(tr);
            break;
          }
      }
      add("never_entered: " + p, it == first.end(), detail, e.where);
    }
  }

  for (const CommitExpect& ce : e.commits) {
    std::string what = "commits: " + ce.event;
    if (!ce.from.empty()) what += " from " + ce.from;
    if (!ce.to.empty()) what += " to " + ce.to;
    if (ce.after_s > 0.0) what += " after " + num(ce.after_s) + " s";
    if (ce.within_s) what += " within " + num(*ce.within_s) + " s";
    const json* hit = nullptr;
    const json* late = nullptr;
    for (const json& tr : transitions) {
      if (string_of(tr["event"]) != ce.event) continue;
      if (!ce.from.empty() && string_of(tr["from"]) != ce.from) continue;
      if (!ce.to.empty() && string_of(tr["to"]) != ce.to) continue;
      const double t = number_of(tr["t"]);
      if (t < ce.after_s || (ce.within_s && t > *ce.within_s)) {
        if (!late) late = &tr;
        continue;
      }
      hit = &tr;
      break;
    }
    std::string detail = hit ? transition_text(*hit)
                             : late ? "committed outside the window: " + transition_text(*late)
                                    : "did not commit; " + transitions_text(transitions);
    add(what, hit != nullptr, detail, ce.where);
  }
  for (const std::string& ev : e.never_commits) {
    const json* hit = nullptr;
    for (const json& tr : transitions)
      if (string_of(tr["event"]) == ev) {
        hit = &tr;
        break;
      }
    add("never_commits: " + ev, hit == nullptr, hit ? "committed: " + transition_text(*hit) : "did not commit",
        e.where);
  }

  auto matches = [](const ViolationExpect& ve, const json& v) {
    return string_of(v["constraint"]) == ve.constraint && (ve.kind.empty() || string_of(v["kind"]) == ve.kind) &&
           (ve.phase.empty() || string_of(v["phase"]) == ve.phase);
  };
  auto vwhat = [](const char* key, const ViolationExpect& ve) {
    std::string w = std::string(key) + ": " + ve.constraint;
    if (!ve.kind.empty()) w += " (" + ve.kind + ")";
    if (!ve.phase.empty()) w += " in " + ve.phase;
    return w;
  };
  for (const ViolationExpect& ve : e.violated) {
    std::string what = vwhat("violated", ve);
    if (ve.within_s) what += " within " + num(*ve.within_s) + " s";
    if (ve.limit) what += " at limit " + num(*ve.limit);
    const json* hit = nullptr;
    std::string detail;
    for (const json& v : violations) {
      if (!matches(ve, v)) continue;
      if (ve.within_s && number_of(v["t"]) > *ve.within_s) {
        if (detail.empty()) detail = "recorded too late: " + violation_text(v);
        continue;
      }
      const double limit = number_of(v["limit"]);
      if (ve.limit && !(std::fabs(limit - *ve.limit) <= 1e-9 * std::max(1.0, std::fabs(*ve.limit)))) {
        if (detail.empty()) detail = "recorded with another limit: " + violation_text(v);
        continue;
      }
      hit = &v;
      break;
    }
    if (hit) {
      detail = "recorded: " + violation_text(*hit);
    } else if (detail.empty()) {
      std::vector<std::string> all;
      for (const json& v : violations) all.push_back(violation_text(v));
      detail = "not recorded; violations: " + (all.empty() ? std::string("none") : join(all, "; "));
    }
    add(what, hit != nullptr, detail, ve.where);
  }
  for (const ViolationExpect& ve : e.never_violated) {
    const json* hit = nullptr;
    for (const json& v : violations)
      if (matches(ve, v)) {
        hit = &v;
        break;
      }
    add(vwhat("never_violated", ve), hit == nullptr, hit ? "recorded: " + violation_text(*hit) : "not recorded",
        ve.where);
  }

  for (const SignalExpect& se : e.signals) {
    const std::string what = "signals." + se.column + "." +
                             (se.stat == "max" || se.stat == "min" || se.stat == "abs_max" || se.stat == "reaches"
                                  ? se.stat
                                  : se.stat + (se.bound.min ? "_min" : "_max")) +
                             " " + bound_text(se.bound) + window(se);
    if (!sig.error.empty()) {
      add(what, false, sig.error, se.where);
      continue;
    }
    auto col = sig.columns.find(se.column);
    if (col == sig.columns.end()) {
      add(what, false,
          "signals.csv has no column `" + se.column + "`; nearest: " +
              join(control::nearest(se.column, sig.header, 3)),
          se.where);
      continue;
    }
    const Stat s = compute(sig.columns["t"], col->second, se);
    std::string detail;
    if (s.rows == 0) {
      detail = "no rows in the window";
    } else {
      detail = (se.stat == "abs_max"   ? "max |" + se.column + "|"
                : se.stat == "reaches" ? "max " + se.column
                                       : se.stat + " " + se.column) +
               " = " + num(s.value);
      if (se.stat != "mean") detail += " at " + at(s.t);
      detail += within(se.bound, s.value) ? ", " : ", not ";
      detail += bound_text(se.bound);
    }
    add(what, s.rows > 0 && within(se.bound, s.value), detail, se.where);
  }

  for (const MetricExpect& me : e.metrics) {
    const json& m = summary["metrics"];
    const std::string what = "metrics." + me.metric + " " + bound_text(me.bound);
    if (!m.is_object() || !m.contains(me.metric)) {
      std::vector<std::string> keys;
      if (m.is_object())
        for (auto it = m.begin(); it != m.end(); ++it) keys.push_back(it.key());
      add(what, false, "summary.json has no metric `" + me.metric + "`; nearest: " +
                           join(control::nearest(me.metric, keys, 3)),
          me.where);
      continue;
    }
    const double v = number_of(m[me.metric]);
    add(what, within(me.bound, v), me.metric + " = " + num(v), me.where);
  }

  if (e.max_transitions) {
    const int n = static_cast<int>(transitions.size());
    add("max_transitions: " + std::to_string(*e.max_transitions), n <= *e.max_transitions,
        std::to_string(n) + " commits; " + transitions_text(transitions), e.where);
  }
  return checks;
}

bool write_case_checks(const std::string& run_dir, const std::vector<Check>& checks) {
  nlohmann::ordered_json j = nlohmann::ordered_json::array();
  for (const Check& k : checks)
    j.push_back({{"expectation", k.expectation}, {"ok", k.ok}, {"detail", k.detail}, {"where", k.where}});
  const fs::path file = fs::path(run_dir) / kCaseChecksFile;
  const fs::path tmp = fs::path(run_dir) / (std::string(kCaseChecksFile) + ".tmp");
  {
    std::ofstream f(tmp);
    f << j.dump(1) << "\n";
    if (!f.flush()) return false;
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  return !ec;
}

std::optional<std::vector<Check>> read_case_checks(const std::string& run_dir) {
  std::ifstream f(fs::path(run_dir) / kCaseChecksFile);
  if (!f) return std::nullopt;
  const nlohmann::json j = nlohmann::json::parse(f, nullptr, /*allow_exceptions=*/false);
  if (!j.is_array()) return std::nullopt;
  std::vector<Check> checks;
  for (const nlohmann::json& k : j) {
    if (!k.is_object() || !k.contains("expectation") || !k["expectation"].is_string() || !k.contains("ok") ||
        !k["ok"].is_boolean() || !k.contains("detail") || !k["detail"].is_string() || !k.contains("where") ||
        !k["where"].is_string())
      return std::nullopt;
    checks.push_back({k["expectation"].get<std::string>(), k["ok"].get<bool>(), k["detail"].get<std::string>(),
                      k["where"].get<std::string>()});
  }
  return checks;
}

}  // namespace dexphase::apps

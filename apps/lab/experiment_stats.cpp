#include "lab/experiment.hpp"

#include <algorithm>
#include <cmath>

namespace dexphase::apps::experiment {

using nlohmann::json;

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json stats(std::vector<double> v) {
  json j;
  j["n"] = v.size();
  if (v.empty()) {
    j["median"] = j["mean"] = j["min"] = j["max"] = nullptr;
    return j;
  }
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  j["median"] = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  double sum = 0.0;
  for (double x : v) sum += x;
  j["mean"] = sum / static_cast<double>(n);
  j["min"] = v.front();
  j["max"] = v.back();
  return j;
}

json run_json(const RunResult& r) {
  json j;
  j["event"] = r.spec.event;
  j["variant"] = r.spec.variant.empty() ? json(nullptr) : json(r.spec.variant);
  j["speed_m_per_s"] = r.spec.speed;
  j["object"] = r.spec.object;
  j["seed"] = r.spec.seed;
  j["committed"] = r.committed.empty() ? json(nullptr) : json(r.committed);
  const double t0 = r.true_t - kLead;  // the measured window's start
  j["commit_t"] = r.committed.empty() ? json(nullptr) : number_or_null(r.commit_sim_t - t0);
  const bool has_latency = !r.committed.empty() && r.spec.event != kNone && r.ok;
  j["latency_s"] = has_latency ? number_or_null(r.commit_sim_t - r.true_t) : json(nullptr);
  j["true_t_s"] = number_or_null(r.true_t);
  j["commit_sim_t_s"] = number_or_null(r.commit_sim_t);
  j["alerts"] = r.alerts;
  j["ok"] = r.ok;
  if (!r.ok) j["error"] = r.error;
  return j;
}

int Tally::count(const std::string& true_event, const std::string& committed) const {
  const auto row = counts.find(true_event);
  if (row == counts.end()) return 0;
  const auto c = row->second.find(committed);
  return c == row->second.end() ? 0 : c->second;
}

Tally tally(const std::vector<RunResult>& results) {
  Tally t;
  for (const RunResult& r : results) {
    t.counts[r.spec.event][r.committed.empty() ? kNone : r.committed] += 1;
    const bool has_latency = !r.committed.empty() && r.spec.event != kNone && r.ok;
    if (has_latency && r.committed == r.spec.event) t.latencies[r.spec.event].push_back(r.commit_sim_t - r.true_t);
  }
  return t;
}

json confusion_json(const Tally& t, const std::vector<std::string>& cases) {
  json confusion = json::object();
  for (const std::string& ev : cases) {
    json row;
    json committed = json::object();
    for (const std::string& c : cases) committed[c] = t.count(ev, c);
    row["committed"] = committed;
    int runs = 0;
    if (const auto it = t.counts.find(ev); it != t.counts.end())
      for (const auto& kv : it->second) runs += kv.second;
    row["runs"] = runs;
    row["correct"] = t.count(ev, ev);
    if (ev != kNone) {
      const auto l = t.latencies.find(ev);
      row["latency_s"] = stats(l == t.latencies.end() ? std::vector<double>{} : l->second);
    }
    confusion[ev] = row;
  }
  return confusion;
}

}  // namespace dexphase::apps::experiment

#include <algorithm>
#include <exception>

#include "lab/experiment.hpp"

namespace dexphase::apps::experiment {

namespace fs = std::filesystem;
using nlohmann::json;

std::optional<Thresholds> load_thresholds(const Figure4Args& args, double speed, const std::string& object,
                                          std::string& error) {
  auto scene = load(args.scene, base_overrides(args, RunSpec{kNone, speed, object, 1, ""}), error);
  if (!scene) return std::nullopt;
  Thresholds thresholds;
  for (const control::EventSpec& e : scene->spec.task.events) thresholds[e.name] = {e.preparatory, e.commitment};
  for (const std::string& e : kEvents)
    if (!thresholds.count(e)) {
      error = "dexphase experiment figure4: error: " + args.scene + ": the task has no event `" + e + "`\n";
      return std::nullopt;
    }
  return thresholds;
}

std::vector<RunResult> run_matrix(const Figure4Args& args, const Matrix& m,
                                  const std::map<std::string, CarryStart>& starts, const fs::path& out,
                                  const std::atomic<bool>& stop, const std::function<void(const RunResult&)>& done) {
  std::vector<RunResult> results;
  for (const Case& kase : m.runs)
    for (double v : m.speeds)
      for (const std::string& o : m.objects)
        for (int seed = 1; seed <= args.seeds && !stop.load(); ++seed) {
          RunSpec r{kase.event, v, o, seed, kase.variant};
          RunResult res;
          try {
            res = run_one(args, r, starts.at(o), out);
          } catch (const std::exception& e) {
            res.spec = r;
            res.error = e.what();
          }
          if (res.interrupted) break;
          done(res);
          results.push_back(std::move(res));
        }
  return results;
}

json results_json(const Figure4Args& args, const Matrix& m, const std::vector<RunResult>& results, double wall_s,
                  bool interrupted) {
  json runs = json::array();
  for (const RunResult& r : results) runs.push_back(run_json(r));
  json doc;
  doc["experiment"] = "figure4";
  doc["outcome"] = interrupted ? "interrupted" : "complete";
  doc["scene"] = args.scene;
  doc["events"] = kEvents;
  doc["speeds_m_per_s"] = m.speeds;
  doc["objects"] = m.objects;
  doc["seeds"] = args.seeds;
  doc["world_model"] = args.world_model;
  doc["variants"] = json::array();
  for (const Case& c : m.runs)
    if (!c.variant.empty()) doc["variants"].push_back({{"event", c.event}, {"variant", c.variant}});
  doc["window"] = {{"event_at_s", kLead}, {"length_s", kLead + kTail}};
  doc["thresholds"] = json::object();
  for (const std::string& e : kEvents)
    doc["thresholds"][e] = {{"preparatory", m.thresholds.at(e).first}, {"commitment", m.thresholds.at(e).second}};
  doc["wall_time_s"] = wall_s;
  doc["runs"] = runs;
  doc["confusion"] = confusion_json(tally(results), m.cases);
  return doc;
}

bool plot_matrix(const fs::path& out, const Matrix& m, const std::vector<RunResult>& results, std::string& error) {
  // per (object, speed), the first seed's run of each true event
  for (const std::string& o : m.objects)
    for (double v : m.speeds) {
      std::vector<const RunResult*> panels;
      for (const std::string& ev : m.cases)
        for (const RunResult& r : results)
          if (r.ok && r.spec.event == ev && r.spec.variant.empty() && r.spec.object == o && r.spec.speed == v &&
              r.spec.seed == 1)
            panels.push_back(&r);
      if (panels.empty()) continue;
      if (!plot(out, "figure4_" + o + "_" + num(v), panels, m.thresholds, error)) return false;
    }
  const std::string o = std::find(m.objects.begin(), m.objects.end(), "hard") != m.objects.end() ? "hard" : m.objects[0];
  const double v = m.speeds[m.speeds.size() / 2];
  std::error_code copy_ec;
  fs::copy_file(out / ("figure4_" + o + "_" + num(v) + ".png"), out / "figure4.png",
                fs::copy_options::overwrite_existing, copy_ec);
  return true;
}

}  // namespace dexphase::apps::experiment

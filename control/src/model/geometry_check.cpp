#include "dexphase/control/model/geometry_check.hpp"

#include <functional>

#include "dexphase/control/model/geometry.hpp"
#include "dexphase/control/spec/yaml_reader.hpp"

namespace dexphase::control {
namespace {

constexpr const char* kClearanceType = "link_clearance";

// every plugin of the task that reads the geometry, with where its element was written
// (the feature's or constraint's own location, which the loader also sets for --set)
void for_each_geometry_part(const TaskSpec& task, const std::function<void(const PluginSpec&, const SourceLoc&)>& f) {
  for (const FeatureSpec& x : task.features)
    if (x.impl.type == kClearanceType) f(x.impl, x.loc);
  for (const PhaseSpec& p : task.phases)
    for (const ConstraintSpec& c : p.constraints)
      if (c.impl.type == kClearanceType) f(c.impl, c.loc);
}

}  // namespace

bool task_uses_geometry(const TaskSpec& task) {
  bool used = false;
  for_each_geometry_part(task, [&](const PluginSpec&, const SourceLoc&) { used = true; });
  return used;
}

void check_geometry_names(const SceneSpec& scene, Diagnostics& d) {
  std::vector<std::string> names;
  for (const ObstacleSpec& o : scene.obstacles) names.push_back(o.name);
  if (scene.table.present) names.push_back(Geometry::kTableName);
  std::string known;
  for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
  for_each_geometry_part(scene.task, [&](const PluginSpec& p, const SourceLoc& at) {
    if (!p.params.IsMap() || !p.params["obstacle"].IsScalar()) return;
    const std::string name = p.params["obstacle"].as<std::string>();
    for (const std::string& n : names)
      if (n == name) return;
    d.error(loc_of(p.params["obstacle"], at.file), p.path + ".obstacle",
            "unknown obstacle `" + name + "`; " +
                (known.empty() ? std::string("the scene has no obstacles") : "the scene's obstacles are " + known));
  });
}

}  // namespace dexphase::control

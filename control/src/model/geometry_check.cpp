#include "dexphase/control/model/geometry_check.hpp"

#include <functional>

#include "dexphase/control/core/registry.hpp"
#include "dexphase/control/model/geometry.hpp"
#include "dexphase/control/spec/yaml_reader.hpp"

namespace dexphase::control {
namespace {

template <class Type>
bool reads_geometry(const Type* t) {
  return t && t->manifest && t->manifest->reads_geometry;
}

// every plugin of the task that reads the geometry (its type's manifest says so), with
// where its element was written (the feature's or constraint's own location, which the
// loader also sets for --set)
void for_each_geometry_part(const TaskSpec& task, const Registry& registry,
                            const std::function<void(const PluginSpec&, const SourceLoc&)>& f) {
  for (const FeatureSpec& x : task.features)
    if (reads_geometry(registry.feature(x.impl.type))) f(x.impl, x.loc);
  for (const PhaseSpec& p : task.phases)
    for (const ConstraintSpec& c : p.constraints)
      if (reads_geometry(registry.constraint(c.impl.type))) f(c.impl, c.loc);
}

}  // namespace

bool task_uses_geometry(const TaskSpec& task) { return task_uses_geometry(task, Registry::builtin()); }

bool task_uses_geometry(const TaskSpec& task, const Registry& registry) {
  bool used = false;
  for_each_geometry_part(task, registry, [&](const PluginSpec&, const SourceLoc&) { used = true; });
  return used;
}

void check_geometry_names(const SceneSpec& scene, Diagnostics& d) { check_geometry_names(scene, Registry::builtin(), d); }

void check_geometry_names(const SceneSpec& scene, const Registry& registry, Diagnostics& d) {
  // the names the controller's world model holds (an obstacle it does not know is not there)
  const WorldModel model = world_model(scene);
  std::vector<std::string> names;
  for (const ObstacleSpec& o : model.obstacles) names.push_back(o.name);
  if (model.table.present) names.push_back(Geometry::kTableName);
  std::string known;
  for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
  for_each_geometry_part(scene.task, registry, [&](const PluginSpec& p, const SourceLoc& at) {
    if (!p.params.IsMap() || !p.params["obstacle"].IsScalar()) return;
    const std::string name = p.params["obstacle"].as<std::string>();
    for (const std::string& n : names)
      if (n == name) return;
    bool in_scene = name == Geometry::kTableName && scene.table.present;
    for (const ObstacleSpec& o : scene.obstacles) in_scene = in_scene || o.name == name;
    if (in_scene) {
      d.error(loc_of(p.params["obstacle"], at.file), p.path + ".obstacle",
              "obstacle `" + name + "` is `model: unknown`: the controller's world model does not hold it, so "
              "nothing the controller computes can measure a distance to it; " +
                  (known.empty() ? std::string("the model holds no obstacles") : "the model holds " + known));
      return;
    }
    d.error(loc_of(p.params["obstacle"], at.file), p.path + ".obstacle",
            "unknown obstacle `" + name + "`; " +
                (known.empty() ? std::string("the scene has no obstacles") : "the scene's obstacles are " + known));
  });
}

}  // namespace dexphase::control

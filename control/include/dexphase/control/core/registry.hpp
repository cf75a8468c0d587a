// The registry of plugin types a task file may name: features, control laws,
// trajectories, alert and startup actions, and constraint types. `Registry::builtin()`
// holds dexphase's own; a user copies it and adds types of their own.
//
// A factory reads its params with a YamlReader (so errors carry file:line:col and the
// element path) and returns nullptr after adding diagnostics when the params are bad.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "dexphase/control/spec/diagnostics.hpp"
#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/control/core/plugins.hpp"
#include "dexphase/control/spec/task_spec.hpp"
#include "dexphase/control/spec/yaml_reader.hpp"

namespace dexphase::control {

// What a factory may know while it builds: the hand, the phase (for laws, trajectories,
// actions and constraints; null for features) and the fingers it owns, and the rates.
struct BuildContext {
  explicit BuildContext(const HandModel& h) : hand(h) {}
  const HandModel& hand;
  const PhaseSpec* phase = nullptr;
  std::vector<int> fingers;        // finger indices owned by the phase
  std::vector<int> dofs;           // their joints' q indices, palm to tip, finger by finger
  double control_period_s = 1e-3;
  int law_motion_size = 0;         // for trajectories and actions: the law's setpoint size
  int law_force_size = 0;
  // names of the task's features, in DataManager index order (for constraints on features)
  const std::vector<std::string>* feature_names = nullptr;
};

// q indices of the joints of `fingers`, palm to tip, finger by finger.
std::vector<int> dofs_of(const HandModel& hand, const std::vector<int>& fingers);

class Registry {
 public:
  template <class T>
  using Factory = std::function<std::unique_ptr<T>(YamlReader& params, const BuildContext& ctx)>;

  struct FeatureType {
    FeatureKind kind;
    Factory<Feature> make;
    std::string doc;
  };
  struct LawType {
    Factory<ControlLaw> make;
    std::string doc;
  };
  struct TrajectoryType {
    Factory<Trajectory> make;
    std::string doc;
  };
  struct ActionType {
    Factory<SetpointAction> make;
    std::string doc;
  };
  struct ConstraintType {
    bool natural;  // natural (contact, friction, surfaces) or user-specified
    Factory<ConstraintQuantity> make;
    std::string doc;
  };

  // dexphase's own types.
  static const Registry& builtin();

  // Add a type. A name already registered for the same kind throws std::invalid_argument
  // ("control law type `joint_pd` is registered twice"): a user's type never silently
  // replaces a built-in one (pick another name).
  void add_feature(const std::string& type, FeatureType t) { add(features_, "feature", type, std::move(t)); }
  void add_law(const std::string& type, LawType t) { add(laws_, "control law", type, std::move(t)); }
  void add_trajectory(const std::string& type, TrajectoryType t) { add(trajectories_, "trajectory", type, std::move(t)); }
  void add_alert_action(const std::string& type, ActionType t) { add(alerts_, "alert action", type, std::move(t)); }
  void add_startup_action(const std::string& type, ActionType t) { add(startups_, "startup action", type, std::move(t)); }
  void add_constraint(const std::string& type, ConstraintType t) { add(constraints_, "constraint", type, std::move(t)); }

  const FeatureType* feature(const std::string& type) const { return find(features_, type); }
  const LawType* law(const std::string& type) const { return find(laws_, type); }
  const TrajectoryType* trajectory(const std::string& type) const { return find(trajectories_, type); }
  const ActionType* alert_action(const std::string& type) const { return find(alerts_, type); }
  const ActionType* startup_action(const std::string& type) const { return find(startups_, type); }
  const ConstraintType* constraint(const std::string& type) const { return find(constraints_, type); }

  std::vector<std::string> feature_types() const { return keys(features_); }
  std::vector<std::string> law_types() const { return keys(laws_); }
  std::vector<std::string> trajectory_types() const { return keys(trajectories_); }
  std::vector<std::string> alert_action_types() const { return keys(alerts_); }
  std::vector<std::string> startup_action_types() const { return keys(startups_); }
  std::vector<std::string> constraint_types() const { return keys(constraints_); }

  // Build a part from its spec. On an unknown type or bad params: diagnostics (naming
  // the known types or the bad key) and nullptr.
  std::unique_ptr<Feature> make_feature(const PluginSpec& spec, const BuildContext& ctx, Diagnostics& d) const;
  std::unique_ptr<ControlLaw> make_law(const PluginSpec& spec, const BuildContext& ctx, Diagnostics& d) const;
  std::unique_ptr<Trajectory> make_trajectory(const PluginSpec& spec, const BuildContext& ctx, Diagnostics& d) const;
  std::unique_ptr<SetpointAction> make_alert_action(const PluginSpec& spec, const BuildContext& ctx, Diagnostics& d) const;
  std::unique_ptr<SetpointAction> make_startup_action(const PluginSpec& spec, const BuildContext& ctx, Diagnostics& d) const;
  std::unique_ptr<ConstraintQuantity> make_constraint(const PluginSpec& spec, const BuildContext& ctx, Diagnostics& d) const;

 private:
  template <class M>
  static void add(M& m, const char* kind, const std::string& k, typename M::mapped_type t) {
    if (!m.emplace(k, std::move(t)).second)
      throw std::invalid_argument(std::string(kind) + " type `" + k + "` is registered twice");
  }
  template <class M>
  static const typename M::mapped_type* find(const M& m, const std::string& k) {
    auto it = m.find(k);
    return it == m.end() ? nullptr : &it->second;
  }
  template <class M>
  static std::vector<std::string> keys(const M& m) {
    std::vector<std::string> out;
    for (const auto& kv : m) out.push_back(kv.first);
    return out;
  }

  std::map<std::string, FeatureType> features_;
  std::map<std::string, LawType> laws_;
  std::map<std::string, TrajectoryType> trajectories_;
  std::map<std::string, ActionType> alerts_;
  std::map<std::string, ActionType> startups_;
  std::map<std::string, ConstraintType> constraints_;
};

}  // namespace dexphase::control

// The registry of plugin types a task file may name: features, control laws,
// trajectories, alert and startup actions, and constraint types. `Registry::builtin()`
// holds dexphase's own; a user copies it and adds types of their own.
//
// Each type declares its parameters once, in its Manifest (the style of BehaviorTree.CPP's
// providedPorts): name, type, unit, range or allowed values, default or required, a line
// of doc, and the type's capabilities. Building a part checks its keys against the
// manifest first (an undeclared key, with the nearest declared one suggested; a missing
// required one), then the factory reads its params with a YamlReader (so errors carry
// file:line:col and the element path) and returns nullptr after adding diagnostics when
// the params are bad. `dexphase check --list-types` and the parameter tables of
// docs/scene-format.md are printed from the same manifests.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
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

// One parameter of a plugin type, as its manifest declares it.
struct ParamDecl {
  std::string name;
  std::string type;                  // number, integer, bool, string, choice, finger, fingers, joint, ...
  std::string unit;                  // "N", "m/s"; empty when none
  Range range;                       // for a number
  std::vector<std::string> choices;  // for a choice
  std::string def;                   // the default as a scene would write it, or what it defaults to
  bool required = false;
  std::string doc;                   // one line
  std::string expects;               // what a value must be, when the type and range do not say it

  // What a value must be: "a number > 0", "one of x, y, z", "a finger of the hand".
  std::string expected() const;
};

// What a plugin type declares about itself: its parameters and what it needs.
struct Manifest {
  std::vector<ParamDecl> params;
  bool per_finger = false;      // reads one finger (or a list of fingers) of the hand
  bool reads_geometry = false;  // reads the scene's Geometry (obstacles, the table)

  const ParamDecl* param(const std::string& name) const;
  std::vector<std::string> names() const;
};

// Shorthands for declaring parameters.
namespace param {
ParamDecl number(std::string name, std::string unit, Range range, std::string def, std::string doc);
ParamDecl required_number(std::string name, std::string unit, Range range, std::string doc);
ParamDecl flag(std::string name, bool def, std::string doc);
ParamDecl choice(std::string name, std::vector<std::string> choices, std::string def, std::string doc);
ParamDecl finger(std::string doc = "the finger it reads");
ParamDecl joint(std::string doc = "the joint it reads");
// Any other value: `type` as printed ("[x, y, z]", "map: joint -> value"), its default
// (empty: none) or, for a required one, what the missing-key error says it expects.
ParamDecl value(std::string name, std::string type, std::string unit, std::string def, std::string doc);
ParamDecl required_value(std::string name, std::string type, std::string unit, std::string expects,
                         std::string doc);
}  // namespace param

// q indices of the joints of `fingers`, palm to tip, finger by finger, each once: fingers
// that share a dof (a gripper's, through mimic joints) list it where it first appears.
std::vector<int> dofs_of(const HandModel& hand, const std::vector<int>& fingers);

class Registry {
 public:
  template <class T>
  using Factory = std::function<std::unique_ptr<T>(YamlReader& params, const BuildContext& ctx)>;

  // `manifest`: the type's parameters. A type without one (a user's type written before
  // manifests) has its unknown keys found by its factory's reader instead.
  struct FeatureType {
    FeatureKind kind;
    Factory<Feature> make;
    std::string doc;
    std::optional<Manifest> manifest;
  };
  struct LawType {
    Factory<ControlLaw> make;
    std::string doc;
    std::optional<Manifest> manifest;
  };
  struct TrajectoryType {
    Factory<Trajectory> make;
    std::string doc;
    std::optional<Manifest> manifest;
  };
  struct ActionType {
    Factory<SetpointAction> make;
    std::string doc;
    std::optional<Manifest> manifest;
  };
  struct ConstraintType {
    bool natural;  // natural (contact, friction, surfaces) or user-specified
    Factory<ConstraintQuantity> make;
    std::string doc;
    std::optional<Manifest> manifest;
  };

  // The keys every part of a kind takes beside its type's own parameters (and `type`):
  // a feature's `name`; an alert's `cancel`; a constraint's name, limits, event and
  // `reaction`. Declared once here: the registry accepts them, the task checker checks
  // their values.
  static const Manifest& feature_common();
  static const Manifest& alert_common();
  static const Manifest& constraint_common();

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

  // Every type by kind with its parameters, from the manifests: plain text (`dexphase
  // check --list-types`) or the markdown tables of docs/scene-format.md.
  enum class ListFormat { kText, kMarkdown };
  std::string describe_types(ListFormat format) const;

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

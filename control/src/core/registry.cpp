#include "dexphase/control/core/registry.hpp"

#include <initializer_list>

#include "builtin/builtins.hpp"

namespace dexphase::control {

std::vector<int> dofs_of(const HandModel& hand, const std::vector<int>& fingers) {
  std::vector<int> out;
  for (int f : fingers)
    for (int d : hand.fingers()[static_cast<std::size_t>(f)].dofs) out.push_back(d);
  return out;
}

const Registry& Registry::builtin() {
  static const Registry registry = [] {
    Registry r;
    builtin::register_all(r);
    return r;
  }();
  return registry;
}

namespace {

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// Build one part: unknown types and bad params become diagnostics and a nullptr.
template <class T, class Entry>
std::unique_ptr<T> make_part(const char* what, const Entry* entry, const std::vector<std::string>& known,
                             const PluginSpec& spec, const BuildContext& ctx, Diagnostics& d,
                             std::initializer_list<const char*> common_keys) {
  if (!spec.present()) {
    d.error(spec.loc, spec.path, std::string("missing `type` of the ") + what + "; known types: " + join(known));
    return nullptr;
  }
  if (!entry) {
    std::string msg = std::string("unknown ") + what + " type `" + spec.type + "`";
    msg += did_you_mean(spec.type, known) + " (known: " + join(known) + ")";
    d.error(spec.loc, spec.path + ".type", msg);
    return nullptr;
  }
  Diagnostics local;
  YamlReader reader(spec.params, spec.path, spec.loc.file, local);
  reader.accept("type");
  for (const char* k : common_keys) reader.accept(k);
  std::unique_ptr<T> out;
  try {
    out = entry->make(reader, ctx);
  } catch (const std::exception& e) {
    local.error(spec.loc, spec.path, e.what());
  }
  reader.finish();
  const bool bad = local.has_errors();
  d.append(local);
  if (bad) return nullptr;
  if (!out) d.error(spec.loc, spec.path, std::string("could not build the ") + what);
  return out;
}

}  // namespace

std::unique_ptr<Feature> Registry::make_feature(const PluginSpec& spec, const BuildContext& ctx, Diagnostics& d) const {
  const FeatureType* t = feature(spec.type);
  return make_part<Feature>("feature", t, feature_types(), spec, ctx, d, {"name"});
}

std::unique_ptr<ControlLaw> Registry::make_law(const PluginSpec& spec, const BuildContext& ctx, Diagnostics& d) const {
  return make_part<ControlLaw>("control law", law(spec.type), law_types(), spec, ctx, d, {});
}

std::unique_ptr<Trajectory> Registry::make_trajectory(const PluginSpec& spec, const BuildContext& ctx,
                                                      Diagnostics& d) const {
  return make_part<Trajectory>("trajectory", trajectory(spec.type), trajectory_types(), spec, ctx, d, {});
}

std::unique_ptr<SetpointAction> Registry::make_alert_action(const PluginSpec& spec, const BuildContext& ctx,
                                                            Diagnostics& d) const {
  return make_part<SetpointAction>("alert action", alert_action(spec.type), alert_action_types(), spec, ctx, d, {});
}

std::unique_ptr<SetpointAction> Registry::make_startup_action(const PluginSpec& spec, const BuildContext& ctx,
                                                              Diagnostics& d) const {
  return make_part<SetpointAction>("startup action", startup_action(spec.type), startup_action_types(), spec, ctx,
                                   d, {});
}

std::unique_ptr<ConstraintQuantity> Registry::make_constraint(const PluginSpec& spec, const BuildContext& ctx,
                                                              Diagnostics& d) const {
  return make_part<ConstraintQuantity>("constraint", constraint(spec.type), constraint_types(), spec, ctx, d,
                                       {"name", "soft", "hard", "below", "event", "reaction"});
}

namespace builtin {

int read_finger(YamlReader& r, const std::string& key, const HandModel& hand) {
  const std::string name = r.required_string(key);
  if (name.empty()) return -1;
  const int i = hand.finger_index(name);
  if (i < 0) {
    std::vector<std::string> names;
    for (const auto& f : hand.fingers()) names.push_back(f.name);
    r.error(key, "unknown finger `" + name + "`; the hand's fingers are " + join(names));
  }
  return i;
}

int read_dof(YamlReader& r, const std::string& key, const HandModel& hand) {
  const std::string name = r.required_string(key);
  if (name.empty()) return -1;
  const int i = hand.dof_index(name);
  if (i < 0) r.error(key, "unknown or fixed joint `" + name + "`; the hand's moving joints are " + join(hand.dof_names()));
  return i;
}

}  // namespace builtin
}  // namespace dexphase::control

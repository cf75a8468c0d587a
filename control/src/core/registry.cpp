#include "dexphase/control/core/registry.hpp"

#include <algorithm>
#include <sstream>

#include "builtin/builtins.hpp"

namespace dexphase::control {

std::vector<int> dofs_of(const HandModel& hand, const std::vector<int>& fingers) {
  std::vector<int> out;
  for (int f : fingers)
    for (int d : hand.fingers()[static_cast<std::size_t>(f)].dofs)
      if (std::find(out.begin(), out.end(), d) == out.end()) out.push_back(d);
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

}  // namespace

std::string ParamDecl::expected() const {
  if (!expects.empty()) return expects;
  if (type == "number") return describe_range(range);
  if (type == "choice") return "one of " + join(choices);
  if (type == "bool") return "true or false";
  if (type == "finger") return "a finger of the hand";
  if (type == "joint") return "a moving joint of the hand";
  return type;
}

const ParamDecl* Manifest::param(const std::string& name) const {
  for (const ParamDecl& p : params)
    if (p.name == name) return &p;
  return nullptr;
}

std::vector<std::string> Manifest::names() const {
  std::vector<std::string> out;
  for (const ParamDecl& p : params) out.push_back(p.name);
  return out;
}

namespace param {

ParamDecl number(std::string name, std::string unit, Range range, std::string def, std::string doc) {
  ParamDecl p{std::move(name), "number", std::move(unit), range, {}, std::move(def), false, std::move(doc), {}};
  return p;
}
ParamDecl required_number(std::string name, std::string unit, Range range, std::string doc) {
  ParamDecl p = number(std::move(name), std::move(unit), range, {}, std::move(doc));
  p.required = true;
  return p;
}
ParamDecl flag(std::string name, bool def, std::string doc) {
  return {std::move(name), "bool", {}, {}, {}, def ? "true" : "false", false, std::move(doc), {}};
}
ParamDecl choice(std::string name, std::vector<std::string> choices, std::string def, std::string doc) {
  return {std::move(name), "choice", {}, {}, std::move(choices), std::move(def), false, std::move(doc), {}};
}
ParamDecl finger(std::string doc) { return {"finger", "finger", {}, {}, {}, {}, true, std::move(doc), {}}; }
ParamDecl joint(std::string doc) { return {"joint", "joint", {}, {}, {}, {}, true, std::move(doc), {}}; }
ParamDecl value(std::string name, std::string type, std::string unit, std::string def, std::string doc) {
  return {std::move(name), std::move(type), std::move(unit), {}, {}, std::move(def), false, std::move(doc), {}};
}
ParamDecl required_value(std::string name, std::string type, std::string unit, std::string expects,
                         std::string doc) {
  ParamDecl p = value(std::move(name), std::move(type), std::move(unit), {}, std::move(doc));
  p.required = true;
  p.expects = std::move(expects);
  return p;
}

}  // namespace param

const Manifest& Registry::feature_common() {
  static const Manifest m{{param::required_value("name", "name", "", "", "the feature's name, unique in the task")}};
  return m;
}

const Manifest& Registry::alert_common() {
  static const Manifest m{{
      param::choice("cancel", {"none", "resume"}, "none",
                    "when the event's confidence falls below preparatory - hysteresis: keep the action, or cancel "
                    "it and resume the phase's trajectory from where the setpoint is"),
  }};
  return m;
}

const Manifest& Registry::constraint_common() {
  static const Manifest m{{
      param::required_value("name", "name", "", "", "the constraint's name, unique in the phase"),
      param::number("soft", "the quantity's", Range::any(), "none", "past it the phase reacts (`reaction`)"),
      param::number("hard", "the quantity's", Range::any(), "none", "past it `event` fires"),
      param::flag("below", false, "violated below the limits (default: above)"),
      param::value("event", "string", "", "the name", "fired when the hard limit is crossed"),
      param::choice("reaction", {"none", "hold", "back_off"}, "back_off",
                    "past the soft limit: only record, freeze the setpoint, or freeze it and back off toward the "
                    "measured state (the paper's Figure 3)"),
      param::number("back_off_speed", "m/s or rad/s", Range::positive_only(), "none",
                    "back_off: how fast the setpoint moves toward the measured state, in its own units per second"),
      param::number("back_off_force_rate", "N/s or N m/s", Range::positive_only(), "10",
                    "back_off: how fast the impedance force falls (a speed of this / the stiffness per coordinate); "
                    "not with back_off_speed"),
  }};
  return m;
}

namespace {

// The part's keys against its type's manifest and the keys common to its kind: a missing
// required parameter (`missing`), and a key neither declares (`unknown`, with the nearest
// declared key suggested).
void check_against(const Manifest& m, const Manifest* common, const PluginSpec& spec, Diagnostics& missing,
                   Diagnostics& unknown) {
  if (!spec.params.IsMap()) return;
  for (const ParamDecl& p : m.params) {
    if (!p.required || spec.params[p.name].IsDefined()) continue;
    std::string what = p.type == "number" ? describe_range(p.range) : p.expects;
    missing.error(spec.loc, spec.path, "missing required key `" + p.name + "`" + (what.empty() ? "" : " (" + what + ")"));
  }
  std::vector<std::string> known = m.names();
  known.push_back("type");
  if (common)
    for (const std::string& k : common->names()) known.push_back(k);
  for (auto it = spec.params.begin(); it != spec.params.end(); ++it) {
    const std::string key = it->first.IsScalar() ? it->first.Scalar() : std::string("?");
    bool declared = false;
    for (const std::string& k : known) declared |= k == key;
    if (declared) continue;
    unknown.error(loc_of(it->first, spec.loc.file), spec.path.empty() ? key : spec.path + "." + key,
                  "unknown key `" + key + "`" + did_you_mean(key, known));
  }
}

// Build one part: unknown types and bad params become diagnostics and a nullptr.
template <class T, class Entry>
std::unique_ptr<T> make_part(const char* what, const Entry* entry, const std::vector<std::string>& known,
                             const PluginSpec& spec, const BuildContext& ctx, Diagnostics& d,
                             const Manifest* common) {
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
  Diagnostics local, unknown;
  if (entry->manifest) {
    // the manifest is the one declaration of the type's keys: a missing required key stops
    // here (the factory is not asked to build without it); unknown keys are reported after
    // what the factory finds, as its reader did before
    check_against(*entry->manifest, common, spec, local, unknown);
    if (local.has_errors()) {
      d.append(local);
      return nullptr;
    }
  }
  YamlReader reader(spec.params, spec.path, spec.loc.file, local);
  reader.accept("type");
  if (common)
    for (const std::string& k : common->names()) reader.accept(k);
  if (entry->manifest && spec.params.IsMap())
    for (auto it = spec.params.begin(); it != spec.params.end(); ++it)
      if (it->first.IsScalar()) reader.accept(it->first.Scalar());
  std::unique_ptr<T> out;
  try {
    out = entry->make(reader, ctx);
  } catch (const std::exception& e) {
    local.error(spec.loc, spec.path, e.what());
  }
  reader.finish();  // a type without a manifest: its factory's reads say what is known
  local.append(unknown);
  const bool bad = local.has_errors();
  d.append(local);
  if (bad) return nullptr;
  if (!out) d.error(spec.loc, spec.path, std::string("could not build the ") + what);
  return out;
}

}  // namespace

std::unique_ptr<Feature> Registry::make_feature(const PluginSpec& spec, const BuildContext& ctx, Diagnostics& d) const {
  const FeatureType* t = feature(spec.type);
  return make_part<Feature>("feature", t, feature_types(), spec, ctx, d, &feature_common());
}

std::unique_ptr<ControlLaw> Registry::make_law(const PluginSpec& spec, const BuildContext& ctx, Diagnostics& d) const {
  return make_part<ControlLaw>("control law", law(spec.type), law_types(), spec, ctx, d, nullptr);
}

std::unique_ptr<Trajectory> Registry::make_trajectory(const PluginSpec& spec, const BuildContext& ctx,
                                                      Diagnostics& d) const {
  return make_part<Trajectory>("trajectory", trajectory(spec.type), trajectory_types(), spec, ctx, d, nullptr);
}

std::unique_ptr<SetpointAction> Registry::make_alert_action(const PluginSpec& spec, const BuildContext& ctx,
                                                            Diagnostics& d) const {
  return make_part<SetpointAction>("alert action", alert_action(spec.type), alert_action_types(), spec, ctx, d,
                                   &alert_common());
}

std::unique_ptr<SetpointAction> Registry::make_startup_action(const PluginSpec& spec, const BuildContext& ctx,
                                                              Diagnostics& d) const {
  return make_part<SetpointAction>("startup action", startup_action(spec.type), startup_action_types(), spec, ctx,
                                   d, nullptr);
}

std::unique_ptr<ConstraintQuantity> Registry::make_constraint(const PluginSpec& spec, const BuildContext& ctx,
                                                              Diagnostics& d) const {
  return make_part<ConstraintQuantity>("constraint", constraint(spec.type), constraint_types(), spec, ctx, d,
                                       &constraint_common());
}

namespace {

// The type's doc up to its `params:` list, which the manifest's table replaces.
std::string summary(const std::string& doc) {
  const std::size_t at = doc.find("params:");
  std::string out = at == std::string::npos ? doc : doc.substr(0, at);
  while (!out.empty() && (out.back() == ' ' || out.back() == '.')) out.pop_back();
  return out;
}

std::string cell(const std::string& text) {
  std::string out;
  for (char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

std::string default_of(const ParamDecl& p) { return p.required ? "required" : (p.def.empty() ? "none" : p.def); }

void describe_param_text(std::ostringstream& os, const ParamDecl& p) {
  os << "    " << p.name << ": " << p.expected();
  if (!p.unit.empty()) os << ", " << p.unit;
  os << "; " << (p.required ? std::string("required") : "default " + default_of(p));
  if (!p.doc.empty()) os << "; " << p.doc;
  os << "\n";
}

void describe_param_markdown(std::ostringstream& os, const ParamDecl& p) {
  os << "| | `" << p.name << "` | " << cell(p.unit) << " | " << cell(default_of(p)) << " | " << cell(p.expected())
     << " | " << cell(p.doc) << " |\n";
}

struct Listed {
  std::string name, doc, traits;
  const Manifest* manifest;
};

void describe_kind(std::ostringstream& os, Registry::ListFormat f, const std::string& title,
                   const std::vector<Listed>& types, const Manifest* common) {
  if (f == Registry::ListFormat::kText) {
    os << title << ":\n";
    if (common) {
      os << "  (every one, beside its type's own):\n";
      for (const ParamDecl& p : common->params) describe_param_text(os, p);
    }
    for (const Listed& t : types) {
      os << "  " << t.name << (t.traits.empty() ? "" : " (" + t.traits + ")") << ": " << t.doc << "\n";
      if (!t.manifest) {
        os << "    (no manifest: parameters checked by the factory)\n";
        continue;
      }
      for (const ParamDecl& p : t.manifest->params) describe_param_text(os, p);
    }
    return;
  }
  os << "#### " << title << "\n\n";
  os << "| type | key | unit | default | range | meaning |\n|---|---|---|---|---|---|\n";
  if (common) {
    os << "| (every one) | | | | | beside its type's own parameters |\n";
    for (const ParamDecl& p : common->params) describe_param_markdown(os, p);
  }
  for (const Listed& t : types) {
    os << "| `" << t.name << "`" << (t.traits.empty() ? "" : " (" + t.traits + ")") << " | | | | | " << cell(t.doc)
       << " |\n";
    if (!t.manifest) continue;
    for (const ParamDecl& p : t.manifest->params) describe_param_markdown(os, p);
  }
  os << "\n";
}

std::string traits_of(const Manifest* m, std::string first) {
  std::vector<std::string> t;
  if (!first.empty()) t.push_back(std::move(first));
  if (m && m->per_finger) t.push_back("per finger");
  if (m && m->reads_geometry) t.push_back("reads the geometry");
  return join(t);
}

}  // namespace

std::string Registry::describe_types(ListFormat format) const {
  std::ostringstream os;
  auto list = [&](const auto& m, auto traits) {
    std::vector<Listed> out;
    for (const auto& kv : m) {
      const Manifest* man = kv.second.manifest ? &*kv.second.manifest : nullptr;
      out.push_back({kv.first, summary(kv.second.doc), traits_of(man, traits(kv.second)), man});
    }
    return out;
  };
  auto none = [](const auto&) { return std::string(); };
  describe_kind(os, format, "Features",
                list(features_, [](const FeatureType& t) {
                  return std::string(t.kind == FeatureKind::kSensor ? "sensor" : "context");
                }),
                &feature_common());
  describe_kind(os, format, "Control laws", list(laws_, none), nullptr);
  describe_kind(os, format, "Trajectories", list(trajectories_, none), nullptr);
  describe_kind(os, format, "Startup actions", list(startups_, none), nullptr);
  describe_kind(os, format, "Alert actions", list(alerts_, none), &alert_common());
  describe_kind(os, format, "Constraints",
                list(constraints_, [](const ConstraintType& t) { return std::string(t.natural ? "natural" : ""); }),
                &constraint_common());
  std::string out = os.str();
  while (out.size() > 1 && out[out.size() - 1] == '\n' && out[out.size() - 2] == '\n') out.pop_back();
  return out;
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

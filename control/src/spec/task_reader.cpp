// Reading the `task:` section of a scene file into a TaskSpec. Only what one element
// says about itself is checked here (types, ranges, unknown keys); how elements refer to
// each other is check_task's job (task_check.cpp), so that tasks built in code get the
// same checks.
#include <initializer_list>
#include <sstream>
#include <stdexcept>

#include "dexphase/control/core/registry.hpp"
#include "spec/scene_reading.hpp"

namespace dexphase::control::scene {

namespace {

const Range kUnit{0.0, 1.0, false};
const Range kPositive{std::nullopt, std::nullopt, true};
const Range kNonNegative{0.0, std::nullopt, false};

std::string number_text(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

// --- c.d.f.s ---

Cdf read_cdf(const YAML::Node& node, const std::string& path, const std::string& file, Diagnostics& d) {
  YamlReader r(node, path, file, d);
  if (!r.valid()) return Cdf::one();
  const std::size_t errors_before = d.error_count();
  require(r, "type", "step, ramp, trapezoid, sigmoid or piecewise_linear");
  const std::string type =
      r.choice("type", {"step", "ramp", "trapezoid", "sigmoid", "piecewise_linear"}, std::string());
  Cdf cdf = Cdf::one();
  // a problem of several values together is reported at one of them: the one a `--set`
  // gave, so that the error points at the command line, else the last
  auto blame = [&](std::initializer_list<const char*> keys) {
    std::string key;
    for (const char* k : keys) {
      key = k;
      if (from_override(r.node()[k])) break;
    }
    return key;
  };
  auto build = [&](const std::string& key, const std::function<Cdf()>& make) {
    if (d.error_count() != errors_before) return;  // bad params: no builder errors on top
    try {
      cdf = make();
    } catch (const std::invalid_argument& e) {
      r.error(key, e.what());
    }
  };
  if (type == "step") {
    const double at = r.required_number("at");
    const bool falling = r.boolean("falling", false);
    build("at", [&] { return Cdf::step(at, !falling); });
  } else if (type == "ramp") {
    const double from = r.required_number("from");
    const double to = r.required_number("to");
    if (d.error_count() == errors_before && from == to)
      r.error(blame({"from", "to"}), "a ramp's `from` and `to` must differ, got " + number_text(from) +
                                         " for both (a jump is a `step`)");
    build(blame({"from", "to"}), [&] { return Cdf::ramp(from, to); });
  } else if (type == "trapezoid") {
    require(r, "points", "a list of 4 numbers a <= b <= c <= d");
    const auto p = r.numbers("points", 4);
    if (p.size() == 4) build("points", [&] { return Cdf::trapezoid(p[0], p[1], p[2], p[3]); });
  } else if (type == "sigmoid") {
    const double center = r.required_number("center");
    const double scale = r.required_number("scale");
    build("scale", [&] { return Cdf::sigmoid(center, scale); });
  } else if (type == "piecewise_linear") {
    require(r, "x", "a list of numbers");
    require(r, "y", "a list of numbers in [0, 1]");
    const auto xs = r.numbers("x");
    const auto ys = r.numbers("y");
    if (xs.size() != ys.size()) {
      r.error(blame({"x", "y"}), "`x` and `y` must have the same length, got " + std::to_string(xs.size()) +
                                     " and " + std::to_string(ys.size()));
    } else if (!xs.empty()) {
      build(blame({"x", "y"}), [&] { return Cdf::piecewise_linear(xs.data(), ys.data(), static_cast<int>(xs.size())); });
    }
  }
  if (!type.empty()) r.finish();
  return cdf;
}

// --- events ---

EventTermSpec read_term(const YAML::Node& node, const std::string& path, bool sensor, const std::string& file,
                        Diagnostics& d) {
  EventTermSpec term;
  term.loc = loc_of(node, file);
  term.path = path;
  YamlReader r(node, path, file, d);
  if (!r.valid()) return term;
  term.feature = r.required_string("feature");
  if (sensor) {
    term.weight = r.number("weight", 1.0, kPositive);
  } else if (r.has("weight")) {
    r.accept("weight");
    r.error("weight", "context terms have no weight (weights belong to sensor terms)");
  }
  if (require(r, "cdf", "the feature's confidence distribution function"))
    term.cdf = read_cdf(r.child("cdf"), r.child_path("cdf"), file, d);
  r.finish();
  return term;
}

EventSpec read_event(const YAML::Node& node, const std::string& path, const std::string& file, Diagnostics& d) {
  EventSpec ev;
  ev.loc = loc_of(node, file);
  ev.path = path;
  YamlReader r(node, path, file, d);
  if (!r.valid()) return ev;
  ev.name = r.required_name("name");
  // an invalid threshold is replaced by one that keeps the others' order, so that one
  // mistake gives one error
  const bool has_p = r.has("preparatory"), has_c = r.has("commitment"), has_h = r.has("hysteresis");
  const auto p = r.optional_number("preparatory", kUnit);
  const auto c = r.optional_number("commitment", kUnit);
  const auto h = r.optional_number("hysteresis", kUnit);
  const EventSpec defaults;
  ev.preparatory = p ? *p : (has_p && c ? std::min(defaults.preparatory, *c) : defaults.preparatory);
  ev.commitment = c ? *c : (has_c ? std::max(defaults.commitment, ev.preparatory) : defaults.commitment);
  ev.hysteresis = h ? *h : (has_h ? std::min(defaults.hysteresis, ev.preparatory) : defaults.hysteresis);
  // the order of two given thresholds is reported at the value here (check_task reports
  // it at the event for tasks built in code), at the threshold a `--set` gave when one
  // did; the value is then made consistent
  const YAML::Node& cnode = node;
  auto at = [&](const char* key) {
    return from_override(cnode["preparatory"]) && !from_override(cnode[key]) ? std::string("preparatory") : key;
  };
  if (c && ev.commitment < ev.preparatory) {
    r.error(at("commitment"), "the commitment threshold " + number_text(ev.commitment) +
                              " is below the preparatory threshold " + number_text(ev.preparatory));
    ev.commitment = ev.preparatory;
  }
  if (h && ev.hysteresis > ev.preparatory) {
    r.error(at("hysteresis"), "the hysteresis must lie in [0, preparatory] = [0, " + number_text(ev.preparatory) +
                              "], got " + number_text(ev.hysteresis));
    ev.hysteresis = ev.preparatory;
  }
  ev.persistence_s = r.number("persistence_s", 0.0, time_range());
  for_each_item(r, "sensor", [&](const YAML::Node& item, const std::string& p_item) {
    ev.sensor.push_back(read_term(item, p_item, true, file, d));
  });
  for_each_item(r, "context", [&](const YAML::Node& item, const std::string& p_item) {
    ev.context.push_back(read_term(item, p_item, false, file, d));
  });
  r.finish();
  return ev;
}

// --- plugins of their own ---

// A named element that is itself a plugin (a feature, a constraint): its `name`, and its
// whole map as the plugin of type `type` (`what` says which types). False when the
// element is not a map.
template <class T>
bool read_named_plugin(YamlReader& r, const char* what, T& out) {
  if (!r.valid()) return false;
  out.name = r.required_name("name");
  if (require(r, "type", what)) out.impl = read_plugin_node(r.node(), r.path(), r.file(), r.diags());
  out.impl.loc = out.loc;
  out.impl.path = out.path;
  return true;
}

// --- features ---

// `name` and `type` are the feature's; every other key is a param of its type
FeatureSpec read_feature(const YAML::Node& node, const std::string& path, const std::string& file, Diagnostics& d) {
  FeatureSpec f;
  f.loc = loc_of(node, file);
  f.path = path;
  YamlReader r(node, path, file, d);
  read_named_plugin(r, "a feature type", f);
  return f;
}

// --- phases ---

TargetSpec read_phase_or_outcome(const YAML::Node& node, const std::string& path, const std::string& file,
                                 Diagnostics& d, const char* what) {
  TargetSpec t;
  t.loc = loc_of(node, file);
  if (node.IsScalar() && !node.Scalar().empty()) {
    t.kind = TargetSpec::Kind::kPhase;
    t.name = node.Scalar();
    return t;
  }
  if (node.IsMap()) {
    YamlReader r(node, path, file, d);
    t.name = r.required_string("outcome");
    if (!t.name.empty()) {
      t.kind = TargetSpec::Kind::kOutcome;
      t.loc = r.loc("outcome");
    }
    r.finish();
    return t;
  }
  d.error(t.loc, path, std::string("expected ") + what + ", got " + shown(node));
  return t;
}

ExitSpec read_exit(const YAML::Node& key, const YAML::Node& value, const std::string& path, const std::string& file,
                   Diagnostics& d) {
  ExitSpec e;
  e.event = key.Scalar();
  e.loc = loc_of(key, file);
  e.path = path;
  e.to.loc = loc_of(value, file);
  // short form: the name of a phase of the same chain
  if (value.IsScalar() && !value.Scalar().empty()) {
    e.to.kind = TargetSpec::Kind::kPhase;
    e.to.name = value.Scalar();
    return e;
  }
  if (!value.IsMap()) {
    d.error(loc_of(value, file), path,
            "expected a phase name or a map with `to` (a phase) or `outcome`, got " + shown(value));
    return e;
  }
  YamlReader r(value, path, file, d);
  const bool has_to = r.has("to"), has_outcome = r.has("outcome");
  if (has_to && has_outcome) {
    r.accept("to");
    r.accept("outcome");
    r.error("outcome", "give either `to` (a phase) or `outcome`, not both");
  } else if (has_to) {
    e.to.name = r.string("to");
    e.to.loc = r.loc("to");
    if (!e.to.name.empty()) e.to.kind = TargetSpec::Kind::kPhase;
  } else if (has_outcome) {
    e.to.name = r.string("outcome");
    e.to.loc = r.loc("outcome");
    if (!e.to.name.empty()) e.to.kind = TargetSpec::Kind::kOutcome;
  } else {
    r.accept("to");
    r.accept("outcome");
    r.error("", "missing `to` (a phase) or `outcome`");
  }
  const bool has_retries = r.has("retries"), has_exhausted = r.has("exhausted");
  if (has_retries) e.retries = r.integer("retries", 0, kNonNegative);
  if (has_exhausted) {
    e.exhausted = read_phase_or_outcome(r.child("exhausted"), r.child_path("exhausted"), file, d,
                                        "a phase name or {outcome: NAME}");
  } else {
    r.accept("exhausted");
  }
  if (has_retries && !has_exhausted)
    r.error("retries", "`retries` needs `exhausted`: where the exit leads once the retries are spent");
  if (has_exhausted && !has_retries) r.error("exhausted", "`exhausted` needs `retries`");
  r.finish();
  return e;
}

ConstraintSpec read_constraint(const YAML::Node& node, const std::string& path, const std::string& file,
                               Diagnostics& d) {
  ConstraintSpec c;
  c.loc = loc_of(node, file);
  c.path = path;
  YamlReader r(node, path, file, d);
  if (!read_named_plugin(r, "a constraint type", c)) return c;
  c.soft = r.optional_number("soft");
  c.hard = r.optional_number("hard");
  c.upper = !r.boolean("below", false);
  c.event = r.string("event", c.name);
  // its choices and default are the registry's (declared once, with the other common params)
  const ParamDecl& reaction = *Registry::constraint_common().param("reaction");
  c.reaction = r.choice("reaction", reaction.choices, reaction.def);
  c.back_off_speed = r.optional_number("back_off_speed", Range::positive_only());
  c.back_off_force_rate = r.optional_number("back_off_force_rate", Range::positive_only());
  // the remaining keys are params of the constraint's type (checked by the registry)
  return c;
}

ChainSpec read_chain(const YAML::Node& node, const std::string& path, const std::string& file, Diagnostics& d) {
  ChainSpec ch;
  ch.loc = loc_of(node, file);
  ch.path = path;
  YamlReader r(node, path, file, d);
  if (!r.valid()) return ch;
  ch.name = r.required_name("name");
  ch.entry = r.required_string("entry");
  require(r, "phases", "the names of the chain's phases");
  ch.phases = r.strings("phases");
  r.finish();
  return ch;
}

const char* const kActionOnly[] = {"fingers", "law", "trajectory", "startup", "alerts", "constraints"};

PhaseSpec read_phase(const YAML::Node& node, const std::string& path, const std::string& file, Diagnostics& d) {
  PhaseSpec ph;
  ph.loc = loc_of(node, file);
  ph.path = path;
  YamlReader r(node, path, file, d);
  if (!r.valid()) return ph;
  ph.name = r.required_name("name");
  const std::string type = r.choice("type", {"action", "manager"}, "action");
  ph.type = type == "manager" ? PhaseType::kManager : PhaseType::kAction;
  ph.description = r.string("description");
  ph.timeout_s = r.optional_number("timeout_s", duration_range());
  ph.outcome = r.string("outcome");
  if (r.has("outcome") && ph.outcome.empty()) r.error("outcome", "expected an outcome name");
  if (ph.type == PhaseType::kAction) {
    ph.fingers = r.strings("fingers");
    ph.law = read_plugin(r, "law");
    ph.trajectory = read_plugin(r, "trajectory");
    ph.startup = read_plugin(r, "startup");
    for_each_pair(r, "alerts", [&](const YAML::Node& k, const YAML::Node& v, const std::string& p) {
      ph.alerts.emplace_back(k.Scalar(), read_plugin_node(v, p, file, d));
    });
    for_each_item(r, "constraints", [&](const YAML::Node& item, const std::string& p) {
      ph.constraints.push_back(read_constraint(item, p, file, d));
    });
    if (r.has("chains")) {
      r.accept("chains");
      r.error("chains", "`chains` belong to manager phases (add `type: manager`)");
    }
  } else {
    for_each_item(r, "chains", [&](const YAML::Node& item, const std::string& p) {
      ph.chains.push_back(read_chain(item, p, file, d));
    });
    for (const char* key : kActionOnly) {
      if (!r.has(key)) continue;
      r.accept(key);
      r.error(key, std::string("`") + key + "` belongs to action phases; a manager phase runs chains");
    }
  }
  for_each_pair(r, "exits", [&](const YAML::Node& k, const YAML::Node& v, const std::string& p) {
    ph.exits.push_back(read_exit(k, v, p, file, d));
  });
  r.finish();
  return ph;
}

}  // namespace

TaskSpec read_task(const YAML::Node& node, const std::string& path, const std::string& file, Diagnostics& d) {
  TaskSpec task;
  task.loc = loc_of(node, file);
  YamlReader r(node, path, file, d);
  if (!r.valid()) return task;
  // items without a name are reported and left out, so that nothing refers to ""
  FieldReader fields(r);
  fields.on_section("features", [&](YamlReader& x) {
    for_each_item(x, "features", [&](const YAML::Node& item, const std::string& p) {
      FeatureSpec f = read_feature(item, p, file, d);
      if (!f.name.empty()) task.features.push_back(std::move(f));
    });
  });
  fields.on_section("events", [&](YamlReader& x) {
    for_each_item(x, "events", [&](const YAML::Node& item, const std::string& p) {
      EventSpec e = read_event(item, p, file, d);
      if (!e.name.empty()) task.events.push_back(std::move(e));
    });
  });
  fields.on_section("phases", [&](YamlReader& x) {
    require(x, "phases", "the task's phases");
    for_each_item(x, "phases", [&](const YAML::Node& item, const std::string& p) {
      PhaseSpec ph = read_phase(item, p, file, d);
      if (!ph.name.empty()) task.phases.push_back(std::move(ph));
    });
  });
  task.visit(fields);
  if (task.root.empty()) {
    r.error("root", "expected the name of the root phase");
    task.root = TaskSpec{}.root;
  }
  r.finish();
  return task;
}

}  // namespace dexphase::control::scene

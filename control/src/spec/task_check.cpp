// Structural checks of a TaskSpec. They work on the spec alone (tasks loaded from files
// and tasks built in code alike) and never stop at the first problem.
//
// Terms: a phase belongs to exactly one chain of one manager phase (its "owner"); the
// root is the one manager that belongs to no chain. A chain's outcomes are those of its
// terminal phases and of its `{outcome: ...}` exits.
#include "dexphase/control/spec/task_check.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "dexphase/control/core/builtin_event.hpp"
#include "dexphase/control/core/registry.hpp"
#include "dexphase/control/spec/yaml_reader.hpp"

namespace dexphase::control {

namespace {

std::string join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}


std::string sub(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

struct Owner {
  const PhaseSpec* manager = nullptr;
  const ChainSpec* chain = nullptr;
};

class TaskChecker {
 public:
  TaskChecker(const TaskSpec& task, const HandModel* hand, const Registry* registry, Diagnostics& out)
      : task_(task), hand_(hand), registry_(registry), out_(out) {}

  void run() {
    index_names();
    check_rate();
    check_features_and_events();
    check_root();
    assign_chains();
    for (const auto& p : task_.phases) check_phase(p);
    for (const auto& p : task_.phases)
      if (p.type == PhaseType::kManager) check_manager_chains(p);
    check_safe_phase();
    warn_unused();
    if (hand_ && registry_) build_plugins();
  }

 private:
  // --- names ---

  void index_names() {
    for (const auto& f : task_.features) {
      if (f.name == kTimeInPhaseFeature) {
        error(f.loc, f.path, "`" + f.name + "` is a built-in feature; choose another name");
        continue;
      }
      if (!features_.emplace(f.name, &f).second)
        error(f.loc, f.path, "duplicate feature name `" + f.name + "`" + first_at(features_[f.name]->loc));
    }
    for (const auto& e : task_.events) {
      if (find_builtin_event(e.name)) {
        error(e.loc, e.path, "`" + e.name + "` is a built-in event; choose another name");
        continue;
      }
      if (!events_.emplace(e.name, &e).second)
        error(e.loc, e.path, "duplicate event name `" + e.name + "`" + first_at(events_[e.name]->loc));
    }
    for (const auto& p : task_.phases) {
      if (!phases_.emplace(p.name, &p).second)
        error(p.loc, p.path, "duplicate phase name `" + p.name + "`" + first_at(phases_[p.name]->loc));
      else
        phase_names_.push_back(p.name);
    }
  }

  static std::string first_at(const SourceLoc& loc) {
    return loc.line > 0 ? " (first declared at line " + std::to_string(loc.line) + ")" : std::string();
  }

  void check_rate() {
    const double hz = task_.control_rate_hz;
    if (!(hz >= kMinControlRateHz && hz <= kMaxControlRateHz))
      error(task_.loc, "task.control_rate_hz",
            "expected a control rate in [" + num(kMinControlRateHz) + ", " + num(kMaxControlRateHz) + "] Hz, got " +
                num(hz));
  }

  // --- features and events ---

  void check_features_and_events() {
    for (const auto& e : task_.events) {
      // the order of the thresholds is checked only once each lies in [0, 1]
      const bool p_ok = e.preparatory >= 0.0 && e.preparatory <= 1.0;
      if (!p_ok)
        error(e.loc, sub(e.path, "preparatory"), "the preparatory threshold must lie in [0, 1], got " + num(e.preparatory));
      if (!(e.commitment >= 0.0 && e.commitment <= 1.0))
        error(e.loc, sub(e.path, "commitment"), "the commitment threshold must lie in [0, 1], got " + num(e.commitment));
      else if (p_ok && e.commitment < e.preparatory)
        error(e.loc, sub(e.path, "commitment"),
              "the commitment threshold " + num(e.commitment) + " is below the preparatory threshold " +
                  num(e.preparatory));
      if (!(e.hysteresis >= 0.0 && e.hysteresis <= 1.0))
        error(e.loc, sub(e.path, "hysteresis"), "the hysteresis must lie in [0, 1], got " + num(e.hysteresis));
      else if (p_ok && e.hysteresis > e.preparatory)
        error(e.loc, sub(e.path, "hysteresis"),
              "the hysteresis must lie in [0, preparatory] = [0, " + num(e.preparatory) + "], got " + num(e.hysteresis));
      if (!(e.persistence_s >= 0.0 && e.persistence_s <= kMaxDurationS))
        error(e.loc, sub(e.path, "persistence_s"),
              "expected a persistence in [0, " + num(kMaxDurationS) + "] s, got " + num(e.persistence_s));
      if (e.sensor.empty() && e.context.empty())
        warning(e.loc, e.path, "event `" + e.name + "` has no features: its confidence is always 1");
      check_terms(e, e.sensor, true);
      check_terms(e, e.context, false);
    }
  }

  void check_terms(const EventSpec& e, const std::vector<EventTermSpec>& terms, bool sensor) {
    std::set<std::string> seen;
    for (const auto& t : terms) {
      const std::string path = t.path.empty() ? sub(e.path, (sensor ? "sensor." : "context.") + t.feature) : t.path;
      const SourceLoc& loc = t.loc.line > 0 ? t.loc : e.loc;
      if (!seen.insert(t.feature).second)
        error(loc, path, "feature `" + t.feature + "` appears twice in the " + (sensor ? "sensor" : "context") +
                             " terms of event `" + e.name + "`");
      if (sensor && !(t.weight > 0.0)) error(loc, sub(path, "weight"), "expected a weight > 0, got " + num(t.weight));
      if (t.feature == kTimeInPhaseFeature || features_.count(t.feature)) {
        used_features_.insert(t.feature);
        check_role(e, t, loc, path, sensor);
        continue;
      }
      std::vector<std::string> known;
      for (const auto& f : task_.features) known.push_back(f.name);
      known.push_back(kTimeInPhaseFeature);
      error(loc, path, "unknown feature `" + t.feature + "`" + did_you_mean(t.feature, known));
    }
  }

  // A sensor term reads a sensor feature, a context term a context feature (the kind the
  // feature's type declares; `time_in_phase` is context): Psi multiplies the context
  // terms and sums the sensor terms, so a feature in the other role changes what the
  // event means. Types the registry does not know are reported by build_plugins.
  void check_role(const EventSpec& e, const EventTermSpec& t, const SourceLoc& loc, const std::string& path,
                  bool sensor) {
    FeatureKind kind = FeatureKind::kContext;
    std::string what = "the built-in feature `" + t.feature + "`";
    if (t.feature != kTimeInPhaseFeature) {
      if (!registry_) return;
      const FeatureSpec& f = *features_.at(t.feature);
      const Registry::FeatureType* type = registry_->feature(f.impl.type);
      if (!type) return;
      kind = type->kind;
      what = "feature `" + t.feature + "` (type `" + f.impl.type + "`" +
             (f.loc.line > 0 ? ", declared at line " + std::to_string(f.loc.line) : std::string()) + ")";
    }
    const bool is_sensor = kind == FeatureKind::kSensor;
    if (is_sensor == sensor) return;
    error(loc, path,
          std::string(sensor ? "a sensor" : "a context") + " term of event `" + e.name + "` reads " + what +
              ", which is of kind " + (is_sensor ? "sensor" : "context") + "; " +
              (sensor ? "give it to the event's context terms, or use a sensor feature here"
                      : "give it to the event's sensor terms, or use a context feature here"));
  }

  // --- the root and the chains ---

  void check_root() {
    auto it = phases_.find(task_.root);
    if (it == phases_.end()) {
      error(task_.loc, "task.root",
            "the root phase `" + task_.root + "` does not exist" + did_you_mean(task_.root, phase_names_));
      return;
    }
    root_ = it->second;
    if (root_->type != PhaseType::kManager)
      error(root_->loc, root_->path, "the root phase `" + root_->name + "` must be a manager phase (type: manager)");
  }

  // record which chain each phase belongs to
  void assign_chains() {
    for (const auto& m : task_.phases) {
      if (m.type != PhaseType::kManager) {
        if (!m.chains.empty())
          error(m.loc, sub(m.path, "chains"), "phase `" + m.name + "` has chains but is not a manager phase");
        continue;
      }
      if (m.chains.empty()) {
        error(m.loc, m.path, "manager phase `" + m.name + "` has no chains");
        continue;
      }
      std::set<std::string> chain_names;
      for (const auto& c : m.chains) {
        const std::string cpath = chain_path(m, c);
        if (!chain_names.insert(c.name).second)
          error(c.loc, cpath, "duplicate chain name `" + c.name + "` in manager `" + m.name + "`");
        if (c.phases.empty()) error(c.loc, sub(cpath, "phases"), "chain `" + c.name + "` has no phases");
        std::set<std::string> in_chain;
        for (const auto& name : c.phases) {
          if (!in_chain.insert(name).second) {
            error(c.loc, sub(cpath, "phases"), "phase `" + name + "` is listed twice in chain `" + c.name + "`");
            continue;
          }
          auto it = phases_.find(name);
          if (it == phases_.end()) {
            error(c.loc, sub(cpath, "phases"), "unknown phase `" + name + "`" + did_you_mean(name, phase_names_));
            continue;
          }
          if (it->second == root_) {
            error(c.loc, sub(cpath, "phases"), "the root phase `" + name + "` cannot be part of a chain");
            continue;
          }
          auto [own, inserted] = owner_.emplace(name, Owner{&m, &c});
          if (!inserted)
            error(c.loc, sub(cpath, "phases"),
                  "phase `" + name + "` is in two chains: `" + own->second.chain->name + "` of `" +
                      own->second.manager->name + "` and `" + c.name + "` of `" + m.name + "`");
        }
        if (c.entry.empty())
          error(c.loc, sub(cpath, "entry"), "chain `" + c.name + "` has no entry phase");
        else if (!in_chain.count(c.entry))
          error(c.loc, sub(cpath, "entry"),
                "the entry `" + c.entry + "` is not one of the phases of chain `" + c.name + "`" +
                    did_you_mean(c.entry, c.phases));
      }
    }
    // the safe phase stands outside the chains: watchdogs and operator stops enter it
    for (const auto& p : task_.phases)
      if (&p != root_ && p.name != task_.safe_phase && !owner_.count(p.name) && phases_[p.name] == &p)
        error(p.loc, p.path, "phase `" + p.name + "` is not part of any chain");
  }

  std::string chain_path(const PhaseSpec& m, const ChainSpec& c) const {
    return c.path.empty() ? sub(m.path, "chains." + c.name) : c.path;
  }

  const ChainSpec* chain_of(const PhaseSpec& p) const {
    auto it = owner_.find(p.name);
    return it == owner_.end() || phases_.at(p.name) != &p ? nullptr : it->second.chain;
  }

  bool in_chain(const ChainSpec& c, const std::string& phase) const {
    return std::find(c.phases.begin(), c.phases.end(), phase) != c.phases.end();
  }

  // --- outcomes ---

  // the outcomes a chain can report: its terminal phases' and its outcome exits'
  std::set<std::string> chain_outcomes(const ChainSpec& c) const {
    std::set<std::string> out;
    for (const auto& name : c.phases) {
      auto it = phases_.find(name);
      if (it == phases_.end()) continue;
      const PhaseSpec& p = *it->second;
      if (!p.outcome.empty()) out.insert(p.outcome);
      for (const auto& e : p.exits) {
        if (e.to.kind == TargetSpec::Kind::kOutcome) out.insert(e.to.name);
        if (e.exhausted.kind == TargetSpec::Kind::kOutcome) out.insert(e.exhausted.name);
      }
    }
    return out;
  }

  // --- one phase ---

  void check_phase(const PhaseSpec& p) {
    const ChainSpec* chain = chain_of(p);
    check_fingers(p);
    if (p.timeout_s && !(*p.timeout_s > 0.0 && *p.timeout_s <= kMaxDurationS))
      error(p.loc, sub(p.path, "timeout_s"),
            "expected a timeout in (0, " + num(kMaxDurationS) + "] s, got " + num(*p.timeout_s));
    if (p.type == PhaseType::kAction) {
      for (const auto& [what, spec] : {std::pair<const char*, const PluginSpec*>{"trajectory", &p.trajectory},
                                       {"startup", &p.startup}})
        if (spec->present() && !p.law.present())
          error(spec->loc.line > 0 ? spec->loc : p.loc, sub(p.path, what),
                std::string("a `") + what + "` sets points for a control law, but the phase has no `law`");
    }
    check_constraints(p);

    // exits
    std::set<std::string> exit_events;
    const std::set<std::string> hard_events = hard_constraint_events(p);
    for (const auto& e : p.exits) {
      const std::string path = e.path.empty() ? sub(p.path, "exits." + e.event) : e.path;
      const SourceLoc& loc = e.loc.line > 0 ? e.loc : p.loc;
      if (!exit_events.insert(e.event).second) {
        error(loc, path, "two exits on event `" + e.event + "`");
        continue;
      }
      check_exit_event(p, e, hard_events, loc, path);
      check_target(p, chain, e.to, loc, path, "exit");
      if (e.retries < -1) error(loc, sub(path, "retries"), "expected retries >= 0, got " + std::to_string(e.retries));
      if (e.retries >= 0) {
        if (e.exhausted.kind == TargetSpec::Kind::kNone)
          error(loc, sub(path, "exhausted"), "an exit with `retries` needs `exhausted`: where it leads once they are spent");
        else
          check_target(p, chain, e.exhausted, loc, sub(path, "exhausted"), "exhausted");
      } else if (e.exhausted.kind != TargetSpec::Kind::kNone) {
        error(loc, sub(path, "exhausted"), "`exhausted` needs `retries`");
      }
      if (e.to.kind != TargetSpec::Kind::kNone) monitored_.insert(e.event);
    }
    if (p.type == PhaseType::kAction && p.exits.empty() && p.outcome.empty() && &p != root_ &&
        p.name != task_.safe_phase)
      error(p.loc, p.path, "phase `" + p.name + "` has no exits and is not terminal (give it `exits` or an `outcome`)");

    // alerts run ahead of an event the phase exits on
    std::set<std::string> alerted;
    for (const auto& [event, spec] : p.alerts) {
      const std::string path = spec.path.empty() ? sub(p.path, "alerts." + event) : spec.path;
      const SourceLoc& loc = spec.loc.line > 0 ? spec.loc : p.loc;
      if (!alerted.insert(event).second) error(loc, path, "two alerts on event `" + event + "`");
      if (!exit_events.count(event)) {
        std::vector<std::string> exits(exit_events.begin(), exit_events.end());
        error(loc, path,
              "alert on `" + event + "`, which is not an exit event of phase `" + p.name + "`" +
                  did_you_mean(event, exits));
      }
      check_alert_cancel(p, event, spec, loc, path);
      monitored_.insert(event);
    }
  }

  // `cancel: resume` gives the setpoint back to the phase's trajectory: there must be one,
  // and the event must be a declared one (built-in and constraint events raise no alert)
  void check_alert_cancel(const PhaseSpec& p, const std::string& event, const PluginSpec& spec, const SourceLoc& loc,
                          const std::string& path) {
    const std::string cancel = alert_cancel(spec);
    if (cancel == "none") return;
    const YAML::Node node = spec.params.IsMap() ? spec.params["cancel"] : YAML::Node();
    const SourceLoc at = node.IsDefined() && node.Mark().line >= 0 ? loc_of(node, loc.file) : loc;
    const std::string where = sub(path, "cancel");
    const ParamDecl& decl = *Registry::alert_common().param("cancel");
    if (std::find(decl.choices.begin(), decl.choices.end(), cancel) == decl.choices.end()) {
      error(at, where, "expected " + decl.expected() + ", got \"" + cancel + "\"");
      return;
    }
    if (!task_.find_event(event)) {
      error(at, where,
            "`cancel: " + cancel + "` on the alert of `" + event +
                "`, which is not a declared event (task.events): a built-in or constraint event raises no alert");
      return;
    }
    if (!p.trajectory.present())
      error(at, where,
            "`cancel: resume` gives the setpoint back to the phase's trajectory, and phase `" + p.name +
                "` has none (add a `trajectory` or drop `cancel`)");
  }

  void check_fingers(const PhaseSpec& p) {
    std::set<std::string> seen;
    for (const auto& f : p.fingers) {
      if (!seen.insert(f).second) error(p.loc, sub(p.path, "fingers"), "finger `" + f + "` is listed twice");
      if (!hand_ || hand_->finger_index(f) >= 0) continue;
      std::vector<std::string> names;
      for (const auto& hf : hand_->fingers()) names.push_back(hf.name);
      error(p.loc, sub(p.path, "fingers"),
            "unknown finger `" + f + "`" + did_you_mean(f, names) + " (the hand's fingers are " + join(names) + ")");
    }
  }

  void check_constraints(const PhaseSpec& p) {
    std::set<std::string> names;
    for (const auto& c : p.constraints) {
      const std::string path = c.path.empty() ? sub(p.path, "constraints." + c.name) : c.path;
      const SourceLoc& loc = c.loc.line > 0 ? c.loc : p.loc;
      if (!names.insert(c.name).second) error(loc, path, "duplicate constraint name `" + c.name + "`");
      if (!c.soft && !c.hard) error(loc, path, "constraint `" + c.name + "` has neither a `soft` nor a `hard` limit");
      if (c.soft && c.hard && (c.upper ? *c.soft > *c.hard : *c.soft < *c.hard))
        error(loc, sub(path, "soft"),
              "the soft limit " + num(*c.soft) + " must come before the hard limit " + num(*c.hard) +
                  (c.upper ? " (violated above: soft <= hard)" : " (violated below: soft >= hard)"));
      if (c.hard && c.event.empty()) error(loc, sub(path, "event"), "a hard limit needs an `event` to fire");
      if (c.soft && !std::isfinite(*c.soft)) error(loc, sub(path, "soft"), "expected a finite limit, got " + num(*c.soft));
      if (c.hard && !std::isfinite(*c.hard)) error(loc, sub(path, "hard"), "expected a finite limit, got " + num(*c.hard));
      // the reactions are declared once, with the keys every constraint takes
      const ParamDecl& reaction = *Registry::constraint_common().param("reaction");
      if (std::find(reaction.choices.begin(), reaction.choices.end(), c.reaction) == reaction.choices.end())
        error(loc, sub(path, "reaction"), "expected " + reaction.expected() + ", got \"" + c.reaction + "\"");
      for (const auto& [key, value] : {std::pair<const char*, const std::optional<double>&>{"back_off_speed", c.back_off_speed},
                                       {"back_off_force_rate", c.back_off_force_rate}}) {
        if (!value) continue;
        if (!std::isfinite(*value) || *value <= 0.0)
          error(loc, sub(path, key), "expected a finite number > 0, got " + num(*value));
        else if (c.reaction != "back_off")
          error(loc, sub(path, key), std::string("`") + key + "` is the rate of `reaction: back_off`, but the reaction is `" +
                                         c.reaction + "`");
      }
      if (c.back_off_speed && c.back_off_force_rate)
        error(loc, sub(path, "back_off_force_rate"),
              "give one back-off rate: `back_off_speed` (setpoint units per s) or `back_off_force_rate` (N/s), not both");
      // a `feature` constraint names one of the task's features
      if (c.impl.type == "feature" && c.impl.params.IsMap()) {
        const YAML::Node& params = c.impl.params;
        const YAML::Node f = params["feature"];
        if (f.IsDefined() && f.IsScalar()) {
          const std::string name = f.Scalar();
          if (name == kTimeInPhaseFeature || features_.count(name)) {
            used_features_.insert(name);
          } else {
            std::vector<std::string> known;
            for (const auto& ft : task_.features) known.push_back(ft.name);
            error(loc_of(f, loc.file), sub(path, "feature"), "unknown feature `" + name + "`" + did_you_mean(name, known));
          }
        }
      }
    }
  }

  static std::set<std::string> hard_constraint_events(const PhaseSpec& p) {
    std::set<std::string> out;
    for (const auto& c : p.constraints)
      if (c.hard && !c.event.empty()) out.insert(c.event);
    return out;
  }

  void check_exit_event(const PhaseSpec& p, const ExitSpec& e, const std::set<std::string>& hard_events,
                        const SourceLoc& loc, const std::string& path) {
    const std::string& ev = e.event;
    if (events_.count(ev) || hard_events.count(ev)) return;
    if (const BuiltinEvent* b = find_builtin_event(ev)) {
      if (!b->offered(p)) error(loc, path, "exit on `" + ev + "`, but the phase has no " + b->needs);
      return;
    }
    for (const auto& c : p.constraints) {
      if (c.event == ev && !c.hard) {
        error(loc, path, "exit on `" + ev + "`, but constraint `" + c.name + "` has no `hard` limit, so it never fires");
        return;
      }
    }
    // a manager exits on the outcomes of its chains; success needs every chain
    std::set<std::string> outcomes;
    if (p.type == PhaseType::kManager) {
      for (const auto& c : p.chains) {
        auto o = chain_outcomes(c);
        outcomes.insert(o.begin(), o.end());
      }
      if (ev == kSuccessOutcome) {
        for (const auto& c : p.chains) {
          if (!chain_outcomes(c).count(kSuccessOutcome)) {
            error(loc, path, "exit on outcome `success`, but chain `" + c.name + "` cannot reach success");
            return;
          }
        }
        if (!p.chains.empty()) return;
      } else if (outcomes.count(ev)) {
        return;
      }
    }
    std::vector<std::string> known;
    for (const auto& x : task_.events) known.push_back(x.name);
    known.insert(known.end(), hard_events.begin(), hard_events.end());
    known.insert(known.end(), outcomes.begin(), outcomes.end());
    for (const BuiltinEvent& b : builtin_events())
      if (b.offered(p)) known.push_back(b.name);
    std::string msg = "unknown exit event `" + ev + "`" + did_you_mean(ev, known);
    if (p.type == PhaseType::kManager) msg += " (a manager exits on declared events and on its chains' outcomes)";
    error(loc, path, msg);
  }

  void check_target(const PhaseSpec& p, const ChainSpec* chain, const TargetSpec& t, const SourceLoc& at,
                    const std::string& path, const char* what) {
    const SourceLoc& loc = t.loc.line > 0 ? t.loc : at;
    switch (t.kind) {
      case TargetSpec::Kind::kNone:
        if (std::string(what) == "exit") error(loc, path, "the exit leads nowhere: give a phase or an outcome");
        return;
      case TargetSpec::Kind::kOutcome:
        if (t.name.empty()) error(loc, path, "expected an outcome name");
        return;
      case TargetSpec::Kind::kPhase:
        break;
    }
    if (&p == root_) {
      error(loc, path, "the root phase belongs to no chain; its exits can only report outcomes");
      return;
    }
    auto it = phases_.find(t.name);
    if (it == phases_.end()) {
      const std::vector<std::string>& near = chain ? chain->phases : phase_names_;
      error(loc, path, "unknown phase `" + t.name + "`" + did_you_mean(t.name, near));
      return;
    }
    if (chain && !in_chain(*chain, t.name))
      error(loc, path,
            "phase `" + t.name + "` is not in chain `" + chain->name + "` (an exit leads to a phase of its own chain)");
  }

  // --- chains of one manager ---

  void check_manager_chains(const PhaseSpec& m) {
    std::vector<std::set<std::string>> owned;
    for (const auto& c : m.chains) {
      check_reachable(m, c);
      check_loops(m, c);
      std::set<const PhaseSpec*> visiting{&m};
      owned.push_back(chain_fingers(c, visiting));
    }
    // parallel chains command disjoint fingers
    for (std::size_t j = 1; j < m.chains.size(); ++j) {
      for (std::size_t i = 0; i < j; ++i) {
        for (const auto& f : owned[j]) {
          if (!owned[i].count(f)) continue;
          error(m.chains[j].loc, chain_path(m, m.chains[j]),
                "chains `" + m.chains[i].name + "` and `" + m.chains[j].name + "` of `" + m.name +
                    "` run in parallel and both command finger `" + f + "`");
        }
        if (hand_) check_shared_dofs(m, m.chains[i], owned[i], m.chains[j], owned[j]);
      }
    }
  }

  // parallel chains command fingers that share no dof: a gripper's fingers on one motor
  // (mimic joints) cannot follow two chains' commands
  void check_shared_dofs(const PhaseSpec& m, const ChainSpec& a, const std::set<std::string>& fa,
                         const ChainSpec& b, const std::set<std::string>& fb) {
    for (const auto& g : fb) {
      const int gi = hand_->finger_index(g);
      if (gi < 0 || fa.count(g)) continue;  // unknown, or reported above
      for (const auto& f : fa) {
        const int fi = hand_->finger_index(f);
        if (fi < 0) continue;
        const auto& df = hand_->fingers()[static_cast<std::size_t>(fi)].dofs;
        for (int d : hand_->fingers()[static_cast<std::size_t>(gi)].dofs) {
          if (std::find(df.begin(), df.end(), d) == df.end()) continue;
          error(b.loc, chain_path(m, b),
                "chains `" + a.name + "` and `" + b.name + "` of `" + m.name + "` run in parallel and command fingers `" +
                    f + "` and `" + g + "`, which share joint `" + hand_->dof_joint(d).name +
                    "` (one motor): command both fingers from one chain, e.g. one phase with `fingers: [" + f + ", " +
                    g + "]`");
          break;
        }
      }
    }
  }

  // the fingers a chain commands: those of its phases, through nested managers
  std::set<std::string> chain_fingers(const ChainSpec& c, std::set<const PhaseSpec*>& visiting) {
    std::set<std::string> out;
    for (const auto& name : c.phases) {
      auto it = phases_.find(name);
      if (it == phases_.end()) continue;
      const PhaseSpec& p = *it->second;
      out.insert(p.fingers.begin(), p.fingers.end());
      if (p.type != PhaseType::kManager || &p == root_) continue;  // the root in a chain: reported already
      if (!visiting.insert(&p).second) {
        if (reported_nesting_.insert(&p).second)
          error(p.loc, p.path, "manager phase `" + p.name + "` contains itself through its chains");
        continue;
      }
      for (const auto& sc : p.chains) {
        auto f = chain_fingers(sc, visiting);
        out.insert(f.begin(), f.end());
      }
      visiting.erase(&p);
    }
    return out;
  }

  // every phase of a chain can be reached from its entry
  void check_reachable(const PhaseSpec& m, const ChainSpec& c) {
    if (!in_chain(c, c.entry)) return;  // reported already
    std::set<std::string> seen{c.entry};
    std::vector<std::string> todo{c.entry};
    while (!todo.empty()) {
      const std::string name = todo.back();
      todo.pop_back();
      auto it = phases_.find(name);
      if (it == phases_.end()) continue;
      for (const auto& e : it->second->exits) {
        for (const TargetSpec* t : {&e.to, &e.exhausted}) {
          if (t->kind != TargetSpec::Kind::kPhase || !in_chain(c, t->name)) continue;
          if (seen.insert(t->name).second) todo.push_back(t->name);
        }
      }
    }
    for (const auto& name : c.phases) {
      if (seen.count(name)) continue;
      auto it = phases_.find(name);
      if (it == phases_.end() || !owner_.count(name) || owner_.at(name).chain != &c) continue;
      error(it->second->loc, it->second->path,
            "phase `" + name + "` cannot be reached from `" + c.entry + "`, the entry of chain `" + c.name + "` of `" +
                m.name + "`");
    }
  }

  // arcs without a retry budget must not form a loop
  void check_loops(const PhaseSpec& m, const ChainSpec& c) {
    std::map<std::string, int> state;  // 0 new, 1 on the stack, 2 done
    std::vector<std::string> stack;
    std::set<std::string> reported;
    std::function<void(const std::string&)> visit = [&](const std::string& name) {
      state[name] = 1;
      stack.push_back(name);
      auto it = phases_.find(name);
      if (it != phases_.end()) {
        for (const auto& e : it->second->exits) {
          std::vector<const TargetSpec*> arcs;
          if (e.retries < 0) arcs.push_back(&e.to);
          arcs.push_back(&e.exhausted);  // taken without limit once the budget is spent
          for (const TargetSpec* t : arcs) {
            if (t->kind != TargetSpec::Kind::kPhase || !in_chain(c, t->name) || !phases_.count(t->name)) continue;
            const int s = state[t->name];
            if (s == 0) {
              visit(t->name);
            } else if (s == 1) {
              auto from = std::find(stack.begin(), stack.end(), t->name);
              std::vector<std::string> cycle(from, stack.end());
              cycle.push_back(t->name);
              const std::string text = join(cycle, " -> ");
              if (reported.insert(text).second)
                error(c.loc, chain_path(m, c),
                      "loop without a retry budget: " + text + " (give one of its exits `retries` and `exhausted`)");
            }
          }
        }
      }
      stack.pop_back();
      state[name] = 2;
    };
    std::vector<std::string> order;
    if (in_chain(c, c.entry)) order.push_back(c.entry);
    order.insert(order.end(), c.phases.begin(), c.phases.end());
    for (const auto& name : order)
      if (phases_.count(name) && state[name] == 0) visit(name);
  }

  // --- task-wide ---

  void check_safe_phase() {
    if (task_.safe_phase.empty()) return;
    auto it = phases_.find(task_.safe_phase);
    if (it == phases_.end()) {
      error(task_.loc, "task.safe_phase",
            "the safe phase `" + task_.safe_phase + "` does not exist" + did_you_mean(task_.safe_phase, phase_names_));
      return;
    }
    if (it->second->type != PhaseType::kAction)
      error(task_.loc, "task.safe_phase", "the safe phase `" + task_.safe_phase + "` must be an action phase");
  }

  void warn_unused() {
    for (const auto& e : task_.events)
      if (!monitored_.count(e.name) && events_[e.name] == &e)
        warning(e.loc, e.path, "event `" + e.name + "` is not monitored by any phase (no exit or alert uses it)");
    for (const auto& f : task_.features)
      if (!used_features_.count(f.name) && f.name != kTimeInPhaseFeature && features_[f.name] == &f)
        warning(f.loc, f.path, "feature `" + f.name + "` is not used by any event");
  }

  // --- plugins, through the registry ---

  template <class Make>
  auto guarded(const PluginSpec& spec, Make make) -> decltype(make()) {
    try {
      return make();
    } catch (const std::exception& e) {
      error(spec.loc, spec.path, "internal error while building `" + spec.type + "`: " + e.what());
      return nullptr;
    }
  }

  // a `feature` constraint whose feature check_constraints reported unknown already
  bool unknown_constraint_feature(const ConstraintSpec& c) const {
    if (c.impl.type != "feature" || !c.impl.params.IsMap()) return false;
    const YAML::Node& params = c.impl.params;
    const YAML::Node f = params["feature"];
    return f.IsDefined() && f.IsScalar() && f.Scalar() != kTimeInPhaseFeature && !features_.count(f.Scalar());
  }

  void build_plugins() {
    const double hz = task_.control_rate_hz;
    const double period_s = hz >= kMinControlRateHz && hz <= kMaxControlRateHz ? 1.0 / hz : 1e-3;  // else reported
    // the data manager's feature order: the task's features as declared
    std::vector<std::string> feature_names;
    for (const auto& f : task_.features) feature_names.push_back(f.name);
    for (const auto& f : task_.features) {
      if (!f.impl.present()) continue;
      BuildContext ctx(*hand_);
      ctx.control_period_s = period_s;
      guarded(f.impl, [&] { return registry_->make_feature(f.impl, ctx, out_); });
    }
    for (const auto& p : task_.phases) {
      if (p.type != PhaseType::kAction) continue;
      // feature names stay unset: check_constraints reports unknown features, once
      BuildContext ctx(*hand_);
      ctx.phase = &p;
      ctx.control_period_s = period_s;
      for (const auto& name : p.fingers) {
        const int i = hand_->finger_index(name);
        if (i >= 0) ctx.fingers.push_back(i);
      }
      ctx.dofs = dofs_of(*hand_, ctx.fingers);
      bool law_ok = true;
      // the compiler gives the fingers of a phase to its law
      if (!p.law.present() && !p.fingers.empty())
        error(p.loc, sub(p.path, "law"), "an action phase that commands fingers needs a control law (`law:`)");
      if (p.law.present()) {
        auto law = guarded(p.law, [&] { return registry_->make_law(p.law, ctx, out_); });
        law_ok = law != nullptr;
        if (law) {
          ctx.law_motion_size = law->motion_size();
          ctx.law_force_size = law->force_size();
        }
      }
      // setpoint parts depend on the law's size: skip them when the law is broken
      if (law_ok && p.law.present()) {
        if (p.trajectory.present())
          guarded(p.trajectory, [&] { return registry_->make_trajectory(p.trajectory, ctx, out_); });
        if (p.startup.present())
          guarded(p.startup, [&] { return registry_->make_startup_action(p.startup, ctx, out_); });
        for (const auto& a : p.alerts)
          if (a.second.present())
            guarded(a.second, [&] { return registry_->make_alert_action(a.second, ctx, out_); });
      }
      // as the compiler builds them: feature constraints see the task's features by name
      ctx.feature_names = &feature_names;
      for (const auto& c : p.constraints)
        if (c.impl.present() && !unknown_constraint_feature(c))
          guarded(c.impl, [&] { return registry_->make_constraint(c.impl, ctx, out_); });
    }
  }

  void error(const SourceLoc& loc, const std::string& path, const std::string& msg) { out_.error(loc, path, msg); }
  void warning(const SourceLoc& loc, const std::string& path, const std::string& msg) {
    out_.warning(loc, path, msg);
  }

  const TaskSpec& task_;
  const HandModel* hand_;
  const Registry* registry_;
  Diagnostics& out_;
  const PhaseSpec* root_ = nullptr;
  std::map<std::string, const PhaseSpec*> phases_;  // the first phase of each name
  std::vector<std::string> phase_names_;
  std::map<std::string, const FeatureSpec*> features_;
  std::map<std::string, const EventSpec*> events_;
  std::map<std::string, Owner> owner_;
  std::set<std::string> monitored_;
  std::set<std::string> used_features_;
  std::set<const PhaseSpec*> reported_nesting_;
};

}  // namespace

void check_task(const TaskSpec& task, const HandModel* hand, const Registry* registry, Diagnostics& out) {
  TaskChecker(task, hand, registry, out).run();
}

}  // namespace dexphase::control

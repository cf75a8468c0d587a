#include "dexphase/control/core/task.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>

#include "dexphase/control/core/builtin_event.hpp"
#include "dexphase/control/core/data_manager.hpp"
#include "dexphase/control/spec/task_check.hpp"

namespace dexphase::control {

// Builds a Task from a spec that passes check_task: the same check as `dexphase check`
// (structure, names against the hand, every plugin built once through the registry), so
// that a task compiles exactly when it checks. The diagnostics the building below can
// still add guard against a check that fell behind; none of them should ever fire.
class TaskCompiler {
 public:
  TaskCompiler(const TaskSpec& spec, const HandModel& hand, const Registry& registry, DataManager& dm)
      : spec_(spec), hand_(hand), registry_(registry), dm_(dm), task_(new Task()) {}

  std::unique_ptr<Task> run() {
    check_task(spec_, &hand_, &registry_, diags_);
    if (diags_.has_errors()) throw LoadError(diags_);
    task_->intern_outcome(kSuccessOutcome);
    build_features();
    build_events();
    find_parents();
    build_phases();
    if (diags_.has_errors()) throw LoadError(diags_);
    build_chains();
    build_exits_and_parts();
    if (diags_.has_errors()) throw LoadError(diags_);
    for (std::size_t o = 0; o < task_->outcome_names_.size(); ++o)
      task_->outcome_events_.push_back(task_->intern_event(task_->outcome_names_[o]));
    for (auto& p : task_->phases_)
      if (auto* m = dynamic_cast<ManagerPhase*>(p.get())) m->set_outcome_events(task_->outcome_events_);
    return std::move(task_);
  }

 private:
  void build_features() {
    for (const FeatureSpec& f : spec_.features) {
      BuildContext ctx{hand_};
      ctx.control_period_s = spec_.control_period_s();
      const Registry::FeatureType* type = registry_.feature(f.impl.type);
      auto made = registry_.make_feature(f.impl, ctx, diags_);
      if (!made) continue;
      dm_.add_feature(f.name, type->kind, std::move(made));
    }
  }

  int feature_of(const EventTermSpec& t) {
    if (t.feature == kTimeInPhaseFeature) return -1;
    const int i = dm_.feature_index(t.feature);
    if (i < 0) diags_.error(t.loc, t.path, "unknown feature `" + t.feature + "`");
    return i;
  }

  void build_events() {
    for (const EventSpec& e : spec_.events) {
      std::vector<Event::Term> sensor, context;
      for (const auto& t : e.sensor) sensor.push_back({feature_of(t), t.weight, t.cdf});
      for (const auto& t : e.context) context.push_back({feature_of(t), 1.0, t.cdf});
      try {
        task_->events_.push_back(
            std::make_unique<Event>(e.name, e.preparatory, e.commitment, e.hysteresis, sensor, context,
                                    Event::persistence_ticks_of(e.persistence_s, spec_.control_rate_hz)));
      } catch (const std::invalid_argument& ex) {
        diags_.error(e.loc, e.path, ex.what());
        task_->events_.push_back(nullptr);
      }
      task_->intern_event(e.name);
    }
    for (const BuiltinEvent& b : builtin_events()) task_->intern_event(b.name);
  }

  // phase name -> the manager holding it, for paths
  void find_parents() {
    for (const PhaseSpec& p : spec_.phases)
      for (const ChainSpec& c : p.chains)
        for (const std::string& n : c.phases) parent_[n] = p.name;
  }

  std::string path_of(const std::string& name) {
    std::string path = name;
    std::string at = name;
    for (int guard = 0; guard < 64; ++guard) {
      auto it = parent_.find(at);
      if (it == parent_.end()) break;
      at = it->second;
      path = at + "/" + path;
    }
    return path;
  }

  std::vector<int> fingers_of(const PhaseSpec& p) {
    std::vector<int> out;
    for (const std::string& f : p.fingers) {
      const int i = hand_.finger_index(f);
      if (i < 0) {
        std::string names;
        for (const auto& fg : hand_.fingers()) names += (names.empty() ? "" : ", ") + fg.name;
        diags_.error(p.loc, p.path + ".fingers", "unknown finger `" + f + "`; the hand's fingers are " + names);
      } else {
        out.push_back(i);
      }
    }
    return out;
  }

  void build_phases() {
    for (std::size_t i = 0; i < spec_.phases.size(); ++i) {
      const PhaseSpec& p = spec_.phases[i];
      const PhaseIndex index(static_cast<int>(i));
      if (p.type == PhaseType::kManager) {
        task_->phases_.push_back(std::make_unique<ManagerPhase>(p.name, path_of(p.name), index, task_->success_outcome()));
      } else {
        std::vector<int> fingers = fingers_of(p);
        std::vector<int> dofs = dofs_of(hand_, fingers);
        task_->phases_.push_back(std::make_unique<ActionPhase>(p.name, path_of(p.name), index, fingers, dofs));
      }
      Phase& ph = *task_->phases_.back();
      ph.set_timeout(p.timeout_s);
      if (!p.outcome.empty()) ph.set_outcome(task_->intern_outcome(p.outcome));
    }
    const std::string root = spec_.root.empty() ? "Top" : spec_.root;
    Phase* r = task_->find_phase(root);
    task_->root_ = dynamic_cast<ManagerPhase*>(r);
    if (!task_->root_) diags_.error(spec_.loc, "task.root", "the root `" + root + "` must be a manager phase");
    if (!spec_.safe_phase.empty()) {
      task_->safe_ = dynamic_cast<ActionPhase*>(task_->find_phase(spec_.safe_phase));
      if (!task_->safe_)
        diags_.error(spec_.loc, "task.safe_phase", "the safe phase `" + spec_.safe_phase + "` must be an action phase");
    }
  }

  void build_chains() {
    for (std::size_t i = 0; i < spec_.phases.size(); ++i) {
      const PhaseSpec& p = spec_.phases[i];
      auto* m = dynamic_cast<ManagerPhase*>(task_->phases_[i].get());
      if (!m) continue;
      for (const ChainSpec& cs : p.chains) {
        task_->chains_.push_back(
            std::make_unique<Chain>(cs.name, m, static_cast<int>(task_->chains_.size())));
        Chain* c = task_->chains_.back().get();
        for (const std::string& n : cs.phases) {
          Phase* ph = task_->find_phase(n);
          c->add_phase(ph);
          ph->set_chain(c);
        }
        c->set_entry(task_->find_phase(cs.entry));
        m->add_chain(c);
      }
    }
    // fingers of each chain (union over its phases, through managers)
    for (auto& c : task_->chains_) c->set_fingers(chain_fingers(*c));
  }

  std::vector<int> chain_fingers(const Chain& c) {
    std::vector<int> out;
    for (Phase* p : c.phases()) {
      if (auto* a = dynamic_cast<ActionPhase*>(p)) {
        for (int f : a->fingers()) out.push_back(f);
      } else if (auto* m = dynamic_cast<ManagerPhase*>(p)) {
        for (Chain* sub : m->chains())
          for (int f : chain_fingers(*sub)) out.push_back(f);
      }
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

  Target target_of(const TargetSpec& t, const Chain* chain) {
    Target out;
    if (t.kind == TargetSpec::Kind::kPhase) {
      out.phase = task_->find_phase(t.name);
      if (out.phase && out.phase->chain() != chain) out.phase = nullptr;
    } else if (t.kind == TargetSpec::Kind::kOutcome) {
      out.outcome = task_->intern_outcome(t.name);
    }
    return out;
  }

  void build_exits_and_parts() {
    for (std::size_t i = 0; i < spec_.phases.size(); ++i) {
      const PhaseSpec& p = spec_.phases[i];
      Phase& ph = *task_->phases_[i];
      auto* action = dynamic_cast<ActionPhase*>(&ph);
      std::vector<std::string> constraint_events;
      if (action) constraint_events = build_action_parts(p, *action);
      for (const ExitSpec& es : p.exits) {
        Exit e;
        e.event_name = task_->intern_event(es.event);
        const Event* declared = task_->find_event(es.event);
        int constraint = -1;
        for (std::size_t k = 0; k < constraint_events.size(); ++k)
          if (constraint_events[k] == es.event) constraint = static_cast<int>(k);
        if (declared) {
          e.source = Exit::Source::kEvent;
          e.event = declared;
        } else if (constraint >= 0) {
          e.source = Exit::Source::kConstraint;
          e.constraint = constraint;
        } else if (const BuiltinEvent* b = find_builtin_event(es.event)) {
          e.source = Exit::Source::kBuiltin;
          e.builtin = b;
        } else if (ph.type() == PhaseType::kManager) {
          e.source = Exit::Source::kOutcome;
          e.outcome = task_->intern_outcome(es.event);
        } else {
          diags_.error(es.loc, es.path, "unknown event `" + es.event + "`");
          continue;
        }
        e.to = target_of(es.to, ph.chain());
        e.retries = es.retries;
        e.exhausted = target_of(es.exhausted, ph.chain());
        ph.add_exit(e);
      }
      if (action) attach_alerts(p, *action);
    }
  }

  BuildContext context_for(const PhaseSpec& p, const ActionPhase& a) {
    BuildContext ctx{hand_};
    ctx.phase = &p;
    ctx.fingers = a.fingers();
    ctx.dofs = a.dofs();
    ctx.control_period_s = spec_.control_period_s();
    ctx.feature_names = &dm_.feature_names();
    if (a.law()) {
      ctx.law_motion_size = a.law()->motion_size();
      ctx.law_force_size = a.law()->force_size();
    }
    return ctx;
  }

  // Law, trajectory, startup and constraints; returns the constraints' event names.
  std::vector<std::string> build_action_parts(const PhaseSpec& p, ActionPhase& a) {
    if (p.law.present()) {
      a.set_law(registry_.make_law(p.law, context_for(p, a), diags_));
    } else if (!p.fingers.empty()) {
      diags_.error(p.loc, p.path + ".law", "an action phase that commands fingers needs a control law (`law:`)");
    }
    if (p.trajectory.present()) a.set_trajectory(registry_.make_trajectory(p.trajectory, context_for(p, a), diags_));
    if (p.startup.present()) a.set_startup(registry_.make_startup_action(p.startup, context_for(p, a), diags_));
    std::vector<std::string> events;
    for (const ConstraintSpec& c : p.constraints) {
      auto q = registry_.make_constraint(c.impl, context_for(p, a), diags_);
      const Registry::ConstraintType* type = registry_.constraint(c.impl.type);
      // check_task refused any other word
      Constraint::Reaction reaction = Constraint::Reaction::kBackOff;
      if (c.reaction == "none") reaction = Constraint::Reaction::kNone;
      if (c.reaction == "hold") reaction = Constraint::Reaction::kHold;
      Constraint::BackOff back_off;
      if (c.back_off_speed) back_off = {*c.back_off_speed, 0.0};
      if (c.back_off_force_rate) back_off = {0.0, *c.back_off_force_rate};
      const std::string event = c.event.empty() ? c.name : c.event;
      events.push_back(event);
      if (!q || !type) continue;
      a.add_constraint(Constraint(c.name, type->natural, std::move(q), c.soft, c.hard, c.upper,
                                  task_->intern_event(event), reaction, back_off));
    }
    return events;
  }

  void attach_alerts(const PhaseSpec& p, ActionPhase& a) {
    for (const auto& [event, plugin] : p.alerts) {
      Exit* exit = nullptr;
      for (Exit& e : a.exits())
        if (task_->event_name(e.event_name) == event) exit = &e;
      if (!exit) {
        diags_.error(plugin.loc, plugin.path, "alert for `" + event + "`, which is not an exit of this phase");
        continue;
      }
      auto action = registry_.make_alert_action(plugin, context_for(p, a), diags_);
      if (action) exit->alert = a.add_alert_action(std::move(action));
      if (alert_cancel(plugin) == "resume") exit->cancel = Exit::Cancel::kResume;
    }
  }

  const TaskSpec& spec_;
  const HandModel& hand_;
  const Registry& registry_;
  DataManager& dm_;
  std::unique_ptr<Task> task_;
  Diagnostics diags_;
  std::map<std::string, std::string> parent_;
};

std::unique_ptr<Task> Task::compile(const TaskSpec& spec, const HandModel& hand, const Registry& registry,
                                    DataManager& dm) {
  return TaskCompiler(spec, hand, registry, dm).run();
}

Phase* Task::find_phase(const std::string& name) const {
  for (const auto& p : phases_)
    if (p->name() == name) return p.get();
  return nullptr;
}

const Event* Task::find_event(const std::string& name) const {
  for (const auto& e : events_)
    if (e && e->name() == name) return e.get();
  return nullptr;
}

namespace {
// the name of no event and of no outcome; at namespace scope, constructed before main: a
// function-local static would be constructed, and its destructor registered (a calloc in
// __cxa_atexit), in the first tick that asks, which may be the tick that ends the task
const std::string kNoName = "-";
}  // namespace

const std::string& Task::event_name(EventIndex i) const {
  const std::string& none = kNoName;
  return (i.is_valid() && i < static_cast<int>(event_names_.size())) ? event_names_[static_cast<std::size_t>(i)]
                                                                      : none;
}

const std::string& Task::outcome_name(OutcomeIndex i) const {
  const std::string& none = kNoName;
  return (i.is_valid() && i < static_cast<int>(outcome_names_.size())) ? outcome_names_[static_cast<std::size_t>(i)]
                                                                        : none;
}

OutcomeIndex Task::outcome_index(const std::string& name) const {
  for (std::size_t i = 0; i < outcome_names_.size(); ++i)
    if (outcome_names_[i] == name) return OutcomeIndex(static_cast<int>(i));
  return OutcomeIndex();
}

EventIndex Task::event_index(const std::string& name) const {
  for (std::size_t i = 0; i < event_names_.size(); ++i)
    if (event_names_[i] == name) return EventIndex(static_cast<int>(i));
  return EventIndex();
}

EventIndex Task::intern_event(const std::string& name) {
  const EventIndex i = event_index(name);
  if (i.is_valid()) return i;
  event_names_.push_back(name);
  return EventIndex(static_cast<int>(event_names_.size()) - 1);
}

OutcomeIndex Task::intern_outcome(const std::string& name) {
  const OutcomeIndex i = outcome_index(name);
  if (i.is_valid()) return i;
  outcome_names_.push_back(name);
  return OutcomeIndex(static_cast<int>(outcome_names_.size()) - 1);
}

}  // namespace dexphase::control

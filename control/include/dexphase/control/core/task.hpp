// Task: the runnable form of a TaskSpec: phases, chains and events as objects, wired
// together, with their plugins built. `compile` checks the spec first (task_check.hpp)
// and throws LoadError with every problem found. One TaskSpec can be compiled any
// number of times (a simulation, a HIL session, a replay).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "dexphase/control/core/action_phase.hpp"
#include "dexphase/control/core/chain.hpp"
#include "dexphase/control/core/event.hpp"
#include "dexphase/control/core/manager_phase.hpp"
#include "dexphase/control/core/registry.hpp"
#include "dexphase/control/spec/task_spec.hpp"

namespace dexphase::control {

class DataManager;

class Task {
 public:
  // Build every part; features are added to `dm`. Throws LoadError.
  static std::unique_ptr<Task> compile(const TaskSpec& spec, const HandModel& hand, const Registry& registry,
                                       DataManager& dm);

  ManagerPhase& root() { return *root_; }
  const ManagerPhase& root() const { return *root_; }
  ActionPhase* safe_phase() const { return safe_; }

  const std::vector<std::unique_ptr<Phase>>& phases() const { return phases_; }
  const std::vector<std::unique_ptr<Chain>>& chains() const { return chains_; }
  const std::vector<std::unique_ptr<Event>>& events() const { return events_; }
  Phase* find_phase(const std::string& name) const;
  const Event* find_event(const std::string& name) const;

  // Names behind the indices in Records.
  const std::vector<std::string>& event_names() const { return event_names_; }
  const std::vector<std::string>& outcome_names() const { return outcome_names_; }
  // "-" for an invalid index
  const std::string& event_name(EventIndex i) const;
  const std::string& outcome_name(OutcomeIndex i) const;
  OutcomeIndex success_outcome() const { return OutcomeIndex(0); }
  OutcomeIndex outcome_index(const std::string& name) const;  // invalid when absent
  EventIndex event_index(const std::string& name) const;      // invalid when absent
  // The event that carries outcome `o` out of a manager (named like the outcome).
  EventIndex outcome_event(OutcomeIndex o) const { return outcome_events_[static_cast<std::size_t>(static_cast<int>(o))]; }

 private:
  Task() = default;
  EventIndex intern_event(const std::string& name);
  OutcomeIndex intern_outcome(const std::string& name);

  std::vector<std::unique_ptr<Phase>> phases_;
  std::vector<std::unique_ptr<Chain>> chains_;
  std::vector<std::unique_ptr<Event>> events_;
  std::vector<std::string> event_names_;
  std::vector<std::string> outcome_names_;
  std::vector<EventIndex> outcome_events_;
  ManagerPhase* root_ = nullptr;
  ActionPhase* safe_ = nullptr;

  friend class TaskCompiler;
};

}  // namespace dexphase::control

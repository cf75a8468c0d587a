// Chain: phases joined by event -> next-phase arcs, with an entry phase, branches, loops
// (each with a retry budget) and terminal outcomes that the parent manager maps to its
// own exits. One phase of a chain is active at a time.
#pragma once

#include <string>
#include <vector>

#include "dexphase/control/core/phase.hpp"

namespace dexphase::control {

class ManagerPhase;

class Chain {
 public:
  Chain(std::string name, ManagerPhase* manager, int index);

  const std::string& name() const { return name_; }
  int index() const { return index_; }
  ManagerPhase* manager() const { return manager_; }
  Phase* entry() const { return entry_; }
  const std::vector<Phase*>& phases() const { return phases_; }
  // Fingers commanded by the chain's phases (union).
  const std::vector<int>& fingers() const { return fingers_; }

  Phase* active() const { return active_; }
  // The outcome the chain reached (invalid: still running). A terminal phase sets it on
  // entry and stays active; an exit into an outcome leaves no phase active.
  OutcomeIndex outcome() const { return outcome_; }

  // --- realtime ---
  // Reset retry budgets and enter the entry phase.
  void start(TickContext& ctx);
  // Exit the active phase (and everything under it).
  void halt(TickContext& ctx);
  // Take `exit` of the active phase, committing its event with `confidence`: spend the
  // retry budget (or take `exhausted`), record the commit, exit, enter the target.
  void commit(TickContext& ctx, Exit& exit, double confidence);

  // --- set-up ---
  void set_entry(Phase* p) { entry_ = p; }
  void add_phase(Phase* p) { phases_.push_back(p); }
  void set_fingers(std::vector<int> f) { fingers_ = std::move(f); }

 private:
  void go(TickContext& ctx, const Target& target, const Phase* from);

  std::string name_;
  ManagerPhase* manager_;
  int index_;
  Phase* entry_ = nullptr;
  std::vector<Phase*> phases_;
  std::vector<int> fingers_;
  Phase* active_ = nullptr;
  OutcomeIndex outcome_;
};

}  // namespace dexphase::control

// ManagerPhase: activates phases in chains. Its sub-chains run in parallel (e.g. one per
// finger) and own disjoint fingers; a chain may hold further managers (hierarchy).
//
// Outcome rule (result, outcome_exit; the executive asks, the manager decides): a
// sub-chain that reaches an outcome other than `success` ends the manager at once with
// that outcome (the first such chain in declaration order; its other chains are halted
// when the manager exits); when every sub-chain has reached `success`, the manager ends
// with `success`. The manager's exits map outcomes to next phases; an outcome it does not
// map ends its own chain with the same outcome (it propagates upward).
#pragma once

#include <vector>

#include "dexphase/control/core/chain.hpp"
#include "dexphase/control/core/phase.hpp"

namespace dexphase::control {

class ManagerPhase final : public Phase {
 public:
  ManagerPhase(std::string name, std::string path, PhaseIndex index, OutcomeIndex success_outcome);

  const std::vector<Chain*>& chains() const { return chains_; }
  void add_chain(Chain* c) { chains_.push_back(c); }

  // The outcome the sub-chains have produced so far under the outcome rule (invalid: not
  // yet).
  OutcomeIndex result() const;
  // The exit that carries result() out of the manager, to be committed in its chain: the
  // exit that maps the outcome, or one into the same outcome of the manager's own chain.
  // Null while there is no result (realtime).
  Exit* outcome_exit();
  // The confidence an outcome exit commits with: the outcome is certain.
  static constexpr double kOutcomeConfidence = 1.0;

  // --- set-up ---
  // The event that names outcome `o` when it leaves a manager unmapped (Task::outcome_event).
  void set_outcome_events(std::vector<EventIndex> events) { outcome_events_ = std::move(events); }

 protected:
  void on_enter(TickContext& ctx, const Phase* from) override;
  void on_exit(TickContext& ctx) override;

 private:
  std::vector<Chain*> chains_;
  OutcomeIndex success_;
  std::vector<EventIndex> outcome_events_;
  Exit pass_;  // the unmapped outcome's exit, filled by outcome_exit
};

}  // namespace dexphase::control

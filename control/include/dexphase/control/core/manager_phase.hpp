// ManagerPhase: activates phases in chains. Its sub-chains run in parallel (e.g. one per
// finger) and own disjoint fingers; a chain may hold further managers (hierarchy).
//
// Outcome rule: a sub-chain that reaches an outcome other than `success` ends the
// manager at once with that outcome (its other chains are halted); when every sub-chain
// has reached `success`, the manager ends with `success`. The manager's exits map
// outcomes to next phases; an outcome it does not map ends its own chain with the same
// outcome (it propagates upward).
#pragma once

#include <vector>

#include "dexphase/control/core/chain.hpp"
#include "dexphase/control/core/phase.hpp"

namespace dexphase::control {

class ManagerPhase final : public Phase {
 public:
  ManagerPhase(std::string name, std::string path, int index, int success_outcome);

  const std::vector<Chain*>& chains() const { return chains_; }
  void add_chain(Chain* c) { chains_.push_back(c); }

  // The outcome the sub-chains have produced so far under the outcome rule (-1: not yet).
  int result() const;

 protected:
  void on_enter(TickContext& ctx, const Phase* from) override;
  void on_exit(TickContext& ctx) override;

 private:
  std::vector<Chain*> chains_;
  int success_;
};

}  // namespace dexphase::control

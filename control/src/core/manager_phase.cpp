#include "dexphase/control/core/manager_phase.hpp"

namespace dexphase::control {

ManagerPhase::ManagerPhase(std::string name, std::string path, int index, int success_outcome)
    : Phase(std::move(name), std::move(path), PhaseType::kManager, index), success_(success_outcome) {}

void ManagerPhase::on_enter(TickContext& ctx, const Phase*) {
  for (Chain* c : chains_) c->start(ctx);
}

void ManagerPhase::on_exit(TickContext& ctx) {
  for (Chain* c : chains_) c->halt(ctx);
}

int ManagerPhase::result() const {
  bool all_success = !chains_.empty();
  for (const Chain* c : chains_) {
    const int o = c->outcome();
    if (o >= 0 && o != success_) return o;  // the first failing chain, in declaration order
    if (o != success_) all_success = false;
  }
  return all_success ? success_ : -1;
}

}  // namespace dexphase::control

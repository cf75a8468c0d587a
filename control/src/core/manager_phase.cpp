#include "dexphase/control/core/manager_phase.hpp"

namespace dexphase::control {

ManagerPhase::ManagerPhase(std::string name, std::string path, PhaseIndex index, OutcomeIndex success_outcome)
    : Phase(std::move(name), std::move(path), PhaseType::kManager, index), success_(success_outcome) {
  pass_.source = Exit::Source::kOutcome;
}

void ManagerPhase::on_enter(TickContext& ctx, const Phase*) {
  for (Chain* c : chains_) c->start(ctx);
}

void ManagerPhase::on_exit(TickContext& ctx) {
  for (Chain* c : chains_) c->halt(ctx);
}

OutcomeIndex ManagerPhase::result() const {
  bool all_success = !chains_.empty();
  for (const Chain* c : chains_) {
    const OutcomeIndex o = c->outcome();
    if (o.is_valid() && o != success_) return o;  // the first failing chain, in declaration order
    if (o != success_) all_success = false;
  }
  return all_success ? success_ : OutcomeIndex();
}

Exit* ManagerPhase::outcome_exit() {
  const OutcomeIndex o = result();
  if (!o.is_valid()) return nullptr;
  for (Exit& e : exits())
    if (e.source == Exit::Source::kOutcome && e.outcome == o) return &e;
  // an outcome the manager does not map ends its own chain with the same outcome
  const auto i = static_cast<std::size_t>(static_cast<int>(o));
  pass_.event_name = i < outcome_events_.size() ? outcome_events_[i] : EventIndex();
  pass_.outcome = o;
  pass_.to = Target{};
  pass_.to.outcome = o;
  return &pass_;
}

}  // namespace dexphase::control

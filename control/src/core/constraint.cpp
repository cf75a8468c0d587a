#include "dexphase/control/core/constraint.hpp"

namespace dexphase::control {

Constraint::Constraint(std::string name, bool natural, std::unique_ptr<ConstraintQuantity> quantity,
                       std::optional<double> soft, std::optional<double> hard, bool upper, EventIndex event,
                       Reaction reaction, BackOff back_off)
    : name_(std::move(name)), natural_(natural), quantity_(std::move(quantity)), soft_(soft), hard_(hard),
      upper_(upper), event_(event), reaction_(reaction), back_off_(back_off) {}

const Constraint::State& Constraint::evaluate(const DataManager& dm, const PhaseView& view) {
  const double v = quantity_->value(dm, view);
  const bool soft = past(v, soft_);
  const bool hard = past(v, hard_);
  state_.soft_onset = soft && !state_.soft;
  state_.hard_onset = hard && !state_.hard;
  state_.soft = soft;
  state_.hard = hard;
  state_.value = v;
  return state_;
}

}  // namespace dexphase::control

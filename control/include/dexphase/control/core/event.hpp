// Event: a confidence in [0, 1], updated each tick from features (paper section 4):
//
//   Psi_k = ( prod_i Psi_i(context_i) ) x ( sum_j w_j Psi_j(sensor_j) ),  sum_j w_j = 1
//
// Context features rule events out; sensor features, noisy, are averaged. With no
// sensor terms the sum factor is 1. An Event is immutable once built: the per-phase
// state (last confidence, alert arming, ticks over commitment) lives in the phase's exits.
//
// Persistence: an event with persistence N ticks commits only once its confidence has
// stayed at or above `commitment` for N ticks after the first tick it got there, i.e. on
// the (N+1)-th consecutive tick at or above; a tick below starts the count again. N = 0
// commits on the first tick at or above (the default).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "dexphase/control/core/cdf.hpp"

namespace dexphase::control {

class DataManager;

class Event {
 public:
  // One (event, feature) pair. `feature` < 0 means the built-in time in phase (s).
  struct Term {
    int feature = -1;
    double weight = 1.0;  // normalised at construction (sensor terms)
    Cdf cdf = Cdf::one();
  };

  // Throws std::invalid_argument on thresholds out of range, non-positive weights or a
  // negative persistence.
  Event(std::string name, double preparatory, double commitment, double hysteresis,
        std::vector<Term> sensor, std::vector<Term> context, std::int64_t persistence_ticks = 0);

  // A scene's `persistence_s` in control ticks: ceil(persistence_s * control_rate_hz),
  // a product within 1e-9 of a whole number counting as that number (0.003 s at 1 kHz is
  // 3 ticks, not 4 from the product's rounding error).
  static std::int64_t persistence_ticks_of(double persistence_s, double control_rate_hz);

  const std::string& name() const { return name_; }
  double preparatory() const { return preparatory_; }
  double commitment() const { return commitment_; }
  double hysteresis() const { return hysteresis_; }
  std::int64_t persistence_ticks() const { return persistence_ticks_; }
  const std::vector<Term>& sensor_terms() const { return sensor_; }
  const std::vector<Term>& context_terms() const { return context_; }

  // This tick's confidence from the data manager's features (realtime).
  double confidence(const DataManager& dm, double time_in_phase_s) const;
  // The same from explicit feature values (for tests and offline tuning).
  double confidence(const std::vector<double>& features, double time_in_phase_s) const;

 private:
  template <class Get>
  double evaluate(Get&& value_of) const;

  std::string name_;
  double preparatory_, commitment_, hysteresis_;
  std::int64_t persistence_ticks_ = 0;
  std::vector<Term> sensor_, context_;
};

}  // namespace dexphase::control

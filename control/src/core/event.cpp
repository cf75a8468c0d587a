#include "dexphase/control/core/event.hpp"

#include <cmath>
#include <stdexcept>

#include "dexphase/control/core/data_manager.hpp"

namespace dexphase::control {

Event::Event(std::string name, double preparatory, double commitment, double hysteresis, std::vector<Term> sensor,
             std::vector<Term> context, std::int64_t persistence_ticks)
    : name_(std::move(name)), preparatory_(preparatory), commitment_(commitment), hysteresis_(hysteresis),
      persistence_ticks_(persistence_ticks), sensor_(std::move(sensor)), context_(std::move(context)) {
  const std::string who = "event `" + name_ + "`: ";
  if (!(preparatory_ >= 0.0 && preparatory_ <= 1.0))
    throw std::invalid_argument(who + "preparatory threshold must lie in [0, 1]");
  if (!(commitment_ >= preparatory_ && commitment_ <= 1.0))
    throw std::invalid_argument(who + "commitment threshold must lie in [preparatory, 1]");
  if (!(hysteresis_ >= 0.0 && hysteresis_ <= preparatory_))
    throw std::invalid_argument(who + "hysteresis must lie in [0, preparatory]");
  if (persistence_ticks_ < 0) throw std::invalid_argument(who + "persistence must be >= 0 ticks");
  double total = 0.0;
  for (const Term& t : sensor_) {
    if (!(t.weight > 0.0)) throw std::invalid_argument(who + "sensor weights must be > 0");
    total += t.weight;
  }
  for (Term& t : sensor_) t.weight /= total;
}

std::int64_t Event::persistence_ticks_of(double persistence_s, double control_rate_hz) {
  const double ticks = persistence_s * control_rate_hz;
  const double whole = std::round(ticks);
  return static_cast<std::int64_t>(std::abs(ticks - whole) <= 1e-9 ? whole : std::ceil(ticks));
}

template <class Get>
double Event::evaluate(Get&& value_of) const {
  double context = 1.0;
  for (const Term& t : context_) context *= t.cdf(value_of(t.feature));
  if (sensor_.empty()) return context;
  double sensor = 0.0;
  for (const Term& t : sensor_) sensor += t.weight * t.cdf(value_of(t.feature));
  return context * sensor;
}

double Event::confidence(const DataManager& dm, double time_in_phase_s) const {
  return evaluate([&](int f) { return f < 0 ? time_in_phase_s : dm.feature(f); });
}

double Event::confidence(const std::vector<double>& features, double time_in_phase_s) const {
  return evaluate([&](int f) { return f < 0 ? time_in_phase_s : features.at(static_cast<std::size_t>(f)); });
}

}  // namespace dexphase::control

#include "dexphase/record/event_confidences.hpp"

#include <algorithm>

namespace dexphase::record {

using namespace control;  // the framework's types, whose confidences this reads

EventConfidences::EventConfidences(const Task& task) : task_(task) {
  conf_.assign(task.event_names().size(), 0.0);
  seen_.reserve(task.phases().size());
  for (const auto& p : task.phases()) seen_.push_back(p->committed().count);
  fresh_.assign(task.phases().size(), 0);
}

void EventConfidences::update() {
  std::fill(conf_.begin(), conf_.end(), 0.0);
  for (std::size_t i = 0; i < task_.phases().size(); ++i) {
    const Phase& p = *task_.phases()[i];
    const Phase::Commitment& k = p.committed();
    fresh_[i] = k.count != seen_[i];
    if (fresh_[i]) {
      seen_[i] = k.count;
      if (k.event.is_valid()) {
        double& c = conf_[static_cast<std::size_t>(k.event)];
        c = std::max(c, k.confidence);
      }
    }
    if (!p.active()) continue;
    for (const Exit& e : p.exits()) {
      if (!e.event_name.is_valid()) continue;
      double& c = conf_[static_cast<std::size_t>(e.event_name)];
      c = std::max(c, e.confidence);
    }
  }
}

const Phase::Commitment* EventConfidences::new_commitment(PhaseIndex phase) const {
  if (!phase.is_valid() || static_cast<std::size_t>(phase) >= fresh_.size() || !fresh_[static_cast<std::size_t>(phase)])
    return nullptr;
  return &task_.phases()[static_cast<std::size_t>(phase)]->committed();
}

}  // namespace dexphase::record

// EventConfidences: per event of a task, the confidence a tick shows for it (the
// signals' `conf.<event>` columns, docs/outputs.md): the largest confidence among the
// active phases' exits that monitor it and, since a phase resets its exits when it
// leaves, the confidence of every commitment made since the previous update
// (Phase::committed()).
#pragma once

#include <cstdint>
#include <vector>

#include "dexphase/control/core/task.hpp"

namespace dexphase::record {

class EventConfidences {
 public:
  // `task` must outlive this object. Commitments made before construction are not new.
  explicit EventConfidences(const control::Task& task);

  // Read this tick's confidences (realtime: no allocation; after exec.tick).
  void update();

  // per event index (Task::event_names() order), as of the last update; 0 before it
  const std::vector<double>& values() const { return conf_; }
  double operator[](control::EventIndex e) const { return conf_[static_cast<std::size_t>(e)]; }
  // The commitment out of `phase` when the last update saw it new (the phase committed
  // since the update before), else null.
  const control::Phase::Commitment* new_commitment(control::PhaseIndex phase) const;

 private:
  const control::Task& task_;
  std::vector<double> conf_;
  std::vector<std::uint64_t> seen_;  // per phase: Phase::Commitment::count at the last update
  std::vector<char> fresh_;          // per phase: the last update saw a new commitment
};

}  // namespace dexphase::record

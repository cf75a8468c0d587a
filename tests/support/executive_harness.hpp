// Test support: an Executive driven tick by tick against a ScriptedHand (task_builder.hpp),
// 1 kHz, with the records it wrote at hand.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "dexphase/control/core/executive.hpp"
#include "support/task_builder.hpp"

namespace dexphase::testing {

inline constexpr double kDt = 1e-3;

// the time of control tick `tick`
inline std::chrono::nanoseconds at(int tick) {
  return std::chrono::nanoseconds(static_cast<std::int64_t>(tick) * 1'000'000);
}

struct Harness {
  explicit Harness(TaskSpec& spec, const HandModel& hand = two_finger_hand())
      : hand_model(hand), backend(hand), exec(spec, hand, backend.layout()) {
    backend.activate(nullptr);
    frame.resize(backend.layout());
  }
  // one tick; returns the command written
  const HandCommand& step() {
    backend.advance(tick * kDt);
    backend.read(frame);
    backend.write(exec.tick(at(tick), frame));
    ++tick;
    return backend.last_command();
  }
  // run until `ticks` ticks have been made in total (or the task ends)
  void run_to(int ticks) {
    while (tick < ticks && !exec.finished()) step();
  }
  std::vector<Record> of_kind(RecordKind k) const {
    std::vector<Record> out;
    for (const Record& r : exec.recorder().records())
      if (r.kind == k) out.push_back(r);
    return out;
  }
  std::string name_of(int phase) const {
    return phase < 0 ? std::string("-") : exec.task().phases()[static_cast<std::size_t>(phase)]->name();
  }
  std::string event_of(const Record& r) const { return exec.task().event_name(r.event); }
  // "A -(event)-> B" for every commit, in order
  std::vector<std::string> commits() const {
    std::vector<std::string> out;
    for (const Record& r : of_kind(RecordKind::kCommit))
      out.push_back(name_of(r.phase) + " -(" + event_of(r) + ")-> " +
                    (r.phase_to >= 0 ? name_of(r.phase_to) : "[" + exec.task().outcome_name(r.outcome) + "]"));
    return out;
  }

  const HandModel& hand_model;
  ScriptedHand backend;
  Executive exec;
  SensorFrame frame;
  int tick = 0;
};

}  // namespace dexphase::testing

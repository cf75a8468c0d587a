// DdsEventMonitor: watches a controller's sessions on the bus, as a logger, a dashboard
// or `dexphase monitor` does: the event records the controller publishes on
// <prefix>/events (commits, alerts, startup ends, constraint violations, spent budgets,
// the safe phase, the task's end; reliable) and the session channel <prefix>/session
// (activate, accept, refuse, stop, from either side). It writes nothing on the bus, so
// any number of monitors may watch one session. Not realtime.
//
// Both topics are transient-local: a monitor that joins during a session still gets what
// the writers still hold: the last 4096 event records of the controller's writer (every
// record of a session that wrote no more), the last 16 session messages of the controller
// and the latest one of the plant; nothing of a writer that is gone (a controller that
// exited). Records and session messages come on two topics, each in its writer's order
// but not ordered against each other; the controller waits for the records'
// acknowledgement before it sends its stop (dexphase monitor --once also drains after it).
#pragma once

#include <chrono>
#include <memory>
#include <optional>

#include "dexphase/bridge/dds/codec.hpp"
#include "dexphase/bridge/dds/dds_options.hpp"
#include "dexphase/hil/link.hpp"

namespace dexphase::bridge::dds {

class DdsEventMonitor {
 public:
  struct Item {
    enum class Kind { kEvent, kSession };
    Kind kind = Kind::kEvent;
    EventSample event;           // kEvent
    hil::SessionMessage session; // kSession
  };

  // Throws std::runtime_error when DDS cannot start (the message says why).
  explicit DdsEventMonitor(const DdsOptions& options);
  ~DdsEventMonitor();
  DdsEventMonitor(const DdsEventMonitor&) = delete;
  DdsEventMonitor& operator=(const DdsEventMonitor&) = delete;

  // The next item in arrival order, waiting up to `timeout`; nullopt when none came.
  std::optional<Item> next(std::chrono::nanoseconds timeout);
  // Samples that did not decode (an unknown record kind).
  std::uint64_t bad_samples() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace dexphase::bridge::dds

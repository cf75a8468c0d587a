// DdsEventMonitor: watches a controller's sessions on the bus, as a logger, a dashboard
// or `dexphase monitor` does: the event records the controller publishes on
// <prefix>/events (commits, alerts, startup ends, constraint violations, spent budgets,
// the safe phase, the task's end; reliable) and the session channel <prefix>/session
// (activate, accept, refuse, stop, from either side). It writes nothing on the bus, so
// any number of monitors may watch one session. Not realtime.
//
// The events topic is volatile: a monitor sees the records published after it matched the
// controller's writer (discovery on loopback takes tens of milliseconds); start it before
// the controller to see a whole session. Session messages are transient-local (the last 16
// of a writer that is still there).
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

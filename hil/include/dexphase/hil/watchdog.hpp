// Watchdog: expires when it has not been fed for longer than its timeout. Pure and
// realtime (no clock of its own: the caller passes the time it already read).
#pragma once

#include <chrono>

namespace dexphase::hil {

class Watchdog {
 public:
  explicit Watchdog(std::chrono::nanoseconds timeout = std::chrono::milliseconds(50)) : timeout_(timeout) {}

  void feed(std::chrono::nanoseconds now) {
    last_ = now;
    fed_ = true;
  }
  // Never fed counts as fed at `arm` time: call arm() when the watched stream should start.
  void arm(std::chrono::nanoseconds now) { feed(now); }
  bool expired(std::chrono::nanoseconds now) const { return fed_ && now - last_ > timeout_; }
  std::chrono::nanoseconds age(std::chrono::nanoseconds now) const { return fed_ ? now - last_ : std::chrono::nanoseconds(0); }
  std::chrono::nanoseconds timeout() const { return timeout_; }

 private:
  std::chrono::nanoseconds timeout_;
  std::chrono::nanoseconds last_{0};
  bool fed_ = false;
};

}  // namespace dexphase::hil

// The real-time loop's clock: absolute deadlines on CLOCK_MONOTONIC (clock_nanosleep with
// TIMER_ABSTIME, so a late cycle never shifts the ones after it), and the optional
// real-time set-up of the process (SCHED_FIFO, mlockall).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace dexphase::hil {

// CLOCK_MONOTONIC now (realtime).
std::chrono::nanoseconds monotonic_now();

struct RtOptions {
  bool realtime = false;  // ask for SCHED_FIFO and mlockall
  int priority = 80;      // SCHED_FIFO priority (1..99)
};

// Apply `options` to the calling thread / process (not realtime). Returns an empty string
// when everything asked for was applied (or nothing was asked), otherwise a warning that
// says what was not permitted and why, e.g.
//   "SCHED_FIFO priority 80 not permitted (Operation not permitted): running with the
//    normal scheduler; deadlines may be missed (run as root or grant CAP_SYS_NICE / rtprio)"
// A ThreadSanitizer build never applies either (the warning says so): the sanitizer's
// runtime spins on locks that its own normal-priority thread may hold.
std::string apply_realtime(const RtOptions& options);

// Periodic wake-ups at start + k * period.
class PeriodicClock {
 public:
  explicit PeriodicClock(std::chrono::nanoseconds period) : period_(period) {}

  // The first deadline is `first` (monotonic time); cycle 0 starts there.
  void start(std::chrono::nanoseconds first);
  // Sleep until the next deadline (realtime: clock_nanosleep, TIMER_ABSTIME, EINTR
  // resumed). When the caller is already past it by a whole period or more, the missed
  // deadlines are skipped (counted in skipped()) and the loop re-aligns on the grid.
  // Returns the deadline woken for.
  std::chrono::nanoseconds wait();

  std::chrono::nanoseconds period() const { return period_; }
  std::chrono::nanoseconds start_time() const { return start_; }
  std::chrono::nanoseconds deadline() const { return deadline_; }  // the current cycle's deadline
  std::chrono::nanoseconds woke() const { return woke_; }          // when wait() returned
  std::uint64_t cycle() const { return cycle_; }                    // index of the current cycle on the grid
  std::uint64_t skipped() const { return skipped_; }

 private:
  std::chrono::nanoseconds period_;
  std::chrono::nanoseconds start_{0};
  std::chrono::nanoseconds deadline_{0};
  std::chrono::nanoseconds woke_{0};
  std::uint64_t cycle_ = 0;
  std::uint64_t skipped_ = 0;
  bool started_ = false;
};

}  // namespace dexphase::hil

// Per-cycle timing of a real-time loop, kept in preallocated storage (realtime: record()
// never allocates; past the reserve only the running counts and maxima grow), summarised
// after the session.
//
//   wake latency   woke - deadline: how late the loop woke (the period jitter against the
//                  absolute grid), >= 0
//   period error   (woke_k - woke_{k-1}) - period
//   compute        from waking to the command written (the cycle's work)
//   round trip     command written -> the first state that echoes it read back (from the
//                  command's own send time); only cycles where such a state arrived
//   missed         the cycle's work ended after the next deadline, or deadlines skipped
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

namespace dexphase::hil {

struct CycleTiming {
  std::chrono::nanoseconds deadline{0};
  std::chrono::nanoseconds woke{0};
  std::chrono::nanoseconds done{0};        // work finished (command written / state published)
  std::chrono::nanoseconds round_trip{-1}; // < 0: none this cycle
};

struct Percentiles {
  std::uint64_t n = 0;
  double p50 = 0.0, p99 = 0.0, max = 0.0, mean = 0.0;  // microseconds
};

struct TimingSummary {
  double period_us = 0.0;
  std::uint64_t cycles = 0;
  std::uint64_t missed = 0;    // cycles whose work ended after the next deadline + skipped deadlines
  std::uint64_t skipped = 0;   // deadlines skipped entirely
  double on_time_share = 1.0;  // (cycles - missed) / (cycles + skipped)
  Percentiles wake_latency, period_error, compute, round_trip;
  // {"timing.<name>", value} pairs for summary.json's metrics, in a fixed order
  std::vector<std::pair<std::string, double>> metrics() const;
  // the table printed at the end of a session / in the bench
  std::string table() const;
};

class TimingStats {
 public:
  // Reserve room for `capacity` cycles (not realtime).
  TimingStats(std::chrono::nanoseconds period, std::size_t capacity);

  // realtime
  void record(const CycleTiming& c);
  void add_skipped(std::uint64_t n) { skipped_ += n; }
  // a loop without deadlines (a lockstep session: each cycle waits for the hand's answer):
  // no cycle is counted as missed
  void without_deadlines() { deadlines_ = false; }
  std::uint64_t cycles() const { return cycles_; }
  std::uint64_t missed() const { return missed_; }
  // the last cycle's figures (for a per-tick log row), microseconds
  double last_wake_latency_us() const { return last_wake_us_; }
  double last_compute_us() const { return last_compute_us_; }
  double last_round_trip_us() const { return last_rtt_us_; }

  // not realtime
  TimingSummary summary() const;

 private:
  std::chrono::nanoseconds period_;
  std::vector<float> wake_, period_err_, compute_, rtt_;  // microseconds, reserved
  std::uint64_t cycles_ = 0, missed_ = 0, skipped_ = 0;
  double max_wake_ = 0, max_period_ = 0, max_compute_ = 0, max_rtt_ = 0;
  double last_wake_us_ = 0, last_compute_us_ = 0, last_rtt_us_ = -1;
  std::chrono::nanoseconds prev_woke_{-1};
  bool deadlines_ = true;
};

}  // namespace dexphase::hil

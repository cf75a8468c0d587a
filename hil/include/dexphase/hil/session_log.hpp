// SessionLog: session.jsonl, the log of a HIL session, written off the tick path.
//
// The loop pushes fixed-size entries (lifecycle changes, watchdog firings, the executive's
// records, a timing line once per second) into a preallocated single-producer ring
// (realtime: no allocation, no lock, no I/O; a full ring drops and counts). A writer
// thread formats them as JSON lines and write(2)s whole lines at least every
// `flush_period_s`, so a killed process leaves a readable file that lacks at most the last
// flush period. Non-realtime code (handshake, set-up, the end) adds lines with note(),
// which takes a lock and may allocate.
//
// Lines (one JSON object each; `t` session time in s, `wall` seconds since the epoch):
//   {"kind":"session","t":..,"wall":..,"state":"active","reason":"..."}
//   {"kind":"watchdog","t":..,"wall":..,"reason":"...","age_s":..}
//   {"kind":"commit"|"alert"|...,"t":..,...}     executive records, as in events.jsonl
//   {"kind":"timing","t":..,"cycles":..,"missed":..,"wake_max_us":..,"compute_max_us":..,"rtt_max_us":..}
//   {"kind":"command_refused","t":..,"wall":..,"reason":"non_finite","field":"tau_ff","dof":0,
//    "value":"nan","limit":..,"count":..}   the first refused command of each reason
//   {"kind":"commands_refused","t":..,"wall":..,"wrong_session":..,"stale_sequence":..,
//    "size_mismatch":..,"non_finite":..,"out_of_range":..}   totals, at most once a second
//   {"kind":"<note kind>","t":..,"wall":..,"text":"..."}   from note()
//   {"kind":"end","t":..,"wall":..,"reason":"...", ...}  written by close(reason)
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "dexphase/control/recorder.hpp"

namespace dexphase::control {
class Task;
}

namespace dexphase::hil {

struct LogEntry {
  enum class Kind : std::uint8_t { kSession, kWatchdog, kRecord, kTiming, kCommandRefused, kCommandsRefused };
  Kind kind = Kind::kSession;
  std::chrono::nanoseconds t{0};     // session time
  std::chrono::nanoseconds wall{0};  // CLOCK_REALTIME
  const char* text = nullptr;        // kSession: the state name; kWatchdog: reason (static storage)
  const char* reason = nullptr;      // kSession: why (static storage), may be null
  control::Record record;            // kRecord
  // kWatchdog: a = age (s); kTiming: cycles, missed, wake max, compute max, rtt max (us);
  // kCommandRefused: text = reason, reason = field (static storage), a = dof, b = value,
  // c = limit, d = count of that reason; kCommandsRefused: the counts of wrong_session,
  // stale_sequence, size_mismatch, non_finite, out_of_range in a..e and of wrong_sender in n
  double a = 0, b = 0, c = 0, d = 0, e = 0;
  // kCommandRefused: the session or sequence refused (wrong_session, stale_sequence);
  // kCommandsRefused: the wrong_sender count
  std::uint64_t n = 0;
  bool has_n = false;
};

struct SessionLogOptions {
  std::size_t capacity = 1 << 14;  // entries the writer may lag behind
  double poll_period_s = 0.05;
  double flush_period_s = 0.25;
};

class SessionLog {
 public:
  explicit SessionLog(const SessionLogOptions& options = {});
  ~SessionLog();  // close("")
  SessionLog(const SessionLog&) = delete;
  SessionLog& operator=(const SessionLog&) = delete;

  // Names for kRecord entries (events, phases, outcomes); may be null (indices are written).
  // The task must outlive the log. Not realtime.
  void set_task(const control::Task* task);
  // Create (truncate) `path` and start the writer. Throws std::runtime_error naming the file.
  void open(const std::string& path);
  bool is_open() const { return fd_ >= 0; }

  // --- realtime (one producer thread) ---
  bool push(const LogEntry& e);
  void session(std::chrono::nanoseconds t, const char* state, const char* reason);
  void watchdog(std::chrono::nanoseconds t, const char* reason, double age_s);
  void record(const control::Record& r);

  // --- not realtime, any thread ---
  // A line {"kind":kind,"t":t,"wall":..,"text":text}.
  void note(const std::string& kind, std::chrono::nanoseconds t, const std::string& text);
  // Drain, write the end line with `reason` and `extra` (already formatted JSON members,
  // e.g. "\"outcome\":\"aborted\"", may be empty), stop the writer, close. Idempotent.
  void close(const std::string& reason, const std::string& extra = "");

  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  std::uint64_t lines() const { return lines_.load(std::memory_order_relaxed); }

 private:
  void writer_loop();
  void drain(std::string& buf);
  std::string format(const LogEntry& e) const;
  void write_all(const std::string& buf);

  SessionLogOptions options_;
  const control::Task* task_ = nullptr;
  std::vector<LogEntry> ring_;
  std::atomic<std::uint64_t> head_{0}, tail_{0}, dropped_{0}, lines_{0};
  std::mutex notes_mutex_;  // non-realtime notes only
  std::vector<std::string> notes_;
  std::mutex wake_mutex_;
  std::condition_variable wake_;
  std::atomic<bool> stop_{false};
  std::mutex write_mutex_;
  int fd_ = -1;
  std::thread writer_;
};

}  // namespace dexphase::hil

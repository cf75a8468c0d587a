#include "dexphase/hil/rt_loop.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <cerrno>
#include <cstring>

namespace dexphase::hil {

namespace {

#if defined(__SANITIZE_THREAD__)
constexpr bool kThreadSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
constexpr bool kThreadSanitizer = true;
#else
constexpr bool kThreadSanitizer = false;
#endif
#else
constexpr bool kThreadSanitizer = false;
#endif

}  // namespace

std::chrono::nanoseconds monotonic_now() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::chrono::seconds(ts.tv_sec) + std::chrono::nanoseconds(ts.tv_nsec);
}

std::string apply_realtime(const RtOptions& options) {
  if (!options.realtime) return {};
  if (kThreadSanitizer)
    // measured: two sessions under the sanitizer on two cores livelocked within seconds,
    // their DDS threads spinning in user space at SCHED_FIFO while the processes' other
    // threads waited on futexes; the runtime's own thread is not real-time
    return "a ThreadSanitizer build: SCHED_FIFO and mlockall not applied (the sanitizer's runtime spins on "
           "locks its own normal-priority thread may hold, which real-time threads would starve); deadlines "
           "may be missed";
  std::string warning;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    warning += std::string("mlockall not permitted (") + std::strerror(errno) +
               "): memory may be paged out; ";
  sched_param sp{};
  sp.sched_priority = options.priority;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0)
    warning += "SCHED_FIFO priority " + std::to_string(options.priority) + " not permitted (" +
               std::strerror(errno) + "): running with the normal scheduler; ";
  if (!warning.empty())
    warning += "deadlines may be missed (run as root, or grant CAP_SYS_NICE and CAP_IPC_LOCK / an rtprio and "
               "memlock limit)";
  return warning;
}

void PeriodicClock::start(std::chrono::nanoseconds first) {
  start_ = first;
  deadline_ = first;
  cycle_ = 0;
  skipped_ = 0;
  started_ = false;
}

std::chrono::nanoseconds PeriodicClock::wait() {
  if (started_) {
    ++cycle_;
    deadline_ = start_ + period_ * static_cast<std::int64_t>(cycle_);
    // a whole period late or more: skip to the grid point just passed
    const std::chrono::nanoseconds now = monotonic_now();
    if (now - deadline_ >= period_) {
      const auto behind = static_cast<std::uint64_t>((now - deadline_) / period_);
      skipped_ += behind;
      cycle_ += behind;
      deadline_ = start_ + period_ * static_cast<std::int64_t>(cycle_);
    }
  }
  started_ = true;
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_.count() / 1000000000);
  ts.tv_nsec = static_cast<long>(deadline_.count() % 1000000000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  woke_ = monotonic_now();
  return deadline_;
}

}  // namespace dexphase::hil

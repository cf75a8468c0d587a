// Operator stop: SIGINT and SIGTERM set a flag that the session loops poll once per cycle;
// the controller then moves the task to its safe phase and ends the session cleanly, the
// hand side ends its session the same way. A second signal while stopping is left to the
// default action (the process dies), so an operator can always get out.
#pragma once

#include <atomic>

namespace dexphase::hil {

// Install the handlers (not realtime; idempotent). Returns the flag.
const std::atomic<bool>& install_operator_stop();
// The flag (false until a signal arrived).
const std::atomic<bool>& operator_stop_flag();
// The signal that set it (SIGINT, SIGTERM), 0 when none.
int operator_stop_signal();
// "SIGINT", "SIGTERM" or "signal N" (a string literal; realtime).
const char* operator_stop_signal_name();

}  // namespace dexphase::hil

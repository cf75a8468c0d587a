#include "dexphase/hil/operator_stop.hpp"

#include <csignal>

namespace dexphase::hil {

namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};

extern "C" void on_stop_signal(int sig) {
  g_signal.store(sig);
  g_stop.store(true);
  // a second signal takes the default action
  std::signal(sig, SIG_DFL);
}

}  // namespace

const std::atomic<bool>& install_operator_stop() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  return g_stop;
}

const std::atomic<bool>& operator_stop_flag() { return g_stop; }
int operator_stop_signal() { return g_signal.load(); }
const char* operator_stop_signal_name() {
  switch (g_signal.load()) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    case 0: return "none";
    default: return "a signal";
  }
}

}  // namespace dexphase::hil

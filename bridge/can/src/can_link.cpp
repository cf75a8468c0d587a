#include "dexphase/bridge/can/can_link.hpp"

#include <linux/can/error.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "dexphase/control/core/command_guard.hpp"
#include "dexphase/hil/rt_loop.hpp"

#include "link_common.hpp"

namespace dexphase::bridge::can {

using namespace detail;  // the links' shared helpers
using std::chrono::milliseconds;
using std::chrono::nanoseconds;


std::string CanStats::describe() const {
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "error frames %llu (controller %llu, protocol %llu, bus-off %llu, other %llu); frames rx %llu, tx %llu, "
                "tx failed %llu; rejects %llu, saturated %llu; cycles %llu, lost %llu, incomplete %llu, late frames %llu",
                static_cast<unsigned long long>(error_frames), static_cast<unsigned long long>(errors_controller),
                static_cast<unsigned long long>(errors_protocol), static_cast<unsigned long long>(errors_bus_off),
                static_cast<unsigned long long>(errors_other), static_cast<unsigned long long>(frames_rx),
                static_cast<unsigned long long>(frames_tx), static_cast<unsigned long long>(tx_failed),
                static_cast<unsigned long long>(rejects), static_cast<unsigned long long>(saturated),
                static_cast<unsigned long long>(cycles), static_cast<unsigned long long>(cycles_lost),
                static_cast<unsigned long long>(cycles_incomplete), static_cast<unsigned long long>(frames_late));
  std::string out = buf;
  if (!authentication) return out + "; authentication off (no key)";
  std::snprintf(buf, sizeof buf, "; authentication %s: %llu frames ok, refused %llu (bad MAC %llu, replay %llu, missing MAC %llu)",
                authentication, static_cast<unsigned long long>(auth.ok), static_cast<unsigned long long>(auth.refused()),
                static_cast<unsigned long long>(auth.bad_mac), static_cast<unsigned long long>(auth.replay),
                static_cast<unsigned long long>(auth.missing));
  return out + buf;
}

std::string CanStats::auth_json() const {
  char buf[240];
  std::snprintf(buf, sizeof buf,
                "\"auth\":\"%s\",\"auth_ok\":%llu,\"auth_refused\":%llu,\"auth_bad_mac\":%llu,\"auth_replay\":%llu,"
                "\"auth_missing\":%llu",
                authentication ? authentication : "off", static_cast<unsigned long long>(auth.ok),
                static_cast<unsigned long long>(auth.refused()), static_cast<unsigned long long>(auth.bad_mac),
                static_cast<unsigned long long>(auth.replay), static_cast<unsigned long long>(auth.missing));
  return buf;
}

BusLoad check_budget(const BusLayout& layout, const CanOptions& options, double rate_hz) {
  const BusLoad load = bus_load(layout, options.timing, rate_hz, options.ceiling);
  if (!load.fits()) throw BudgetError(load.describe(layout, options.timing), load);
  return load;
}

}  // namespace dexphase::bridge::can

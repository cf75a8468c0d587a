#include "backends/run_can.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <stdexcept>

namespace dexphase::apps {
namespace {

using namespace bridge::can;

std::string percent(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f%%", 100.0 * x);
  return buf;
}

// The controller's side over SocketCAN: CanHand (docs/can-protocol.md).
class CanTransport : public HilTransport {
 public:
  std::string backend() const override { return "can"; }

  hil::ControllerLink* open(const HilSession& s, int& exit_code) override {
    const double rate = s.spec.task.control_rate_hz;
    CanOptions o;
    o.socket.iface = s.args.iface;
    o.socket.fd = s.args.fd;
    // three heartbeats, or twice the state timeout where the machine stalls longer
    o.liveliness_timeout = std::max<std::chrono::nanoseconds>(
        std::chrono::milliseconds(150), std::chrono::nanoseconds(std::llround(2e9 * s.args.state_timeout_s)));
    if (!load_can_key(s.args.can_key, "dexphase run", o.socket.iface, o.key, std::cerr)) {
      exit_code = kExitBadInput;
      return nullptr;
    }
    const BusLayout bus =
        BusLayout::of(s.model, s.layout, o.socket.fd ? BusKind::kFd : BusKind::kClassic, !o.key.empty());
    std::string refusal = bridge::can::world_marks_problem(s.spec, bus.kind);
    if (refusal.empty()) refusal = can_budget_refusal(s.spec, bus, o, rate);
    if (!refusal.empty()) {
      std::cerr << "dexphase run: error: " << refusal << "\n";
      exit_code = kExitBadInput;
      return nullptr;
    }
    const std::string problem = can_interface_problem(o.socket.iface, o.socket.fd);
    if (!problem.empty()) {
      std::cerr << "dexphase run: error: " << problem << "\n";
      exit_code = kExitFailure;
      return nullptr;
    }
    try {
      hand_ = std::make_unique<CanHand>(s.model, s.layout, rate, o);
    } catch (const std::exception& e) {
      std::cerr << "dexphase run: error: " << e.what() << "\n";
      exit_code = kExitFailure;
      return nullptr;
    }
    iface_ = o.socket.iface;
    return hand_.get();
  }

  std::string where() const override {
    const BusLoad& l = hand_->load();
    return std::string(to_string(hand_->bus().kind)) + " on " + iface_ + " (bus load " + percent(l.load) + " at " +
           std::to_string(std::lround(l.rate_hz)) + " Hz, ceiling " + percent(l.ceiling) + ")";
  }

  void add_metrics(std::vector<std::pair<std::string, double>>& m) const override {
    const CanStats& st = hand_->stats();
    const BusLoad& l = hand_->load();
    auto d = [](std::uint64_t v) { return static_cast<double>(v); };
    m.push_back({"can.bus_load", l.load});
    m.push_back({"can.bus_load_ceiling", l.ceiling});
    m.push_back({"can.max_rate_hz", l.max_rate_hz});
    m.push_back({"can.frames_per_cycle", static_cast<double>(l.frames_per_cycle)});
    m.push_back({"can.frames_rx", d(st.frames_rx)});
    m.push_back({"can.frames_tx", d(st.frames_tx)});
    m.push_back({"can.tx_failed", d(st.tx_failed)});
    m.push_back({"can.rejects", d(st.rejects)});
    m.push_back({"can.saturated", d(st.saturated)});
    m.push_back({"can.cycles", d(st.cycles)});
    m.push_back({"can.cycles_lost", d(st.cycles_lost)});
    m.push_back({"can.cycles_incomplete", d(st.cycles_incomplete)});
    m.push_back({"can.frames_late", d(st.frames_late)});
    m.push_back({"can.error_frames", d(st.error_frames)});
    m.push_back({"can.errors_controller", d(st.errors_controller)});
    m.push_back({"can.errors_protocol", d(st.errors_protocol)});
    m.push_back({"can.errors_bus_off", d(st.errors_bus_off)});
    m.push_back({"can.errors_other", d(st.errors_other)});
    m.push_back({"can.authenticated", st.authentication ? 1.0 : 0.0});
    m.push_back({"can.auth_ok", d(st.auth.ok)});
    m.push_back({"can.auth_refused", d(st.auth.refused())});
    m.push_back({"can.auth_bad_mac", d(st.auth.bad_mac)});
    m.push_back({"can.auth_replay", d(st.auth.replay)});
    m.push_back({"can.auth_missing", d(st.auth.missing)});
  }

  std::string stats() const override {
    return std::string(to_string(hand_->bus().kind)) + " on " + iface_ + ": " +
           hand_->load().describe(hand_->bus(), CanOptions{}.timing) + "\n" + hand_->stats().describe();
  }

 private:
  std::string iface_;
  std::unique_ptr<CanHand> hand_;
};

}  // namespace

std::vector<double> plant_rates(const control::SceneSpec& spec, double up_to_hz) {
  std::vector<double> out;
  const double physics = spec.physics.rate_hz;
  for (int div = 1; div <= 1000; ++div) {
    const double r = physics / div;
    if (r > up_to_hz + 1e-9) continue;
    const double k = spec.sensors.skin_accel_rate_hz / r;
    if (std::abs(k - std::round(k)) > 1e-9 || k < 1.0 - 1e-9) continue;
    out.push_back(r);
    if (r < 10.0) break;
  }
  return out;
}

std::string can_budget_refusal(const control::SceneSpec& spec, const BusLayout& bus, const CanOptions& options,
                               double rate_hz) {
  const BusLoad load = bus_load(bus, options.timing, rate_hz, options.ceiling);
  if (load.fits()) return {};
  std::string text = load.describe(bus, options.timing);
  const double fit = pick_rate(bus, options.timing, options.ceiling, plant_rates(spec, rate_hz));
  char buf[200];
  if (fit > 0)
    std::snprintf(buf, sizeof buf, "; the highest rate this scene's plant can run that fits (divisors of its %g Hz "
                  "physics) is %g Hz: use --rate %g", spec.physics.rate_hz, fit, fit);
  else
    std::snprintf(buf, sizeof buf, "; no rate this scene's plant can run fits");
  return text + buf;
}

void add_can_key_option(CLI::App& sub, std::string& file, const std::string& label) {
  sub.add_option("--can-key", file,
                 label + "the hand's pre-shared key (hex text, 32 or 64 hex digits) authenticating session, heartbeat "
                         "and CAN FD command frames; default $DEXPHASE_CAN_KEY; none: unauthenticated "
                         "(docs/can-protocol.md)");
}

bool load_can_key(const std::string& option_file, const std::string& prog, const std::string& iface, CanKey& key,
                  std::ostream& err) {
  std::string file = option_file;
  if (file.empty())
    if (const char* e = std::getenv("DEXPHASE_CAN_KEY")) file = e;
  if (file.empty()) {
    key = CanKey{};
    err << prog << ": warning: the CAN bus " << iface
        << " is unauthenticated (no --can-key, no DEXPHASE_CAN_KEY): any node on it can start, stop and command a "
           "session (docs/can-protocol.md, Authentication)\n";
    return true;
  }
  try {
    const KeyFile k = read_key_file(file);
    if (!k.warning.empty()) err << prog << ": warning: " << k.warning << "\n";
    key = k.key;
    return true;
  } catch (const std::runtime_error& e) {
    err << e.what() << (option_file.empty() ? " (from DEXPHASE_CAN_KEY)" : "") << "\n";
    return false;
  }
}

std::string can_interface_problem(const std::string& iface, bool fd) {
  try {
    const std::string why = check_interface(iface, fd);
    return why.empty() ? std::string() : why + " (use classic CAN, without --fd, or an FD-capable interface)";
  } catch (const std::runtime_error& e) {
    std::string text = e.what();
    if (text.find("Address family not supported") != std::string::npos)
      text += " (this kernel has no SocketCAN; docs/can-protocol.md runs it inside user-mode Linux)";
    else if (text.find("no such interface") != std::string::npos)
      text += " (create it: ip link add dev " + iface + " type vcan && ip link set " + iface +
              " up, or name a real CAN interface)";
    return text;
  }
}

int run_can(const SceneArgs& scene_args, double duration_s, const std::string& out_arg, const SignalArgs& signals,
            const HilArgs& args) {
  CanTransport can;
  return run_hil(scene_args, duration_s, out_arg, signals, args, can);
}

}  // namespace dexphase::apps

#include "dexphase/hil/handshake.hpp"

#include <cstdio>
#include <random>
#include <sstream>

namespace dexphase::hil {

const char* to_string(Role r) { return r == Role::kController ? "controller" : "plant"; }

Hello make_hello(Role role, std::string name, const control::HandModel& hand, const control::SensorLayout& layout,
                 double rate_hz) {
  Hello h;
  h.role = role;
  h.name = std::move(name);
  h.hand_name = hand.name();
  h.hand_model_hash = hand.hash();
  h.joint_names = hand.dof_names();
  h.control_rate_hz = rate_hz;
  h.layout = layout;
  return h;
}

std::uint64_t make_nonce() {
  std::random_device rd;
  for (;;) {
    const std::uint64_t n = (static_cast<std::uint64_t>(rd()) << 32) ^ static_cast<std::uint64_t>(rd());
    if (n != 0) return n;
  }
}

std::string hex_id(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

namespace {

std::string side(const Hello& h) { return std::string(to_string(h.role)) + " \"" + h.name + "\""; }

std::string join(const std::vector<std::string>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s + "]";
}

}  // namespace

std::string handshake_mismatch(const Hello& a, const Hello& b) {
  std::ostringstream out;
  auto line = [&](const std::string& what, const std::string& va, const std::string& vb) {
    out << what << " differs: " << side(a) << " has " << va << ", " << side(b) << " has " << vb << "\n";
  };
  if (a.protocol_version != b.protocol_version)
    line("protocol version", std::to_string(a.protocol_version), std::to_string(b.protocol_version));
  if (a.hand_model_hash != b.hand_model_hash)
    line("hand model hash", a.hand_model_hash + " (" + a.hand_name + ")", b.hand_model_hash + " (" + b.hand_name + ")");
  if (a.joint_names != b.joint_names) line("joint names", join(a.joint_names), join(b.joint_names));
  if (a.control_rate_hz != b.control_rate_hz) {
    std::ostringstream va, vb;
    va << a.control_rate_hz << " Hz";
    vb << b.control_rate_hz << " Hz";
    line("control rate", va.str(), vb.str());
  }
  auto layout = [](const control::SensorLayout& l) {
    return std::to_string(l.dof) + " joints, " + std::to_string(l.fingers) + " fingers, " +
           std::to_string(l.skin_samples_per_tick) + " skin samples per tick";
  };
  if (a.layout.dof != b.layout.dof || a.layout.fingers != b.layout.fingers ||
      a.layout.skin_samples_per_tick != b.layout.skin_samples_per_tick)
    line("sensor layout", layout(a.layout), layout(b.layout));
  std::string s = out.str();
  if (!s.empty()) s.pop_back();
  return s;
}

}  // namespace dexphase::hil

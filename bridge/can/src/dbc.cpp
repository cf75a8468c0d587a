#include "dexphase/bridge/can/dbc.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace dexphase::bridge::can {
namespace {

// --- writing ---

class Writer {
 public:
  void message(std::uint32_t id, const std::string& name, int size, const std::string& sender, bool fd) {
    out_ << "\nBO_ " << id << " " << name << ": " << size << " " << sender << "\n";
    if (fd) fd_ids_.push_back(id);
  }
  // a signal of `bits` at byte `byte` (+ bit offset), physical = raw * factor
  void signal(const std::string& name, int byte, int bits, bool is_signed, double factor, const std::string& unit,
              const std::string& receiver, const std::string& mux = "", int bit = 0) {
    const double lo = is_signed ? -std::ldexp(1.0, bits - 1) : 0.0;
    const double hi = is_signed ? std::ldexp(1.0, bits - 1) - 1.0 : std::ldexp(1.0, bits) - 1.0;
    char buf[256];
    std::snprintf(buf, sizeof buf, " SG_ %s%s : %d|%d@1%c (%.10g,0) [%.10g|%.10g] \"%s\" %s\n", name.c_str(),
                  mux.empty() ? "" : (" " + mux).c_str(), byte * 8 + bit, bits, is_signed ? '-' : '+', factor,
                  lo * factor, hi * factor, unit.c_str(), receiver.c_str());
    out_ << buf;
  }
  std::string finish(const std::vector<std::string>& nodes) {
    std::ostringstream head;
    head << "VERSION \"dexphase CAN protocol 1\"\n\nNS_ :\n\nBS_:\n\nBU_:";
    for (const std::string& n : nodes) head << " " << n;
    head << "\n";
    std::ostringstream tail;
    tail << "\nBA_DEF_ BO_ \"VFrameFormat\" ENUM \"StandardCAN\",\"ExtendedCAN\",\"reserved\",\"J1939PG\","
            "\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\","
            "\"reserved\",\"reserved\",\"StandardCAN_FD\",\"ExtendedCAN_FD\";\n";
    tail << "BA_DEF_DEF_ \"VFrameFormat\" \"StandardCAN\";\n";
    for (std::uint32_t id : fd_ids_) tail << "BA_ \"VFrameFormat\" BO_ " << id << " 14;\n";
    return head.str() + out_.str() + tail.str();
  }

 private:
  std::ostringstream out_;
  std::vector<std::uint32_t> fd_ids_;
};

}  // namespace

std::string dbc_text(const BusLayout& layout) {
  Writer w;
  const bool fd = layout.kind == BusKind::kFd;
  std::vector<std::string> nodes = {"CONTROLLER"};
  for (const NodeLayout& n : layout.nodes) nodes.push_back("HAND_" + n.name);
  std::string all_hands;
  for (std::size_t i = 1; i < nodes.size(); ++i) all_hands += (i > 1 ? "," : "") + nodes[i];

  // session and hello, both ways
  for (const auto& [id, name, sender, receiver] :
       {std::tuple{id::kSession, "SESSION_CONTROLLER", std::string("CONTROLLER"), all_hands},
        std::tuple{id::kPlantSession, "SESSION_HAND", nodes[1], std::string("CONTROLLER")}}) {
    w.message(id, name, 8, sender, false);
    w.signal("kind", 0, 8, false, 1, "", receiver);
    w.signal("reason", 1, 8, false, 1, "", receiver);
    w.signal("seq", 2, 8, false, 1, "", receiver);
    w.signal("session_id", 4, 32, false, 1, "", receiver);
  }
  // with a key: each SESSION frame's AUTH companion (freshness low 32 bits, MAC 32 bits)
  if (layout.secured) {
    for (const auto& [id, name, sender, receiver] :
         {std::tuple{id::kSessionAuth, "SESSION_CONTROLLER_AUTH", std::string("CONTROLLER"), all_hands},
          std::tuple{id::kPlantSessionAuth, "SESSION_HAND_AUTH", nodes[1], std::string("CONTROLLER")}}) {
      w.message(id, name, 8, sender, false);
      w.signal("freshness", 0, 32, false, 1, "", receiver);
      w.signal("mac", 4, 32, false, 1, "", receiver);
    }
  }
  for (const auto& [id, name, sender, receiver] :
       {std::tuple{id::kControllerHello, "HELLO_CONTROLLER", std::string("CONTROLLER"), all_hands},
        std::tuple{id::kPlantHello, "HELLO_HAND", nodes[1], std::string("CONTROLLER")}}) {
    w.message(id, name, 8, sender, false);
    w.signal("mux", 0, 8, false, 1, "", receiver, "M");
    w.signal("tag", 1, 24, false, 1, "", receiver);
    w.signal("protocol_version", 4, 8, false, 1, "", receiver, "m0");
    w.signal("dof", 5, 8, false, 1, "", receiver, "m0");
    w.signal("skin_samples", 6, 8, false, 1, "", receiver, "m0");
    w.signal("fingers", 7, 7, false, 1, "", receiver, "m0");
    w.signal("bus_fd", 7, 1, false, 1, "", receiver, "m0", 7);
    w.signal("hand_hash_lo", 4, 32, false, 1, "", receiver, "m1");
    w.signal("hand_hash_hi", 4, 32, false, 1, "", receiver, "m2");
    w.signal("rate", 4, 32, false, 0.001, "Hz", receiver, "m3");
    w.signal("session_id_lo", 4, 32, false, 1, "", receiver, "m4");
    w.signal("session_id_hi", 4, 32, false, 1, "", receiver, "m5");
    w.signal("names_digest", 4, 32, false, 1, "", receiver, "m6");
    w.signal("nonce_lo", 4, 32, false, 1, "", receiver, "m7");
    w.signal("nonce_hi", 4, 32, false, 1, "", receiver, "m8");
    w.signal("peer_nonce_lo", 4, 32, false, 1, "", receiver, "m9");
    w.signal("peer_nonce_hi", 4, 32, false, 1, "", receiver, "m10");
  }

  for (int n = 0; n < layout.node_count(); ++n) {
    const NodeLayout& node = layout.nodes[static_cast<std::size_t>(n)];
    const std::string hand = "HAND_" + node.name;
    const int joints = static_cast<int>(node.dofs.size());
    // commands
    if (fd && joints > 0) {  // a node with no joint of its own gets no command
      w.message(id::command(n), "COMMAND_" + node.name, layout.command_len(n), "CONTROLLER", true);
      w.signal("seq", 0, 8, false, 1, "", hand);
      w.signal("joints", 2, 8, false, 1, "", hand);
      w.signal("world_marks", FdOffsets::kCmdMarks, 8, false, 1, "", hand);
      for (int j = 0; j < joints; ++j) {
        const int o = FdOffsets::kCmdJoint0 + FdOffsets::kCmdJointSize * j;
        const std::string s = std::to_string(j);
        const JointScales& k = scales_of(node.kinds[static_cast<std::size_t>(j)]);
        w.signal("tau_ff" + s, o, 16, true, k.tau, k.tau_unit, hand);
        w.signal("q_des" + s, o + 2, 32, true, k.fd_qdes, k.q_unit, hand);
        w.signal("qd_des" + s, o + 6, 16, true, k.qd, k.qd_unit, hand);
        w.signal("kp" + s, o + 8, 16, false, k.fd_kp, k.kp_unit, hand);
        w.signal("kd" + s, o + 10, 16, false, k.fd_kd, k.kd_unit, hand);
      }
      if (layout.secured) {
        const int a = layout.command_auth_at(n);
        w.signal("freshness", a, 32, false, 1, "", hand);
        w.signal("mac_lo", a + 4, 32, false, 1, "", hand);
        w.signal("mac_hi", a + 8, 32, false, 1, "", hand);
      }
    } else if (!fd) {
      for (int j = 0; j < joints; ++j) {
        const JointScales& k = scales_of(node.kinds[static_cast<std::size_t>(j)]);
        w.message(id::command(n, j), "COMMAND_" + node.name + "_J" + std::to_string(j), 8, "CONTROLLER", false);
        w.signal("seq", 0, 8, false, 1, "", hand);
        w.signal("tau_ff", 1, 16, true, k.tau, k.tau_unit, hand);
        w.signal("q_des", 3, 16, true, k.classic_qdes, k.q_unit, hand);
        w.signal("qd_des", 5, 8, true, k.classic_qddes, k.qd_unit, hand);
        w.signal("kp", 6, 8, false, k.classic_kp, k.kp_unit, hand);
        w.signal("kd", 7, 8, false, k.classic_kd, k.kd_unit, hand);
      }
    }
    // state
    if (fd) {
      w.message(id::state(n), "STATE_" + node.name, layout.state_len(n), hand, true);
      w.signal("seq", 0, 8, false, 1, "", "CONTROLLER");
      w.signal("node_state", 1, 8, false, 1, "", "CONTROLLER");
      w.signal("joints", 2, 4, false, 1, "", "CONTROLLER");
      w.signal("skin_samples", 2, 4, false, 1, "", "CONTROLLER", "", 4);
      w.signal("echo", 3, 8, false, 1, "", "CONTROLLER");
      w.signal("stamp", 4, 32, false, scale::kStamp, "s", "CONTROLLER");
      w.signal("fx", 8, 16, true, scale::kForce, "N", "CONTROLLER");
      w.signal("fy", 10, 16, true, scale::kForce, "N", "CONTROLLER");
      w.signal("fz", 12, 16, true, scale::kForce, "N", "CONTROLLER");
      w.signal("stress_rate", 14, 16, true, scale::kStressRate, "kPa/s", "CONTROLLER");
      w.signal("skin_ac_rms", 16, 16, false, scale::kSkin, "m/s^2", "CONTROLLER");
      w.signal("skin_peak", 18, 16, true, scale::kSkin, "m/s^2", "CONTROLLER");
      for (int j = 0; j < joints; ++j) {
        const int o = FdOffsets::kStateJoint0 + FdOffsets::kStateJointSize * j;
        const std::string s = std::to_string(j);
        const JointScales& k = scales_of(node.kinds[static_cast<std::size_t>(j)]);
        w.signal("q" + s, o, 32, true, k.fd_q, k.q_unit, "CONTROLLER");
        w.signal("qd" + s, o + 4, 16, true, k.qd, k.qd_unit, "CONTROLLER");
        w.signal("tau" + s, o + 6, 16, true, k.tau, k.tau_unit, "CONTROLLER");
      }
      const int s0 = FdOffsets::state_samples_at(joints);
      for (int k = 0; k < node.skin_on_bus; ++k)
        w.signal("skin" + std::to_string(k), s0 + 2 * k, 16, true, scale::kSkin, "m/s^2", "CONTROLLER");
      if (node.skin_on_bus == 0) w.signal("skin_mean", s0, 16, true, scale::kSkin, "m/s^2", "CONTROLLER");
    } else {
      for (int j = 0; j < joints; ++j) {
        const JointScales& k = scales_of(node.kinds[static_cast<std::size_t>(j)]);
        w.message(id::state(n, j), "STATE_" + node.name + "_J" + std::to_string(j), 8, hand, false);
        w.signal("seq", 0, 8, false, 1, "", "CONTROLLER");
        w.signal("q", 1, 16, true, k.classic_q, k.q_unit, "CONTROLLER");
        w.signal("qd", 3, 16, true, k.qd, k.qd_unit, "CONTROLLER");
        w.signal("tau", 5, 16, true, k.tau, k.tau_unit, "CONTROLLER");
        w.signal("node_state", 7, 8, false, 1, "", "CONTROLLER");
      }
      w.message(id::state(n, id::kTipFrame), "TIP_" + node.name, 8, hand, false);
      w.signal("seq", 0, 8, false, 1, "", "CONTROLLER");
      w.signal("fx", 1, 16, true, scale::kForce, "N", "CONTROLLER");
      w.signal("fy", 3, 16, true, scale::kForce, "N", "CONTROLLER");
      w.signal("fz", 5, 16, true, scale::kForce, "N", "CONTROLLER");
      w.signal("echo", 7, 8, false, 1, "", "CONTROLLER");
      w.message(id::state(n, id::kTactileFrame), "TACTILE_" + node.name, 8, hand, false);
      w.signal("seq", 0, 8, false, 1, "", "CONTROLLER");
      w.signal("skin_ac_rms", 1, 12, false, scale::kSkinClassic, "m/s^2", "CONTROLLER");
      w.signal("skin_mean", 2, 12, true, scale::kSkinClassic, "m/s^2", "CONTROLLER", "", 4);
      w.signal("skin_peak", 4, 16, true, scale::kSkin, "m/s^2", "CONTROLLER");
      w.signal("stress_rate", 6, 16, true, scale::kStressRate, "kPa/s", "CONTROLLER");
    }
    // heartbeat
    w.message(id::heartbeat(n), "HEARTBEAT_" + node.name, 8, hand, false);
    w.signal("node_state", 0, 8, false, 1, "", "CONTROLLER");
    w.signal("seq", 1, 8, false, 1, "", "CONTROLLER");
    w.signal("joints", 2, 8, false, 1, "", "CONTROLLER");
    w.signal("fault_code", 3, 8, false, 1, "", "CONTROLLER");
    w.signal("commands_refused", 4, 32, false, 1, "", "CONTROLLER");
    if (layout.secured) {
      w.message(id::heartbeat_auth(n), "HEARTBEAT_AUTH_" + node.name, 8, hand, false);
      w.signal("freshness", 0, 32, false, 1, "", "CONTROLLER");
      w.signal("mac", 4, 32, false, 1, "", "CONTROLLER");
    }
  }
  return w.finish(nodes);
}

// --- reading ---

double DecodedFrame::signal(const std::string& name) const {
  for (const auto& [n, v] : signals)
    if (n == name) return v;
  return std::numeric_limits<double>::quiet_NaN();
}

Dbc Dbc::parse_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), path);
}

Dbc Dbc::parse(const std::string& text, const std::string& source) {
  Dbc dbc;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(source + ":" + std::to_string(number) + ": " + what + ": " + line);
  };
  while (std::getline(in, line)) {
    ++number;
    std::size_t b = line.find_first_not_of(" \t");
    if (b == std::string::npos) continue;
    const std::string l = line.substr(b);
    if (l.rfind("BO_ ", 0) == 0) {
      DbcMessage m;
      char name[128];
      unsigned long id = 0;
      int size = 0;
      if (std::sscanf(l.c_str(), "BO_ %lu %127[^:]: %d", &id, name, &size) != 3) fail("expected BO_ ID NAME: SIZE SENDER");
      if (size < 0 || size > 64) fail("message size must be 0..64 bytes");
      m.id = static_cast<std::uint32_t>(id);
      m.name = name;
      m.size = size;
      dbc.messages_.push_back(m);
    } else if (l.rfind("SG_ ", 0) == 0) {
      if (dbc.messages_.empty()) fail("SG_ before any BO_");
      DbcSignal s;
      const std::size_t colon = l.find(" : ");
      if (colon == std::string::npos) fail("expected SG_ NAME [M|mN] : ...");
      std::istringstream head(l.substr(4, colon - 4));
      std::string mux;
      head >> s.name >> mux;
      if (mux == "M") {
        s.multiplexer = true;
      } else if (!mux.empty()) {
        if (mux[0] != 'm') fail("unknown multiplexer indicator '" + mux + "'");
        s.mux_value = std::atoi(mux.c_str() + 1);
      }
      char order = 0, sign = 0;
      double lo = 0, hi = 0;
      char unit[64] = "";
      if (std::sscanf(l.c_str() + colon + 3, "%d|%d@%c%c (%lf,%lf) [%lf|%lf] \"%63[^\"]\"", &s.start, &s.length, &order,
                      &sign, &s.factor, &s.offset, &lo, &hi, unit) < 8)
        fail("expected START|LENGTH@ORDER SIGN (FACTOR,OFFSET) [MIN|MAX] \"UNIT\" RECEIVERS");
      if (order != '1') fail("only little-endian (@1) signals are read");
      if (sign != '+' && sign != '-') fail("sign must be + or -");
      if (s.length < 1 || s.length > 64) fail("signal length must be 1..64 bits");
      s.is_signed = sign == '-';
      s.unit = unit;
      DbcMessage& m = dbc.messages_.back();
      if (s.start < 0 || s.start + s.length > 8 * m.size) fail("signal lies outside its message");
      m.signals.push_back(s);
    } else if (l.rfind("BA_ \"VFrameFormat\" BO_ ", 0) == 0) {
      unsigned long id = 0;
      int format = 0;
      if (std::sscanf(l.c_str(), "BA_ \"VFrameFormat\" BO_ %lu %d", &id, &format) != 2) fail("bad VFrameFormat");
      for (DbcMessage& m : dbc.messages_)
        if (m.id == id) m.fd = format == 14 || format == 15;
    }
  }
  return dbc;
}

const DbcMessage* Dbc::find(std::uint32_t id) const {
  for (const DbcMessage& m : messages_)
    if (m.id == id) return &m;
  return nullptr;
}

std::optional<DecodedFrame> Dbc::decode(const canfd_frame& f) const {
  if (f.can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG | CAN_EFF_FLAG)) return std::nullopt;
  const DbcMessage* m = find(f.can_id & CAN_SFF_MASK);
  if (!m || m->size != f.len || m->fd != ((f.flags & CANFD_FDF) != 0)) return std::nullopt;
  auto raw_of = [&](const DbcSignal& s) {
    std::uint64_t raw = 0;
    for (int i = 0; i < s.length; ++i) {
      const int bit = s.start + i;
      if ((f.data[bit / 8] >> (bit % 8)) & 1) raw |= std::uint64_t{1} << i;
    }
    return raw;
  };
  auto value_of = [&](const DbcSignal& s) {
    const std::uint64_t raw = raw_of(s);
    double v;
    if (s.is_signed && s.length < 64 && (raw >> (s.length - 1)) & 1)
      v = static_cast<double>(static_cast<std::int64_t>(raw | (~std::uint64_t{0} << s.length)));
    else if (s.is_signed)
      v = static_cast<double>(static_cast<std::int64_t>(raw));
    else
      v = static_cast<double>(raw);
    return v * s.factor + s.offset;
  };
  int mux = -1;
  for (const DbcSignal& s : m->signals)
    if (s.multiplexer) mux = static_cast<int>(raw_of(s));
  DecodedFrame d;
  d.message = m->name;
  for (const DbcSignal& s : m->signals) {
    if (s.mux_value >= 0 && s.mux_value != mux) continue;
    d.signals.emplace_back(s.name, value_of(s));
  }
  return d;
}

std::optional<canfd_frame> parse_candump_line(const std::string& line) {
  // (stamp) iface ID#DATA  or  ID##F DATA (CAN FD, F the flags nibble)
  std::istringstream in(line);
  std::string stamp, iface, frame;
  if (!(in >> stamp >> iface >> frame) || stamp.empty() || stamp[0] != '(') return std::nullopt;
  const std::size_t hash = frame.find('#');
  if (hash == std::string::npos || hash == 0) return std::nullopt;
  canfd_frame f{};
  const std::string id = frame.substr(0, hash);
  if (id.size() != 3 && id.size() != 8) return std::nullopt;
  char* end = nullptr;
  const unsigned long v = std::strtoul(id.c_str(), &end, 16);
  if (*end != '\0') return std::nullopt;
  f.can_id = static_cast<canid_t>(v);
  if (id.size() == 8 && !(f.can_id & CAN_ERR_FLAG)) f.can_id |= CAN_EFF_FLAG;
  std::size_t p = hash + 1;
  if (p < frame.size() && frame[p] == '#') {
    if (p + 1 >= frame.size()) return std::nullopt;
    const char flags = frame[p + 1];
    const int fl = std::isxdigit(static_cast<unsigned char>(flags)) ? std::stoi(std::string(1, flags), nullptr, 16) : -1;
    if (fl < 0) return std::nullopt;
    f.flags = static_cast<std::uint8_t>(fl | CANFD_FDF);
    p += 2;
  }
  const std::string data = frame.substr(p);
  if (data.size() % 2 != 0 || data.size() / 2 > CANFD_MAX_DLEN) return std::nullopt;
  if (!(f.flags & CANFD_FDF) && data.size() / 2 > CAN_MAX_DLEN) return std::nullopt;
  for (std::size_t i = 0; i < data.size() / 2; ++i) {
    const std::string byte = data.substr(2 * i, 2);
    if (!std::isxdigit(static_cast<unsigned char>(byte[0])) || !std::isxdigit(static_cast<unsigned char>(byte[1])))
      return std::nullopt;
    f.data[i] = static_cast<std::uint8_t>(std::stoi(byte, nullptr, 16));
  }
  f.len = static_cast<std::uint8_t>(data.size() / 2);
  return f;
}

}  // namespace dexphase::bridge::can

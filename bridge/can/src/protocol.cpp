#include "dexphase/bridge/can/protocol.hpp"

#include <cstdio>
#include <stdexcept>

#include "dexphase/control/model/world_triggers.hpp"

namespace dexphase::bridge::can {

const char* to_string(BusKind k) { return k == BusKind::kFd ? "CAN FD" : "classic CAN"; }

const char* to_string(NodeState s) {
  switch (s) {
    case NodeState::kInactive: return "inactive";
    case NodeState::kActive: return "active";
    case NodeState::kFault: return "fault";
    case NodeState::kStopping: return "stopping";
  }
  return "?";
}

const char* to_string(JointKind k) { return k == JointKind::kPrismatic ? "prismatic" : "rotary"; }

int fd_len_for(int bytes) {
  if (bytes < 0) return -1;
  if (bytes <= 8) return bytes;
  for (int len : {12, 16, 20, 24, 32, 48, 64})
    if (bytes <= len) return len;
  return -1;
}

std::uint32_t hash32(const std::string& hex_hash) {
  const std::string tail = hex_hash.size() > 8 ? hex_hash.substr(hex_hash.size() - 8) : hex_hash;
  try {
    return static_cast<std::uint32_t>(std::stoul(tail, nullptr, 16));
  } catch (const std::exception&) {
    // not hex: FNV-1a of the text
    std::uint32_t h = 2166136261u;
    for (char ch : hex_hash) h = (h ^ static_cast<std::uint8_t>(ch)) * 16777619u;
    return h;
  }
}

BusLayout BusLayout::of(const control::HandModel& hand, const control::SensorLayout& sensors, BusKind kind,
                        bool secured) {
  BusLayout b;
  b.kind = kind;
  b.secured = secured;
  b.dof = hand.dof();
  b.skin_samples = sensors.skin_samples_per_tick;
  b.hand_hash = hash32(hand.hash());
  const auto& fingers = hand.fingers();
  if (fingers.size() > static_cast<std::size_t>(kMaxNodes))
    throw std::invalid_argument("CAN layout: " + std::to_string(fingers.size()) + " fingers, the protocol has " +
                                std::to_string(kMaxNodes) + " node ids");
  // a joint on several fingers (a gripper's fingers driven by one actuator, through URDF
  // mimic joints) is carried by the first finger's node that has it: its command and state
  // travel once; the other fingers' nodes leave it out (maybe with no joint at all: then
  // the node sends its sensor frames and receives no command)
  std::vector<int> owner(static_cast<std::size_t>(hand.dof()), -1);
  const int max_joints = kind == BusKind::kFd ? kMaxJointsFd : kMaxJointsClassic;
  for (std::size_t f = 0; f < fingers.size(); ++f) {
    NodeLayout n;
    n.finger = static_cast<int>(f);
    n.name = fingers[f].name;
    for (int d : fingers[f].dofs) {
      if (owner[static_cast<std::size_t>(d)] >= 0) {
        n.shared.push_back(d);
        continue;
      }
      owner[static_cast<std::size_t>(d)] = static_cast<int>(f);
      n.dofs.push_back(d);
      const control::Joint& j = hand.dof_joint(d);
      const JointKind k = j.type == control::JointType::kPrismatic ? JointKind::kPrismatic : JointKind::kRotary;
      n.kinds.push_back(k);
      // a prismatic stroke the position field cannot carry would saturate every state frame
      if (k == JointKind::kPrismatic) {
        const double s = kind == BusKind::kFd ? kPrismaticScales.fd_q : kPrismaticScales.classic_q;
        const double reach = s * (kind == BusKind::kFd ? 2147483647.0 : 32767.0);
        if (j.lower < -reach || j.upper > reach) {
          char buf[160];
          std::snprintf(buf, sizeof buf, "limits [%g, %g] m, the %s position field carries +-%g m", j.lower, j.upper,
                        to_string(kind), reach);
          throw std::invalid_argument("CAN layout: prismatic joint " + j.name + " has " + buf);
        }
      }
    }
    if (static_cast<int>(n.dofs.size()) > max_joints)
      throw std::invalid_argument("CAN layout: finger " + n.name + " has " + std::to_string(n.dofs.size()) +
                                  " joints of its own, a " + to_string(kind) + " node carries at most " +
                                  std::to_string(max_joints));
    const int joints = static_cast<int>(n.dofs.size());
    if (kind == BusKind::kFd) {
      const int room = (64 - FdOffsets::state_samples_at(joints)) / 2;
      n.skin_on_bus = b.skin_samples <= room && b.skin_samples <= 15 ? b.skin_samples : 0;
    }
    b.nodes.push_back(std::move(n));
  }
  for (std::size_t d = 0; d < owner.size(); ++d)
    if (owner[d] < 0)
      throw std::invalid_argument("CAN layout: joint " + hand.dof_names()[d] + " is on no finger (no node carries it)");
  return b;
}

bool BusLayout::has_prismatic() const {
  for (const NodeLayout& n : nodes)
    for (JointKind k : n.kinds)
      if (k == JointKind::kPrismatic) return true;
  return false;
}

int BusLayout::command_frames(int node) const {
  const int joints = static_cast<int>(nodes[static_cast<std::size_t>(node)].dofs.size());
  return kind == BusKind::kFd ? (joints > 0 ? 1 : 0) : joints;
}

int BusLayout::state_frames(int node) const {
  return kind == BusKind::kFd ? 1 : static_cast<int>(nodes[static_cast<std::size_t>(node)].dofs.size()) + 2;
}

int BusLayout::command_len(int node) const {
  const int joints = static_cast<int>(nodes[static_cast<std::size_t>(node)].dofs.size());
  if (joints == 0) return 0;
  if (kind != BusKind::kFd) return 8;
  return fd_len_for(FdOffsets::command_bytes(joints) + (secured ? FdOffsets::kAuthBytes : 0));
}

int BusLayout::command_auth_at(int node) const {
  if (kind != BusKind::kFd || !secured || command_frames(node) == 0) return -1;
  return FdOffsets::command_bytes(static_cast<int>(nodes[static_cast<std::size_t>(node)].dofs.size()));
}

int BusLayout::state_len(int node) const {
  const NodeLayout& n = nodes[static_cast<std::size_t>(node)];
  const int joints = static_cast<int>(n.dofs.size());
  return kind == BusKind::kFd ? fd_len_for(FdOffsets::state_bytes(joints, n.skin_on_bus)) : 8;
}

std::string world_marks_problem(const control::SceneSpec& scene, BusKind kind) {
  const std::vector<control::WorldAnchor> anchors = control::world_anchors(scene);
  const int capacity = world_marks_capacity(kind);
  if (static_cast<int>(anchors.size()) <= capacity) return {};
  std::string names;
  for (const control::WorldAnchor& a : anchors) names += (names.empty() ? "" : ", ") + control::to_string(a);
  const std::string bus = kind == BusKind::kFd ? "CAN FD" : "classic CAN";
  return "the scene's phase-relative parts (`at`) need " + std::to_string(anchors.size()) + " world anchor(s) (" +
         names + "), and " + bus + " carries " +
         (capacity == 0 ? std::string("none (its command frames have no spare byte)")
                        : std::to_string(capacity) + " with each command") +
         ": the plant's world could not start them. Use " +
         (kind == BusKind::kFd ? std::string("fewer anchors, or DDS") : std::string("CAN FD (--fd, 8 anchors) or DDS")) +
         " (docs/can-protocol.md, World marks)";
}

}  // namespace dexphase::bridge::can

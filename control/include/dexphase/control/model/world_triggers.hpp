// Phase-relative timing of the world's scripted parts (docs/scene-format.md,
// "Phase-relative timing"): a disturbance or an obstacle's waypoints may start `after_s`
// after the tick on which a phase first became active, or an event first committed,
// instead of at an absolute time.
//
// The task knows when that happens; the world (sim::World here, the plant's world in a
// HIL session) does not. The scene's distinct anchors (phase or event names) are numbered
// in one order that both sides derive from the scene (`world_anchors`); the executive sets
// bit i of every command's `marks` from the tick anchor i happened on; the world reads the
// bits from the commands it receives (`WorldTriggers::note`) and starts each triggered part
// from the time it first saw the bit. In simulation and in a lockstep session the world
// sees tick k's command before it steps from t = k periods, so a part triggered at tick k
// starts at the same instant in both.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "dexphase/control/spec/scene_spec.hpp"

namespace dexphase::control {

// At most this many distinct anchors per scene (the bits of HandCommand::marks).
inline constexpr std::size_t kMaxWorldAnchors = 64;

struct WorldAnchor {
  TriggerSpec::Anchor kind = TriggerSpec::Anchor::kPhase;
  std::string name;
  bool operator==(const WorldAnchor&) const = default;
};

// The scene's distinct anchors, in the order of their first use: the disturbances' `at`
// in file order, then the obstacles'. Bit i of HandCommand::marks is anchor i.
std::vector<WorldAnchor> world_anchors(const SceneSpec& scene);
// "phase Hold" or "event link_collision"
std::string to_string(const WorldAnchor& a);

// The world side: when each anchor was first seen, and what that makes of the scene's
// triggered parts. Built from the scene (not realtime); note and the queries are realtime.
class WorldTriggers {
 public:
  static constexpr double kNever = std::numeric_limits<double>::infinity();

  WorldTriggers() = default;
  explicit WorldTriggers(const SceneSpec& scene);

  // Bits of `marks` not seen before happened at `t_s` (s of the world's clock).
  void note(std::uint64_t marks, double t_s) {
    std::uint64_t fresh = marks & ~seen_ & valid_;
    if (fresh == 0) return;
    seen_ |= fresh;
    for (std::size_t i = 0; i < anchor_t_s_.size(); ++i)
      if (fresh & (std::uint64_t{1} << i)) anchor_t_s_[i] = t_s;
  }
  std::uint64_t seen() const { return seen_; }
  // When anchor i happened (kNever until its bit was seen).
  double anchor_t_s(std::size_t i) const { return anchor_t_s_[i]; }

  // When disturbance i starts: its `t` without `at`, else its anchor's time plus
  // `after_s` (kNever while the anchor has not happened).
  double disturbance_start_s(std::size_t i) const { return start_s(disturbance_anchor_[i], disturbance_t_[i]); }
  // The time obstacle i's waypoint times count from: 0 without `at`, else its anchor's
  // time plus `after_s` (kNever until then: the obstacle holds its first waypoint).
  double obstacle_origin_s(std::size_t i) const { return start_s(obstacle_anchor_[i], obstacle_after_[i]); }
  // The waypoint time of obstacle i at time t_s: t_s - obstacle_origin_s(i), -inf before.
  double obstacle_local_s(std::size_t i, double t_s) const {
    const double o = obstacle_origin_s(i);
    return o == kNever ? -kNever : t_s - o;
  }

 private:
  double start_s(int anchor, double offset) const {
    if (anchor < 0) return offset;
    const double a = anchor_t_s_[static_cast<std::size_t>(anchor)];
    return a == kNever ? kNever : a + offset;
  }

  std::vector<double> anchor_t_s_;
  std::vector<int> disturbance_anchor_;  // -1: absolute
  std::vector<double> disturbance_t_;     // t, or after_s with an anchor
  std::vector<int> obstacle_anchor_;
  std::vector<double> obstacle_after_;
  std::uint64_t seen_ = 0;
  std::uint64_t valid_ = 0;
};

}  // namespace dexphase::control

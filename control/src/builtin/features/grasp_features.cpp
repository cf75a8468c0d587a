// Features of a grasp held by several fingertips, read from the fingertip sensors and
// the joint encoders only (nothing senses the object itself):
//   grasp_position  where the held object is: the centroid of the fingertips, one axis (B)
//   grasp_load      the force the fingers carry: the sum of their tip forces along a direction
// Replacing an object (the paper's Figure 5) uses both: the height tells the task that the
// table is near (the alert), the load that the table has taken the object's weight.
#include <cmath>
#include <optional>
#include <vector>

#include "builtin/builtins.hpp"
#include "dexphase/control/core/data_manager.hpp"

namespace dexphase::control::builtin {
namespace {

// Finger indices from `fingers` (default: every finger of the hand); empty on error.
std::vector<int> read_fingers(YamlReader& r, const HandModel& hand) {
  std::vector<int> out;
  if (!r.has("fingers")) {
    for (int f = 0; f < static_cast<int>(hand.fingers().size()); ++f) out.push_back(f);
    return out;
  }
  std::string names;
  for (const Finger& f : hand.fingers()) names += (names.empty() ? "" : ", ") + f.name;
  for (const std::string& name : r.strings("fingers")) {
    const int f = hand.finger_index(name);
    if (f < 0) {
      r.error("fingers", "unknown finger '" + name + "'; the hand has: " + names);
      return {};
    }
    out.push_back(f);
  }
  if (out.empty()) r.error("fingers", "expected at least one finger name");
  return out;
}

class GraspPosition final : public Feature {
 public:
  GraspPosition(std::vector<int> fingers, int axis) : fingers_(std::move(fingers)), axis_(axis) {}
  double update(const DataManager& dm) override {
    double sum = 0.0;
    for (int f : fingers_) sum += dm.tip_position_B(f)[axis_];
    return sum / static_cast<double>(fingers_.size());
  }

 private:
  std::vector<int> fingers_;
  int axis_;
};

// `direction` absent: gravity's direction in B (the weight of a held object), or [0, 0, -1]
// without gravity
class GraspLoad final : public Feature {
 public:
  GraspLoad(std::vector<int> fingers, const std::optional<Eigen::Vector3d>& direction)
      : fingers_(std::move(fingers)), given_(direction.has_value()),
        direction_(direction ? Eigen::Vector3d(direction->normalized()) : Eigen::Vector3d(0, 0, -1)) {}
  double update(const DataManager& dm) override {
    if (!given_ && dm.gravity_B().norm() > 0.0) direction_ = dm.gravity_B().normalized();
    double sum = 0.0;
    for (int f : fingers_) sum += dm.tip_force_B(f).dot(direction_);
    return sum;
  }

 private:
  std::vector<int> fingers_;
  bool given_;
  Eigen::Vector3d direction_;
};

}  // namespace

void register_grasp_features(Registry& r) {
  r.add_feature(
      "grasp_position",
      {FeatureKind::kSensor,
       [](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<Feature> {
         std::vector<int> fingers = read_fingers(rd, ctx.hand);
         const std::string a = rd.choice("axis", {"x", "y", "z"}, "z");
         if (fingers.empty()) return nullptr;
         return std::make_unique<GraspPosition>(std::move(fingers), a == "x" ? 0 : (a == "y" ? 1 : 2));
       },
       "centroid of the fingertips along one axis of the hand's base frame B (m). params: fingers "
       "(default all), axis (x|y|z, default z)",
       Manifest{{param::value("fingers", "list of fingers", "", "all", "the fingertips"),
                 param::choice("axis", {"x", "y", "z"}, "z", "the axis of B")},
                true}});
  r.add_feature(
      "grasp_load",
      {FeatureKind::kSensor,
       [](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<Feature> {
         std::vector<int> fingers = read_fingers(rd, ctx.hand);
         std::optional<Eigen::Vector3d> d;
         if (rd.has("direction")) {
           d = rd.vec3("direction", Eigen::Vector3d(0, 0, -1));
           if (d->norm() < 1e-9) {
             rd.error("direction", "expected a non-zero direction [x, y, z]");
             return nullptr;
           }
         }
         if (fingers.empty()) return nullptr;
         return std::make_unique<GraspLoad>(std::move(fingers), d);
       },
       "force the fingers carry: the sum of the force the object exerts on each tip, along "
       "`direction` in B (N; default: gravity's direction in B, the weight of a held object; "
       "[0, 0, -1] without gravity). params: fingers (default all), direction",
       Manifest{{param::value("fingers", "list of fingers", "", "all", "the fingertips"),
                 param::value("direction", "[x, y, z]", "", "gravity", "the direction in B, not zero")},
                true}});
}

}  // namespace dexphase::control::builtin

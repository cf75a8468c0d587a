// Features over what the Cartesian and object laws command (CommandContext, written on
// the tick before) and the fingertip force sensors. A context entry that no law wrote on
// the tick before reads as nothing commanded.
#include <cmath>

#include "model/cartesian_space.hpp"

namespace dexphase::control::builtin {
namespace {

bool tip_fresh(const DataManager& dm, int finger) {
  const CommandContext& cc = dm.command_context();
  return static_cast<std::size_t>(finger) < cc.tip_tick.size() &&
         CommandContext::fresh(cc.tip_tick[static_cast<std::size_t>(finger)], dm.tick_count());
}

// |commanded object velocity| or |acceleration| (context).
class CommandedObject final : public Feature {
 public:
  explicit CommandedObject(bool accel) : accel_(accel) {}
  double update(const DataManager& dm) override {
    const CommandContext& cc = dm.command_context();
    if (!CommandContext::fresh(cc.object_tick, dm.tick_count())) return 0.0;
    return accel_ ? cc.object_acceleration_B.norm() : cc.object_velocity_B.norm();
  }

 private:
  bool accel_;
};

// |desired - measured normal force| (N). The measured normal force is -n . f_tip along
// the law's push direction n, or |f_tip| when the law gives none; with no desired force
// commanded the desired force is 0.
class ForceError final : public Feature {
 public:
  explicit ForceError(int finger) : finger_(finger) {}
  double update(const DataManager& dm) override {
    const Eigen::Vector3d f = dm.tip_force_B(finger_);
    if (!tip_fresh(dm, finger_)) return f.norm();
    const CommandContext& cc = dm.command_context();
    const Eigen::Vector3d n = cc.force_normal_B.col(finger_);
    const double measured = n.squaredNorm() > 0.0 ? -n.dot(f) : f.norm();
    return std::abs(cc.desired_force_n[finger_] - measured);
  }

 private:
  int finger_;
};

// |x_d - x| of the fingertip setpoint (m); 0 when no Cartesian or object law holds the tip.
class PositionError final : public Feature {
 public:
  explicit PositionError(int finger) : finger_(finger) {}
  double update(const DataManager& dm) override {
    if (!tip_fresh(dm, finger_)) return 0.0;
    return (dm.command_context().tip_setpoint_B.col(finger_) - dm.tip_position_B(finger_)).norm();
  }

 private:
  int finger_;
};

// 1 while |f_tip| >= threshold_n, else 0.
class InContact final : public Feature {
 public:
  InContact(int finger, double threshold_n) : finger_(finger), threshold_n_(threshold_n) {}
  double update(const DataManager& dm) override {
    return dm.sensors().tip_force.col(finger_).norm() >= threshold_n_ ? 1.0 : 0.0;
  }

 private:
  int finger_;
  double threshold_n_;
};


}  // namespace

void register_contact_features(Registry& r) {
  r.add_feature("commanded_object_speed",
                {FeatureKind::kContext,
                 [](YamlReader&, const BuildContext&) -> std::unique_ptr<Feature> {
                   return std::make_unique<CommandedObject>(false);
                 },
                 "|commanded object velocity| from the object law (m/s)", Manifest{}});
  r.add_feature("commanded_object_acceleration",
                {FeatureKind::kContext,
                 [](YamlReader&, const BuildContext&) -> std::unique_ptr<Feature> {
                   return std::make_unique<CommandedObject>(true);
                 },
                 "|commanded object acceleration| from the object law (m/s^2)", Manifest{}});
  r.add_feature("force_error",
                finger_feature(FeatureKind::kSensor,
                          "|desired - measured normal force| of a fingertip (N). params: finger",
                          [](YamlReader&, int f) { return std::make_unique<ForceError>(f); }));
  r.add_feature("position_error",
                finger_feature(FeatureKind::kSensor,
                          "|x_d - x| of a fingertip's Cartesian or object-law setpoint (m). params: finger",
                          [](YamlReader&, int f) { return std::make_unique<PositionError>(f); }));
  r.add_feature("in_contact",
                finger_feature(FeatureKind::kSensor,
                          "1 while |tip force| >= threshold_n, else 0. params: finger, threshold_n (N, default 0.1)",
                          [](YamlReader& rd, int f) {
                            return std::make_unique<InContact>(f, rd.number("threshold_n", 0.1, Range::positive_only()));
                          },
                          {param::number("threshold_n", "N", Range::positive_only(), "0.1",
                                         "the tip force from which the finger is in contact")}));
}

}  // namespace dexphase::control::builtin

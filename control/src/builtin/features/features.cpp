// dexphase's own features. Sensor-based ones read the tick's sensor frame and the
// kinematics; context-based ones read what the phases commanded.
#include <cmath>

#include "builtin/builtins.hpp"
#include "dexphase/control/core/data_manager.hpp"

namespace dexphase::control::builtin {
namespace {

class ForceMagnitude final : public Feature {
 public:
  explicit ForceMagnitude(int finger) : finger_(finger) {}
  double update(const DataManager& dm) override { return dm.sensors().tip_force.col(finger_).norm(); }

 private:
  int finger_;
};

class ForceComponent final : public Feature {
 public:
  ForceComponent(int finger, int axis) : finger_(finger), axis_(axis) {}
  double update(const DataManager& dm) override { return dm.sensors().tip_force(axis_, finger_); }

 private:
  int finger_, axis_;
};

class JointSignal final : public Feature {
 public:
  enum class Which { kPosition, kVelocity, kTorque };
  JointSignal(int dof, Which which) : dof_(dof), which_(which) {}
  double update(const DataManager& dm) override {
    switch (which_) {
      case Which::kPosition: return dm.sensors().q[dof_];
      case Which::kVelocity: return dm.sensors().qd[dof_];
      case Which::kTorque: return dm.sensors().tau[dof_];
    }
    return 0.0;
  }

 private:
  int dof_;
  Which which_;
};

class StressRate final : public Feature {
 public:
  StressRate(int finger, bool absolute) : finger_(finger), absolute_(absolute) {}
  double update(const DataManager& dm) override {
    const double v = dm.sensors().stress_rate[finger_];
    return absolute_ ? std::abs(v) : v;
  }

 private:
  int finger_;
  bool absolute_;
};

// Largest |a| among this tick's skin-accelerometer samples.
class SkinAccelPeak final : public Feature {
 public:
  explicit SkinAccelPeak(int finger) : finger_(finger) {}
  double update(const DataManager& dm) override {
    const auto& a = dm.sensors().skin_accel;
    if (a.cols() == 0) return 0.0;
    return a.row(finger_).cwiseAbs().maxCoeff();
  }

 private:
  int finger_;
};

class TipSpeed final : public Feature {
 public:
  explicit TipSpeed(int finger) : finger_(finger) {}
  double update(const DataManager& dm) override { return dm.tip_velocity_B(finger_).norm(); }

 private:
  int finger_;
};

class Constant final : public Feature {
 public:
  explicit Constant(double v) : v_(v) {}
  double update(const DataManager&) override { return v_; }

 private:
  double v_;
};

// Commanded fingertip speed or acceleration magnitude (context).
class CommandedTip final : public Feature {
 public:
  CommandedTip(int finger, bool accel) : finger_(finger), accel_(accel) {}
  double update(const DataManager& dm) override {
    const auto& c = dm.command_context();
    return accel_ ? c.tip_acceleration_B.col(finger_).norm() : c.tip_velocity_B.col(finger_).norm();
  }

 private:
  int finger_;
  bool accel_;
};

class DesiredForce final : public Feature {
 public:
  explicit DesiredForce(int finger) : finger_(finger) {}
  double update(const DataManager& dm) override { return dm.command_context().desired_force_n[finger_]; }

 private:
  int finger_;
};


Registry::FeatureType joint_feature(JointSignal::Which which, std::string doc) {
  return {FeatureKind::kSensor,
          [which](YamlReader& r, const BuildContext& ctx) -> std::unique_ptr<Feature> {
            const int d = read_dof(r, "joint", ctx.hand);
            if (d < 0) return nullptr;
            return std::make_unique<JointSignal>(d, which);
          },
          std::move(doc), Manifest{{param::joint()}}};
}

}  // namespace

void register_features(Registry& r) {
  r.add_feature("force_magnitude",
                finger_feature(FeatureKind::kSensor, "|f| of a fingertip force sensor (N). params: finger",
                               [](YamlReader&, int f) { return std::make_unique<ForceMagnitude>(f); }));
  r.add_feature("force_component",
                finger_feature(FeatureKind::kSensor,
                               "one axis of a fingertip force, tip frame (N). params: finger, axis (x|y|z)",
                               [](YamlReader& rd, int f) {
                                 const std::string a = rd.choice("axis", {"x", "y", "z"}, "z");
                                 return std::make_unique<ForceComponent>(f, a == "x" ? 0 : (a == "y" ? 1 : 2));
                               },
                               {param::choice("axis", {"x", "y", "z"}, "z", "the axis of the tip frame")}));
  r.add_feature("joint_position", joint_feature(JointSignal::Which::kPosition, "joint position (rad or m). params: joint"));
  r.add_feature("joint_velocity", joint_feature(JointSignal::Which::kVelocity, "joint velocity. params: joint"));
  r.add_feature("joint_torque", joint_feature(JointSignal::Which::kTorque, "measured joint torque. params: joint"));
  r.add_feature("stress_rate",
                finger_feature(FeatureKind::kSensor,
                               "skin normal stress rate (kPa/s). params: finger, absolute (default true)",
                               [](YamlReader& rd, int f) {
                                 return std::make_unique<StressRate>(f, rd.boolean("absolute", true));
                               },
                               {param::flag("absolute", true, "the rate's magnitude")}));
  r.add_feature("skin_accel_peak",
                finger_feature(FeatureKind::kSensor, "largest |skin acceleration| this tick (m/s^2). params: finger",
                               [](YamlReader&, int f) { return std::make_unique<SkinAccelPeak>(f); }));
  r.add_feature("tip_speed",
                finger_feature(FeatureKind::kSensor, "fingertip speed from J q-dot (m/s). params: finger",
                               [](YamlReader&, int f) { return std::make_unique<TipSpeed>(f); }));
  r.add_feature("commanded_tip_speed",
                finger_feature(FeatureKind::kContext, "commanded fingertip speed (m/s). params: finger",
                               [](YamlReader&, int f) { return std::make_unique<CommandedTip>(f, false); }));
  r.add_feature("commanded_tip_acceleration",
                finger_feature(FeatureKind::kContext, "commanded fingertip acceleration (m/s^2). params: finger",
                               [](YamlReader&, int f) { return std::make_unique<CommandedTip>(f, true); }));
  r.add_feature("desired_force",
                finger_feature(FeatureKind::kContext, "desired normal force of a finger (N). params: finger",
                               [](YamlReader&, int f) { return std::make_unique<DesiredForce>(f); }));
  r.add_feature("constant", {FeatureKind::kContext,
                             [](YamlReader& rd, const BuildContext&) -> std::unique_ptr<Feature> {
                               return std::make_unique<Constant>(rd.required_number("value"));
                             },
                             "a fixed value. params: value",
                             Manifest{{param::required_number("value", "", Range::any(), "the value")}}});
}

}  // namespace dexphase::control::builtin

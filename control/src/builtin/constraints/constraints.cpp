// dexphase's own constraint quantities.
#include "builtin/builtins.hpp"
#include "dexphase/control/core/data_manager.hpp"

namespace dexphase::control::builtin {
namespace {

class JointQuantity final : public ConstraintQuantity {
 public:
  JointQuantity(int dof, bool torque) : dof_(dof), torque_(torque) {}
  double value(const DataManager& dm, const PhaseView&) override {
    return torque_ ? dm.sensors().tau[dof_] : dm.sensors().q[dof_];
  }

 private:
  int dof_;
  bool torque_;
};

class FeatureQuantity final : public ConstraintQuantity {
 public:
  explicit FeatureQuantity(int index) : index_(index) {}
  double value(const DataManager& dm, const PhaseView&) override { return dm.feature(index_); }

 private:
  int index_;
};

class TimeInPhaseQuantity final : public ConstraintQuantity {
 public:
  double value(const DataManager&, const PhaseView& p) override { return p.time_in_phase_s; }
};

class ImpedanceForce final : public ConstraintQuantity {
 public:
  double value(const DataManager& dm, const PhaseView& p) override {
    return (p.law && p.setpoint) ? p.law->effort(dm, *p.setpoint) : 0.0;
  }
};

class SetpointAcceleration final : public ConstraintQuantity {
 public:
  double value(const DataManager&, const PhaseView& p) override { return p.setpoint ? p.setpoint->xdd.norm() : 0.0; }
};

Registry::ConstraintType joint_constraint(bool torque, std::string doc) {
  return {false,
          [torque](YamlReader& r, const BuildContext& ctx) -> std::unique_ptr<ConstraintQuantity> {
            const int d = read_dof(r, "joint", ctx.hand);
            if (d < 0) return nullptr;
            return std::make_unique<JointQuantity>(d, torque);
          },
          std::move(doc), Manifest{{param::joint()}}};
}

}  // namespace

void register_constraints(Registry& r) {
  r.add_constraint("joint_position", joint_constraint(false, "a joint's position against limits. params: joint"));
  r.add_constraint("joint_torque", joint_constraint(true, "a joint's measured torque against limits. params: joint"));
  r.add_constraint("feature", {false,
                               [](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<ConstraintQuantity> {
                                 const std::string name = rd.required_string("feature");
                                 if (name.empty()) return nullptr;
                                 if (name == kTimeInPhaseFeature) return std::make_unique<TimeInPhaseQuantity>();
                                 int index = -1;
                                 if (ctx.feature_names) {
                                   for (std::size_t i = 0; i < ctx.feature_names->size(); ++i)
                                     if ((*ctx.feature_names)[i] == name) index = static_cast<int>(i);
                                   if (index < 0) {
                                     rd.error("feature", "unknown feature `" + name + "`");
                                     return nullptr;
                                   }
                                 }
                                 return std::make_unique<FeatureQuantity>(index);
                               },
                               "any feature's value against limits. params: feature",
                               Manifest{{param::required_value("feature", "a feature", "", "",
                                                               "one of the task's features, or time_in_phase")}}});
  r.add_constraint("impedance_force", {false,
                                       [](YamlReader&, const BuildContext&) -> std::unique_ptr<ConstraintQuantity> {
                                         return std::make_unique<ImpedanceForce>();
                                       },
                                       "the force (or torque) the control law exerts against its setpoint error",
                                       Manifest{}});
  r.add_constraint("setpoint_acceleration",
                   {false,
                    [](YamlReader&, const BuildContext&) -> std::unique_ptr<ConstraintQuantity> {
                      return std::make_unique<SetpointAcceleration>();
                    },
                    "|commanded setpoint acceleration|", Manifest{}});
}

}  // namespace dexphase::control::builtin

// The workspace, friction-cone and contact-normal-force constraints
// (control/src/builtin/constraints/contact_constraints.cpp): their values on hand-made sensor frames,
// the contact normal taken from the law, soft and hard onsets, bad params, and no
// allocation when they are evaluated.
#include <gtest/gtest.h>

#include <cmath>

#include "dexphase/control/core/constraint.hpp"
#include "support/alloc_counter.hpp"
#include "support/law_rig.hpp"

namespace dexphase::testing {
namespace {

std::unique_ptr<ConstraintQuantity> make(LawRig& rig, const std::string& yaml) {
  Diagnostics d;
  auto q = Registry::builtin().make_constraint(plugin(yaml, "task.phases.P.constraints.c"), rig.ctx, d);
  EXPECT_FALSE(d.has_errors()) << d.str();
  return q;
}

double value(LawRig& rig, ConstraintQuantity& q) {
  PhaseView view;
  view.law = rig.law.get();
  view.setpoint = &rig.sp;
  return q.value(rig.dm, view);
}

// force the object exerts on the left tip, in the tip frame (= B at q = 0)
void press(LawRig& rig, const Eigen::Vector3d& f) {
  rig.frame.tip_force.col(0) = f;
  rig.tick();
}

TEST(FrictionCone, TangentialOverNormalAlongAFixedNormal) {
  LawRig rig(two_finger_hand(), {"left"}, "{type: joint_impedance}");
  auto q = make(rig, "{type: friction_cone, finger: left, normal: [2, 0, 0]}");
  ASSERT_TRUE(q);
  press(rig, {-2.0, 0.0, 0.5});  // the tip pushes +x with 2 N and drags 0.5 N along -z
  EXPECT_DOUBLE_EQ(value(rig, *q), 0.25);
  press(rig, {-1.0, 0.6, -0.8});  // |f_t| = 1
  EXPECT_DOUBLE_EQ(value(rig, *q), 1.0);
  press(rig, {-0.01, 0.0, 0.02});  // below min_force_n (0.05 N): no contact
  EXPECT_EQ(value(rig, *q), 0.0);
  press(rig, {0.5, 0.0, 0.5});  // pulling: the normal force is floored at min_force_n
  EXPECT_DOUBLE_EQ(value(rig, *q), 0.5 / 0.05);
}

TEST(FrictionCone, NormalFromTheLawsPushDirection) {
  LawRig rig(two_finger_hand(), {"left"}, "{type: cartesian_impedance, stiffness: 100}");
  auto q = make(rig, "{type: friction_cone, finger: left}");
  ASSERT_TRUE(q);
  press(rig, {0.0, 0.0, -1.0});
  EXPECT_EQ(value(rig, *q), 0.0) << "no law has published a normal yet";
  rig.hold_here();
  rig.sp.x.segment<3>(0) += Eigen::Vector3d(0.0, 0.0, -0.01);  // the law pushes along -z
  rig.compute();
  press(rig, {0.3, 0.0, 1.5});  // the surface pushes back +z with 1.5 N, drags 0.3 N
  EXPECT_NEAR(value(rig, *q), 0.2, 1e-12);
  rig.tick();  // two ticks later the published normal is stale
  rig.tick();
  EXPECT_EQ(value(rig, *q), 0.0);
}

TEST(ContactNormalForce, ReadsThePushAlongTheNormal) {
  LawRig rig(two_finger_hand(), {"left"}, "{type: joint_impedance}");
  auto q = make(rig, "{type: contact_normal_force, finger: left, normal: [1, 0, 0]}");
  ASSERT_TRUE(q);
  press(rig, {-3.0, 0.0, 1.0});
  EXPECT_DOUBLE_EQ(value(rig, *q), 3.0);
  press(rig, {0.5, 0.0, 0.0});
  EXPECT_DOUBLE_EQ(value(rig, *q), -0.5);
  // a range is two constraints: too little force is a `below` violation
  Constraint low("grip_low", true, make(rig, "{type: contact_normal_force, finger: left, normal: [1, 0, 0]}"), 0.5,
                 0.2, false, EventIndex(0), Constraint::Reaction::kNone);
  PhaseView view;
  press(rig, {-1.0, 0.0, 0.0});
  EXPECT_FALSE(low.evaluate(rig.dm, view).soft);
  press(rig, {-0.4, 0.0, 0.0});
  EXPECT_TRUE(low.evaluate(rig.dm, view).soft_onset);
  EXPECT_FALSE(low.state().hard);
  press(rig, {-0.1, 0.0, 0.0});
  EXPECT_TRUE(low.evaluate(rig.dm, view).hard_onset);
  EXPECT_DOUBLE_EQ(low.state().value, 0.1);
}

TEST(Workspace, SignedDistanceOutsideTheBox) {
  LawRig rig(two_finger_hand(), {"left"}, "{type: joint_impedance}");
  rig.tick();
  const Eigen::Vector3d p = rig.dm.tip_position_B(0);
  auto box = [&](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "{type: workspace, finger: left, min: [%.9g, %.9g, %.9g], max: [%.9g, %.9g, %.9g]}",
                  lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z());
    return make(rig, buf);
  };
  // inside, 3 mm from the nearest face (+x)
  auto inside = box(p - Eigen::Vector3d(0.01, 0.01, 0.01), p + Eigen::Vector3d(0.003, 0.02, 0.02));
  ASSERT_TRUE(inside);
  EXPECT_NEAR(value(rig, *inside), -0.003, 1e-12);
  // outside by 3 mm in x and 4 mm in z: 5 mm
  auto outside = box(p + Eigen::Vector3d(0.003, -0.01, 0.004), p + Eigen::Vector3d(0.02, 0.01, 0.02));
  ASSERT_TRUE(outside);
  EXPECT_NEAR(value(rig, *outside), 0.005, 1e-12);

  Constraint c("stay", false, std::move(outside), 0.0, 0.006, true, EventIndex(0),
               Constraint::Reaction::kHold);
  PhaseView view;
  const Constraint::State& s = c.evaluate(rig.dm, view);
  EXPECT_TRUE(s.soft_onset);
  EXPECT_FALSE(s.hard);
}

TEST(ContactConstraints, EvaluateWithoutAllocating) {
  LawRig rig(two_finger_hand(), {"left"}, "{type: cartesian_impedance}");
  auto cone = make(rig, "{type: friction_cone, finger: left}");
  auto normal = make(rig, "{type: contact_normal_force, finger: left, normal: [1, 0, 0]}");
  auto ws = make(rig, "{type: workspace, finger: left, min: [-1, -1, -1], max: [1, 1, 1]}");
  rig.hold_here();
  rig.compute();
  press(rig, {-1.0, 0.0, 0.2});
  double sum = 0.0;
  {
    CountAllocations count;
    for (int i = 0; i < 100; ++i) sum += value(rig, *cone) + value(rig, *normal) + value(rig, *ws);
    if (AllocCounter::available()) {
      EXPECT_EQ(count.count(), 0u);
    }
  }
  EXPECT_TRUE(std::isfinite(sum));
}

struct Bad {
  const char* yaml;
  const char* path;
  const char* message;
};

TEST(ContactConstraints, BadParamsNameTheElement) {
  const Bad cases[] = {
      {"{type: friction_cone}", "task.phases.P.constraints.c", "missing required key `finger`"},
      {"{type: friction_cone, finger: thumb}", "task.phases.P.constraints.c.finger", "unknown finger `thumb`"},
      {"{type: friction_cone, finger: left, normal: [0, 0, 0]}", "task.phases.P.constraints.c.normal",
       "the direction must not be zero"},
      {"{type: contact_normal_force, finger: left, normal: up}", "task.phases.P.constraints.c.normal",
       "expected `law` or a direction [x, y, z] in B"},
      {"{type: friction_cone, finger: left, min_force_n: 0}", "task.phases.P.constraints.c.min_force_n",
       "expected a number > 0"},
      {"{type: workspace, finger: left, max: [1, 1, 1]}", "task.phases.P.constraints.c.min", "required"},
      {"{type: workspace, finger: left, min: [0, 0, 2], max: [1, 1, 1]}", "task.phases.P.constraints.c.max",
       "must be >= that of `min`"},
      {"{type: workspace, finger: left, min: [0, 0], max: [1, 1, 1]}", "task.phases.P.constraints.c.min",
       "expected a list of 3 numbers"},
  };
  LawRig rig(two_finger_hand(), {"left"}, "{type: joint_impedance}");
  for (const Bad& b : cases) {
    Diagnostics d;
    auto q = Registry::builtin().make_constraint(plugin(b.yaml, "task.phases.P.constraints.c"), rig.ctx, d);
    EXPECT_FALSE(q) << b.yaml;
    bool found = false;
    for (const Diagnostic& x : d.items())
      found |= x.path == b.path && x.message.find(b.message) != std::string::npos;
    EXPECT_TRUE(found) << b.yaml << "\n" << d.str();
  }
}

}  // namespace
}  // namespace dexphase::testing

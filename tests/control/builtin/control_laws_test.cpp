// The Cartesian, normal-force and cooperative object laws (docs/control-laws.md): the
// J^T F mapping checked by virtual work, gravity compensation, effort, what they publish,
// continuing setpoints across phase shifts, force control with anti-windup, and the
// distribution of an object wrench plus internal forces.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <vector>

#include "dexphase/control/core/executive.hpp"
#include "dexphase/control/model/grasp.hpp"
#include "support/law_rig.hpp"

namespace dexphase::testing {
namespace {

// a bent pose of the three-finger hand: every finger (abd, j1, j2) = (0.1, 0.3, 0.5)
Eigen::VectorXd bent3(double abd = 0.1) {
  Eigen::VectorXd q(9);
  for (int i = 0; i < 3; ++i) q.segment<3>(3 * i) << abd, 0.3, 0.5;
  return q;
}

// tau_d = J^T F, checked against the virtual work F . dx / dq_d by central differences
TEST(CartesianImpedance, TorquesProduceTheCommandedTipForceByVirtualWork) {
  LawRig rig(three_finger_hand(), {"f1", "f2"},
             "{type: cartesian_impedance, stiffness: [100, 200, 300], damping: 5, gravity_compensation: false}");
  rig.frame.q = bent3();
  rig.frame.q[0] = 0.2;  // f1 abducted more: not a symmetric pose
  rig.tick();
  rig.hold_here();
  const Eigen::Vector3d offset[2] = {{0.01, -0.02, 0.005}, {-0.004, 0.003, 0.02}};
  for (int i = 0; i < 2; ++i) rig.sp.x.segment<3>(3 * i) += offset[i];
  rig.compute();
  const Eigen::Vector3d K(100, 200, 300);
  for (int i = 0; i < 2; ++i) {
    const int f = rig.ctx.fingers[static_cast<std::size_t>(i)];
    const Eigen::Vector3d F = K.cwiseProduct(offset[i]);
    for (int d : rig.hand.fingers()[static_cast<std::size_t>(f)].dofs) {
      const double h = 1e-6;
      Eigen::VectorXd qp = rig.frame.q, qm = rig.frame.q;
      qp[d] += h;
      qm[d] -= h;
      const double virtual_work = F.dot(rig.tip_at(f, qp) - rig.tip_at(f, qm)) / (2 * h);
      EXPECT_NEAR(rig.cmd.tau_ff[d], virtual_work, 1e-8) << "joint " << rig.hand.dof_joint(d).name;
      EXPECT_EQ(rig.cmd.kp[d], 0.0);
      EXPECT_EQ(rig.cmd.kd[d], 0.0);
    }
  }
  // the third finger is not the phase's: untouched
  for (int d : rig.hand.fingers()[2].dofs) EXPECT_EQ(rig.cmd.tau_ff[d], 0.0);
}

// a parallel gripper (tests/data/mimic_gripper.urdf): one actuated joint `grip`, the right
// finger and both tips its mimic followers, so fingers `left` and `right` share dof 0
const HandModel& mimic_gripper() {
  static const HandModel hand = HandModel::from_urdf_file(DEXPHASE_SOURCE_DIR "/tests/data/mimic_gripper.urdf");
  return hand;
}

// Both fingers of one motor: the motor torque is the sum of the fingers' J_i^T F_i (the
// virtual work of both tip forces over the one joint), and gravity is added once
TEST(CartesianImpedance, FingersSharingADofSumTheirTorquesOnIt) {
  const HandModel& hand = mimic_gripper();
  ASSERT_EQ(hand.dof(), 1);
  for (const bool gravity : {false, true}) {
    LawRig rig(hand, {"left", "right"},
               std::string("{type: cartesian_impedance, stiffness: [100, 200, 300], damping: 0, gravity_compensation: ") +
                   (gravity ? "true}" : "false}"));
    rig.frame.q[0] = 0.012;
    rig.tick();
    rig.hold_here();
    const Eigen::Vector3d offset[2] = {{0.002, -0.01, 0.004}, {-0.003, 0.006, 0.001}};
    for (int i = 0; i < 2; ++i) rig.sp.x.segment<3>(3 * i) += offset[i];
    rig.compute();
    const Eigen::Vector3d K(100, 200, 300);
    const double h = 1e-6;
    const Eigen::VectorXd qp = rig.frame.q.array() + h, qm = rig.frame.q.array() - h;  // the one joint
    double each[2], virtual_work = 0.0;
    for (int i = 0; i < 2; ++i) {
      const int f = rig.ctx.fingers[static_cast<std::size_t>(i)];
      each[i] = K.cwiseProduct(offset[i]).dot(rig.tip_at(f, qp) - rig.tip_at(f, qm)) / (2 * h);
      virtual_work += each[i];
    }
    ASSERT_GT(std::abs(each[0]), 0.1);  // each finger alone would be a different torque
    ASSERT_GT(std::abs(each[1]), 0.1);
    const double g = gravity ? rig.dm.gravity_torques()[0] : 0.0;
    EXPECT_NEAR(rig.cmd.tau_ff[0], virtual_work + g, 1e-8) << (gravity ? "with" : "without") << " gravity";
    EXPECT_EQ(rig.cmd.kp[0], 0.0);
    EXPECT_EQ(rig.cmd.kd[0], 0.0);
  }
  // with servo damping the tip dampers' diagonals sum in the one joint's kd
  LawRig rig(hand, {"left", "right"}, "{type: cartesian_impedance, damping: [2, 3, 4], servo_damping: true}");
  rig.compute();
  const Eigen::Vector3d D(2, 3, 4);
  double kd = 0.0;
  for (int f : {0, 1}) kd += rig.dm.tip_jacobian_B(f).col(0).dot(D.cwiseProduct(rig.dm.tip_jacobian_B(f).col(0)));
  EXPECT_NEAR(rig.cmd.kd[0], kd, 1e-15);
}

TEST(CartesianImpedance, GravityTermEqualsHandModelGravityTorques) {
  LawRig rig(three_finger_hand(), {"f1", "f2", "f3"}, "{type: cartesian_impedance}");
  rig.frame.q = bent3();
  rig.tick();
  rig.hold_here();  // no setpoint gap, no motion: only gravity remains
  rig.compute();
  std::vector<Eigen::Isometry3d> X(rig.hand.links().size());
  rig.hand.forward_kinematics(rig.frame.q, X);
  Eigen::VectorXd g(rig.hand.dof());
  rig.hand.gravity_torques(X, Eigen::Vector3d(0, 0, -9.81), g);
  ASSERT_GT(g.norm(), 1e-3);
  for (int d = 0; d < rig.hand.dof(); ++d) EXPECT_EQ(rig.cmd.tau_ff[d], g[d]) << d;
}

TEST(CartesianImpedance, DampingAndFeedforwardEnterTheTipForce) {
  LawRig rig(two_finger_hand(), {"left"},
             "{type: cartesian_impedance, stiffness: 0, damping: [2, 3, 4], gravity_compensation: false}");
  rig.tick();
  rig.hold_here();
  rig.sp.xd.segment<3>(0) << 0.1, 0.0, -0.2;
  rig.sp.f.segment<3>(0) << 0.5, 0.0, 0.25;
  rig.compute();
  const Eigen::Vector3d F(2 * 0.1 + 0.5, 0.0, 4 * -0.2 + 0.25);
  const auto& J = rig.dm.tip_jacobian_B(0);
  for (int d : rig.hand.fingers()[0].dofs) EXPECT_NEAR(rig.cmd.tau_ff[d], J.col(d).dot(F), 1e-15);
}

// servo_damping: the same joint torque at the measured velocity, the tip damper's diagonal
// through the joints' kd (closed by the hand), the joints' coupling in tau_ff
TEST(CartesianImpedance, ServoDampingIsTheSameTorqueWithTheDamperInTheJointServo) {
  const char* law = "{type: cartesian_impedance, stiffness: [100, 200, 300], damping: [2, 3, 4], gravity_compensation: true%s}";
  char plain_yaml[256], servo_yaml[256];
  std::snprintf(plain_yaml, sizeof plain_yaml, law, "");
  std::snprintf(servo_yaml, sizeof servo_yaml, law, ", servo_damping: true");
  LawRig plain(three_finger_hand(), {"f1", "f2"}, plain_yaml);
  LawRig servo(three_finger_hand(), {"f1", "f2"}, servo_yaml);
  for (LawRig* rig : {&plain, &servo}) {
    rig->frame.q = bent3();
    rig->frame.q[0] = 0.2;
    for (int d = 0; d < rig->hand.dof(); ++d) rig->frame.qd[d] = 0.3 * std::sin(1.7 * d + 0.4);  // moving joints
    rig->tick();
    rig->hold_here();
    rig->sp.x.segment<3>(0) += Eigen::Vector3d(0.01, -0.02, 0.005);
    rig->sp.xd.segment<3>(3) << 0.05, 0.0, -0.1;
    rig->compute();
  }
  for (int f : {0, 1}) {
    const auto& J = servo.dm.tip_jacobian_B(f);
    const Eigen::Vector3d D(2, 3, 4);
    for (int d : servo.hand.fingers()[static_cast<std::size_t>(f)].dofs) {
      // what the hand applies at the measured velocity: tau_ff + kd (qd_des - qd)
      const double applied = servo.cmd.tau_ff[d] + servo.cmd.kd[d] * (servo.cmd.qd_des[d] - servo.frame.qd[d]);
      EXPECT_NEAR(applied, plain.cmd.tau_ff[d], 1e-12) << "finger " << f << " joint " << d;
      EXPECT_NEAR(servo.cmd.kd[d], J.col(d).dot(D.cwiseProduct(J.col(d))), 1e-15);
      EXPECT_GT(servo.cmd.kd[d], 0.0);
      EXPECT_EQ(servo.cmd.qd_des[d], 0.0);
      EXPECT_EQ(servo.cmd.kp[d], 0.0);
      EXPECT_EQ(plain.cmd.kd[d], 0.0);
    }
  }
  for (int d : servo.hand.fingers()[2].dofs) EXPECT_EQ(servo.cmd.kd[d], 0.0);  // not the phase's finger
}

TEST(CartesianImpedance, EffortIsTheImpedanceForceOfTheSetpointGap) {
  LawRig rig(two_finger_hand(), {"left", "right"}, "{type: cartesian_impedance, stiffness: [100, 200, 300]}");
  rig.tick();
  rig.hold_here();
  rig.sp.x.segment<3>(0) += Eigen::Vector3d(0.01, 0.02, -0.01);  // K dx = (1, 4, -3)
  rig.sp.x.segment<3>(3) += Eigen::Vector3d(0.0, 0.0, 0.005);    // (0, 0, 1.5)
  rig.sp.xd.setConstant(0.3);                                     // damping is not effort
  EXPECT_DOUBLE_EQ(rig.law->effort(rig.dm, rig.sp), std::sqrt(1.0 + 16.0 + 9.0 + 2.25));
  // the impedance_force constraint reads it (the paper's Figure 3)
  auto q = Registry::builtin().make_constraint(plugin("{type: impedance_force}"), rig.ctx, rig.diags);
  ASSERT_TRUE(q);
  PhaseView view;
  view.law = rig.law.get();
  view.setpoint = &rig.sp;
  EXPECT_DOUBLE_EQ(q->value(rig.dm, view), std::sqrt(28.25));
}

TEST(CartesianImpedance, PublishesSetpointMotionAndDesiredForce) {
  LawRig rig(two_finger_hand(), {"right"}, "{type: cartesian_impedance, stiffness: 100}");
  rig.tick();
  rig.hold_here();
  rig.sp.x.segment<3>(0) += Eigen::Vector3d(-0.02, 0.0, 0.0);
  rig.sp.xd.segment<3>(0) << -0.05, 0.0, 0.01;
  rig.sp.xdd.segment<3>(0) << 0.5, 0.0, 0.0;
  rig.compute();
  const CommandContext& cc = rig.dm.command_context();
  EXPECT_EQ(cc.tip_setpoint_B.col(1), Eigen::Vector3d(rig.sp.x.segment<3>(0)));
  EXPECT_EQ(cc.tip_velocity_B.col(1), Eigen::Vector3d(-0.05, 0.0, 0.01));
  EXPECT_EQ(cc.tip_acceleration_B.col(1), Eigen::Vector3d(0.5, 0.0, 0.0));
  EXPECT_DOUBLE_EQ(cc.desired_force_n[1], 2.0);
  EXPECT_EQ(cc.force_normal_B.col(1), Eigen::Vector3d(-1.0, 0.0, 0.0));
  EXPECT_EQ(cc.tip_tick[1], rig.dm.tick_count());
  EXPECT_EQ(cc.tip_tick[0], CommandContext::kNever);
}

TEST(CartesianImpedance, ContinuesFromJointStiffnessAtTheTipOfQDes) {
  LawRig rig(two_finger_hand(), {"left", "right"}, "{type: cartesian_impedance}");
  rig.tick();
  HandCommand last;
  last.resize(rig.hand.dof());
  // the left finger was held at q_des by joint stiffness, the right one was limp
  last.kp[0] = last.kp[1] = 2.0;
  last.q_des[0] = 0.2;
  last.q_des[1] = 0.35;
  Eigen::VectorXd x(6), xd(6);
  rig.law->measure(rig.dm, x, xd);
  const Eigen::Vector3d measured_right = x.segment<3>(3);
  rig.law->continue_from(rig.dm, last, x);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(4);
  q[0] = 0.2;
  q[1] = 0.35;
  EXPECT_EQ(Eigen::Vector3d(x.segment<3>(0)), rig.tip_at(0, q));
  EXPECT_EQ(Eigen::Vector3d(x.segment<3>(3)), measured_right);
}

TEST(CartesianImpedance, ContinuesATorqueModeTipSetpointOnlyFromTheTickBefore) {
  LawRig rig(two_finger_hand(), {"left"}, "{type: cartesian_impedance}");
  rig.tick();
  HandCommand last;
  last.resize(rig.hand.dof());  // kp = 0: torque mode
  CommandContext& cc = rig.dm.command_context();
  const Eigen::Vector3d stored(-0.03, 0.001, -0.12);
  cc.tip_setpoint_B.col(0) = stored;
  Eigen::VectorXd x(3), xd(3);
  // written on the tick before: continued exactly
  cc.tip_tick[0] = rig.dm.tick_count() - 1;
  rig.law->measure(rig.dm, x, xd);
  rig.law->continue_from(rig.dm, last, x);
  EXPECT_EQ(Eigen::Vector3d(x), stored);
  // two ticks old (a joint or relax phase came between): the measured tip
  cc.tip_tick[0] = rig.dm.tick_count() - 2;
  rig.law->measure(rig.dm, x, xd);
  rig.law->continue_from(rig.dm, last, x);
  EXPECT_EQ(Eigen::Vector3d(x), rig.dm.tip_position_B(0));
}

// --- continuity across phase shifts, in an executive ---

struct TaskRun {
  explicit TaskRun(TaskSpec& spec, const HandModel& hand = two_finger_hand())
      : backend(hand), exec(spec, hand, backend.layout()) {
    backend.activate(nullptr);
    frame.resize(backend.layout());
  }
  const ActionPhase& phase(const std::string& name) const {
    const auto* a = dynamic_cast<const ActionPhase*>(exec.task().find_phase(name));
    if (!a) throw std::runtime_error("no action phase " + name);
    return *a;
  }
  void step() {
    backend.advance(tick * 1e-3);
    backend.read(frame);
    backend.write(exec.tick(std::chrono::milliseconds(tick), frame));
    ++tick;
  }
  std::string active() const {
    for (const auto& p : exec.task().phases())
      if (p->active() && p->type() == PhaseType::kAction) return p->name();
    return "-";
  }
  ScriptedHand backend;
  Executive exec;
  SensorFrame frame;
  int tick = 0;
};

// the last setpoint of each phase and the first of its successor, in order of the shifts
struct Shift {
  std::string from, to;
  Eigen::VectorXd last, first;
};
std::vector<Shift> run_shifts(TaskRun& run, int ticks) {
  std::vector<Shift> out;
  std::string prev = "-";
  Eigen::VectorXd prev_x;
  for (int i = 0; i < ticks && !run.exec.finished(); ++i) {
    run.step();
    const std::string now = run.active();
    const Eigen::VectorXd x = run.phase(now).setpoint().x;
    if (now != prev && prev != "-") out.push_back({prev, now, prev_x, x});
    prev = now;
    prev_x = x;
  }
  return out;
}

TEST(Continuity, CartesianAndObjectShiftsDoNotStepTheSetpoint) {
  TaskBuilder b;
  b.manager("Top", {chain("main", "A", {"A", "B", "C", "D", "E"})});
  const std::vector<std::string> both = {"left", "right"};
  auto& a = b.action("A", both, "{type: cartesian_impedance, stiffness: 200}");
  a.trajectory = plugin("{type: min_jerk_tip, duration_s: 0.03, offset: {left: [0.01, 0, 0], right: [-0.01, 0, 0.002]}}");
  a.exits = {exit_to("trajectory_done", to_phase("B"))};
  auto& bb = b.action("B", both, "{type: cartesian_impedance, stiffness: 500, damping: 1}");
  bb.trajectory = plugin("{type: constant_velocity_tip, velocity: [0, 0, -0.02], duration_s: 0.02}");
  bb.exits = {exit_to("trajectory_done", to_phase("C"))};
  auto& c = b.action("C", both, "{type: object_impedance}");
  c.trajectory = plugin("{type: object_constant_velocity, velocity: [0, 0, 0.05], duration_s: 0.02}");
  c.exits = {exit_to("trajectory_done", to_phase("D"))};
  auto& d = b.action("D", both, "{type: object_impedance, stiffness: 100, squeeze_n: 2}");
  d.trajectory = plugin("{type: object_min_jerk, duration_s: 0.02, offset: [0, 0, 0.01]}");
  d.exits = {exit_to("trajectory_done", to_phase("E"))};
  auto& e = b.action("E", both, "{type: cartesian_impedance}");
  e.trajectory = plugin("{type: hold}");
  e.outcome = "success";
  TaskRun run(b.spec());
  const std::vector<Shift> shifts = run_shifts(run, 200);
  ASSERT_EQ(shifts.size(), 4u);
  // tips -> tips and object -> object: exactly the same setpoint
  EXPECT_EQ(shifts[0].from + ">" + shifts[0].to, "A>B");
  EXPECT_EQ(shifts[0].first, shifts[0].last);
  EXPECT_EQ(shifts[2].from + ">" + shifts[2].to, "C>D");
  EXPECT_EQ(shifts[2].first, shifts[2].last);
  // tips -> object: the object frame of the last tip setpoints (their centroid, their line)
  const Eigen::Vector3d pl = shifts[1].last.segment<3>(0), pr = shifts[1].last.segment<3>(3);
  EXPECT_EQ(Eigen::Vector3d(shifts[1].first.head<3>()), Eigen::Vector3d((pl + pr) / 2.0));
  EXPECT_LT((Eigen::Vector3d(shifts[1].first.tail<3>()) - (pr - pl).normalized()).norm(), 1e-15);
  // object -> tips: each tip where the object setpoint puts it
  const DataManager& dm = run.exec.data();
  const Eigen::Vector3d c0 = (dm.tip_position_B(0) + dm.tip_position_B(1)) / 2.0;
  const Eigen::Vector3d shift = shifts[3].last.head<3>() - c0;
  EXPECT_LT((Eigen::Vector3d(shifts[3].first.segment<3>(0)) - (dm.tip_position_B(0) + shift)).norm(), 1e-15);
  EXPECT_LT((Eigen::Vector3d(shifts[3].first.segment<3>(3)) - (dm.tip_position_B(1) + shift)).norm(), 1e-15);
}

TEST(Continuity, JointToCartesianContinuesAtTheTipOfTheJointSetpoint) {
  TaskBuilder b;
  b.manager("Top", {chain("main", "A", {"A", "B"})});
  auto& a = b.action("A", {"left", "right"}, "{type: joint_impedance, kp: 2.0, kd: 0.05}");
  a.trajectory = plugin("{type: min_jerk, duration_s: 0.02, target: {left_j1: 0.2, left_j2: 0.3, right_j1: 0.1}}");
  a.exits = {exit_to("trajectory_done", to_phase("B"))};
  auto& bb = b.action("B", {"left", "right"}, "{type: cartesian_impedance}");
  bb.trajectory = plugin("{type: hold}");
  bb.outcome = "success";
  TaskRun run(b.spec());
  const std::vector<Shift> shifts = run_shifts(run, 100);
  ASSERT_EQ(shifts.size(), 1u);
  const Eigen::VectorXd q = shifts[0].last;  // joint setpoint (left_j1, left_j2, right_j1, right_j2)
  std::vector<Eigen::Isometry3d> X(two_finger_hand().links().size());
  two_finger_hand().forward_kinematics(q, X);
  for (int f = 0; f < 2; ++f) {
    const Finger& fg = two_finger_hand().fingers()[static_cast<std::size_t>(f)];
    EXPECT_EQ(Eigen::Vector3d(shifts[0].first.segment<3>(3 * f)), X[static_cast<std::size_t>(fg.tip_link)] * fg.p_tip_L);
  }
}

// --- normal force ---

// the left tip of the two-finger hand at q = 0 has its frame aligned with B
struct NormalRig : LawRig {
  explicit NormalRig(const std::string& params)
      : LawRig(two_finger_hand(), {"left"}, "{type: normal_force, gravity_compensation: false, " + params + "}") {}
  void set_force_B(const Eigen::Vector3d& f) {
    frame.tip_force.col(0) = f;  // tip frame == B at q = 0
    tick();
  }
  // tau of the left finger against J^T F
  void expect_force(const Eigen::Vector3d& F, const std::string& what) {
    const auto& J = dm.tip_jacobian_B(0);
    for (int d : hand.fingers()[0].dofs) EXPECT_NEAR(cmd.tau_ff[d], J.col(d).dot(F), 1e-12) << what << " joint " << d;
  }
};

TEST(NormalForce, PushesTheDesiredForceCorrectedByTheMeasuredOne) {
  NormalRig rig("normal: [2, 0, 0], force_n: 2, kf: 0.5, ki: 0, stiffness: 100, damping: 0, normal_damping: 0");
  rig.set_force_B({-1.5, 0.0, 0.0});  // the object pushes back with 1.5 N
  rig.hold_here();
  rig.sp.x.segment<3>(0) += Eigen::Vector3d(0.005, 0.0, 0.01);  // the normal part of the gap is ignored
  rig.compute();
  rig.expect_force({2.0 + 0.5 * 0.5, 0.0, 1.0}, "P");
  EXPECT_EQ(rig.dm.command_context().desired_force_n[0], 2.0);
  EXPECT_EQ(rig.dm.command_context().force_normal_B.col(0), Eigen::Vector3d(1, 0, 0));
  EXPECT_DOUBLE_EQ(rig.law->effort(rig.dm, rig.sp), std::sqrt(2.0 * 2.0 + 1.0));
}

TEST(NormalForce, IntegralIsClampedByItsLimit) {
  NormalRig rig("normal: [1, 0, 0], force_n: 2, kf: 0.5, ki: 10, integral_limit_n: 0.4, damping: 0, normal_damping: 0");
  rig.set_force_B({-1.5, 0.0, 0.0});
  rig.hold_here();
  Eigen::VectorXd x = rig.sp.x;
  rig.law->continue_from(rig.dm, rig.cmd, x);  // entry: the integral starts at zero
  rig.compute();
  rig.expect_force({2.25, 0.0, 0.0}, "first tick");
  // 0.5 N of error integrates at 10 x 0.5 N/s = 5 N/s: the limit is reached after 80 ms
  for (int i = 0; i < 200; ++i) rig.compute();
  rig.expect_force({2.25 + 0.4, 0.0, 0.0}, "clamped");
}

TEST(NormalForce, SaturationFreezesTheIntegral) {
  NormalRig rig("normal: [1, 0, 0], force_n: 2, kf: 0.5, ki: 10, integral_limit_n: 5, max_force_n: 2.1, damping: 0, "
                "normal_damping: 0");
  rig.set_force_B({-1.5, 0.0, 0.0});
  rig.hold_here();
  for (int i = 0; i < 100; ++i) rig.compute();
  rig.expect_force({2.1, 0.0, 0.0}, "saturated");
  // had the integral wound up (0.05 N s), the next force would be 2.0; frozen it is 1.5
  rig.set_force_B({-3.0, 0.0, 0.0});
  rig.compute();
  rig.expect_force({2.0 + 0.5 * -1.0, 0.0, 0.0}, "after saturation");
}

TEST(NormalForce, AutoNormalLatchesTheFirstClearContactForce) {
  NormalRig rig("force_n: 1, kf: 0, ki: 0, damping: 0, normal_damping: 0, stiffness: 0");
  rig.hold_here();
  Eigen::VectorXd x = rig.sp.x;
  rig.law->continue_from(rig.dm, rig.cmd, x);
  rig.compute();  // no contact, no motion before: no normal yet, no push
  rig.expect_force({0.0, 0.0, 0.0}, "free");
  rig.set_force_B({-0.6, 0.0, -0.8});  // pushes along (0.6, 0, 0.8)
  rig.compute();
  rig.expect_force({0.6, 0.0, 0.8}, "latched");
  rig.set_force_B({0.0, 0.0, -2.0});  // the force turns; the normal stays
  rig.compute();
  EXPECT_LT((rig.dm.command_context().force_normal_B.col(0) - Eigen::Vector3d(0.6, 0.0, 0.8)).norm(), 1e-15);
}

TEST(NormalForce, TowardAnotherFinger) {
  NormalRig rig("toward: right, force_n: 1, kf: 0, ki: 0, damping: 0, normal_damping: 0");
  rig.hold_here();
  rig.compute();
  // at q = 0 the right tip lies along +x from the left one
  rig.expect_force({1.0, 0.0, 0.0}, "toward");
}

// a joint law over both fingers of one motor commands that joint once
TEST(JointImpedance, FingersSharingADofCommandItOnce) {
  LawRig rig(mimic_gripper(), {"left", "right"}, "{type: joint_impedance, kp: 3}");
  EXPECT_EQ(rig.ctx.dofs, (std::vector<int>{0}));
  EXPECT_EQ(rig.law->motion_size(), 1);
  rig.hold_here();
  rig.sp.x[0] += 0.01;
  rig.compute();
  EXPECT_EQ(rig.cmd.kp[0], 3.0);
  EXPECT_EQ(rig.cmd.q_des[0], rig.frame.q[0] + 0.01);
}

// a gripper's two fingers squeezing toward each other: each pushes its 3 N, and the one
// motor's torque is the sum of both (half of it, were the second finger to overwrite the first)
TEST(NormalForce, FingersSharingADofSumTheirTorquesOnIt) {
  LawRig rig(mimic_gripper(), {"left", "right"},
             "{type: normal_force, normal: {left: [0, -1, 0], right: [0, 1, 0]}, force_n: 3, kf: 0, ki: 0, "
             "stiffness: 0, damping: 0, normal_damping: 0, gravity_compensation: false}");
  rig.frame.q[0] = 0.01;
  rig.tick();
  rig.hold_here();
  for (int i = 0; i < 2; ++i) rig.sp.f[i] = 3.0;
  rig.compute();
  double tau = 0.0;
  for (int f : {0, 1}) tau += rig.dm.tip_jacobian_B(f).col(0).dot(Eigen::Vector3d(0, f == 0 ? -3.0 : 3.0, 0));
  ASSERT_GT(std::abs(tau), 1.0);
  EXPECT_NEAR(rig.cmd.tau_ff[0], tau, 1e-12);
}

// --- cooperative object impedance ---

// f_i from the three-finger hand's torques (square, invertible Jacobians at the bent pose)
Eigen::Vector3d tip_force_from(const LawRig& rig, int f) {
  const auto& J = rig.dm.tip_jacobian_B(f);
  const auto& dofs = rig.hand.fingers()[static_cast<std::size_t>(f)].dofs;
  Eigen::Matrix3d Jf;
  Eigen::Vector3d tau;
  for (int k = 0; k < 3; ++k) {
    Jf.col(k) = J.col(dofs[static_cast<std::size_t>(k)]);
    tau[k] = rig.cmd.tau_ff[dofs[static_cast<std::size_t>(k)]];
  }
  return Jf.transpose().inverse() * tau;
}

TEST(ObjectImpedance, DistributesTheObjectWrenchAndSqueezesWithZeroNetWrench) {
  LawRig rig(three_finger_hand(), {"f1", "f2", "f3"},
             "{type: object_impedance, contact_radius_m: 0, damping_compensation: false, stiffness: 300, damping: 0, rot_stiffness: 0.3, rot_damping: 0, "
             "squeeze_n: 1, squeeze_gain: 0.5, gravity_compensation: false}");
  rig.frame.q = bent3(0.0);  // symmetric: the contacts form an equilateral triangle
  rig.tick();
  rig.hold_here();
  rig.sp.x.head<3>() += Eigen::Vector3d(0.01, 0.0, -0.02);
  rig.compute();
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int f = 0; f < 3; ++f) c += rig.dm.tip_position_B(f) / 3.0;
  const Eigen::Vector3d F(3.0, 0.0, -6.0);
  Eigen::Vector3d sum_f = Eigen::Vector3d::Zero(), sum_m = Eigen::Vector3d::Zero();
  for (int f = 0; f < 3; ++f) {
    const Eigen::Vector3d fi = tip_force_from(rig, f);
    const Eigen::Vector3d r = rig.dm.tip_position_B(f) - c;
    // an equal share of F plus the squeeze toward the centroid: 1 + 0.5 (1 - 0) = 1.5 N
    // (to 1e-8: the URDF places the fingers at 120 degrees to ten digits)
    EXPECT_LT((fi - (F / 3.0 - 1.5 * r.normalized())).norm(), 1e-8) << "finger " << f;
    sum_f += fi;
    sum_m += r.cross(fi);
  }
  EXPECT_LT((sum_f - F).norm(), 1e-9);
  EXPECT_LT(sum_m.norm(), 1e-10);
}

TEST(ObjectImpedance, InternalForcesAloneSumToZero) {
  LawRig rig(three_finger_hand(), {"f1", "f2", "f3"},
             "{type: object_impedance, contact_radius_m: 0, damping_compensation: false, squeeze_n: 2, squeeze_gain: 0, gravity_compensation: false}");
  Eigen::VectorXd q = bent3(0.0);
  q[0] = 0.15;  // not symmetric any more
  q[4] = 0.2;
  rig.frame.q = q;
  rig.tick();
  rig.hold_here();  // no object error: only internal forces
  rig.compute();
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int f = 0; f < 3; ++f) c += rig.dm.tip_position_B(f) / 3.0;
  Eigen::Vector3d sum_f = Eigen::Vector3d::Zero(), sum_m = Eigen::Vector3d::Zero();
  double squeeze = 0.0;
  for (int f = 0; f < 3; ++f) {
    const Eigen::Vector3d fi = tip_force_from(rig, f);
    sum_f += fi;
    sum_m += (rig.dm.tip_position_B(f) - c).cross(fi);
    squeeze += fi.dot((c - rig.dm.tip_position_B(f)).normalized());
  }
  EXPECT_LT(sum_f.norm(), 1e-10);
  EXPECT_LT(sum_m.norm(), 1e-11);
  EXPECT_GT(squeeze, 3.0);  // the fingers do press inward
}

TEST(ObjectImpedance, TwoFingersCompensateTheObjectWeightAndSqueezeAlongTheirLine) {
  LawRig rig(two_finger_hand(), {"left", "right"},
             "{type: object_impedance, contact_radius_m: 0, damping_compensation: false, damping: 0, mass: 0.1, squeeze_n: 1, squeeze_gain: 0.5, "
             "gravity_compensation: false}");
  rig.hold_here();
  // the tips already press 1.2 N each toward each other: the squeeze drops to 0.9 N
  rig.frame.tip_force.col(0) = Eigen::Vector3d(-1.2, 0, 0);
  rig.frame.tip_force.col(1) = Eigen::Vector3d(1.2, 0, 0);
  rig.tick();
  rig.compute();
  const double lift = 0.1 * 9.81 / 2.0;
  const Eigen::Vector3d expect[2] = {{0.9, 0.0, lift}, {-0.9, 0.0, lift}};
  for (int f = 0; f < 2; ++f) {
    const auto& J = rig.dm.tip_jacobian_B(f);
    for (int d : rig.hand.fingers()[static_cast<std::size_t>(f)].dofs)
      EXPECT_NEAR(rig.cmd.tau_ff[d], J.col(d).dot(expect[f]), 1e-12) << f << "/" << d;
  }
  // it says so to the context features
  const CommandContext& cc = rig.dm.command_context();
  EXPECT_NEAR(cc.desired_force_n[0], 0.9, 1e-12);
  EXPECT_EQ(cc.object_setpoint_size, 6);
  EXPECT_EQ(cc.object_fingers, 3u);
  EXPECT_EQ(cc.object_tick, rig.dm.tick_count());
}

// both tips press `n` toward each other; one tick of the law: the squeeze it commands
double squeeze_for_press(LawRig& rig, double n) {
  rig.frame.tip_force.col(0) = Eigen::Vector3d(-n, 0, 0);
  rig.frame.tip_force.col(1) = Eigen::Vector3d(n, 0, 0);
  rig.tick();
  rig.compute();
  return rig.dm.command_context().desired_force_n[0];
}

TEST(ObjectImpedance, SqueezeLoopClosesOnALowPassedForceThatRestartsOnEntry) {
  const std::string law =
      "{type: object_impedance, contact_radius_m: 0, damping_compensation: false, damping: 0, squeeze_n: 1, "
      "squeeze_gain: 0.5, gravity_compensation: false, squeeze_filter_hz: ";
  LawRig rig(two_finger_hand(), {"left", "right"}, law + "10}");
  rig.hold_here();
  // the first tick: the filter starts from the measured 1.2 N, s = 1 + 0.5 (1 - 1.2)
  EXPECT_NEAR(squeeze_for_press(rig, 1.2), 0.9, 1e-9);
  // a step to 2 N moves the filtered force by alpha of the step, not all of it (0.5)
  const double alpha = 1.0 - std::exp(-2.0 * M_PI * 10.0 * 1e-3);
  double lp = 1.2 + alpha * (2.0 - 1.2);
  EXPECT_NEAR(squeeze_for_press(rig, 2.0), 1.0 + 0.5 * (1.0 - lp), 1e-9);
  double s = 0.0;
  for (int i = 0; i < 9; ++i) {
    lp += alpha * (2.0 - lp);
    s = squeeze_for_press(rig, 2.0);
  }
  EXPECT_NEAR(s, 1.0 + 0.5 * (1.0 - lp), 1e-9);
  // one time constant (16 ms) after the step about 63 % of it has come through
  for (int i = 0; i < 6; ++i) s = squeeze_for_press(rig, 2.0);
  EXPECT_NEAR(s, 0.9 - 0.63 * 0.4, 0.03);
  // a tick without the law (its phase left, then entered again) restarts the filter
  rig.tick();
  EXPECT_NEAR(squeeze_for_press(rig, 0.4), 1.0 + 0.5 * (1.0 - 0.4), 1e-9);

  // squeeze_filter_hz: 0 closes on the raw force: the same step comes through at once
  LawRig raw(two_finger_hand(), {"left", "right"}, law + "0}");
  raw.hold_here();
  EXPECT_NEAR(squeeze_for_press(raw, 1.2), 0.9, 1e-9);
  EXPECT_NEAR(squeeze_for_press(raw, 2.0), 0.5, 1e-9);
}

TEST(ObjectImpedance, OrientationErrorBecomesAMomentAboutTheObject) {
  LawRig rig(three_finger_hand(), {"f1", "f2", "f3"},
             "{type: object_impedance, contact_radius_m: 0, damping_compensation: false, damping: 0, rot_stiffness: 0.3, rot_damping: 0, squeeze_n: 0, "
             "gravity_compensation: false}");
  rig.frame.q = bent3(0.0);
  rig.tick();
  rig.hold_here();
  // the object's setpoint turned 0.1 rad about B's z axis
  const Eigen::Matrix3d R = ObjectFrameEstimator::rotation_matrix(rig.sp.x.tail<3>());
  rig.sp.x.tail<3>() = ObjectFrameEstimator::rotation_vector(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()) * R);
  rig.compute();
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int f = 0; f < 3; ++f) c += rig.dm.tip_position_B(f) / 3.0;
  Eigen::Vector3d sum_f = Eigen::Vector3d::Zero(), sum_m = Eigen::Vector3d::Zero();
  for (int f = 0; f < 3; ++f) {
    const Eigen::Vector3d fi = tip_force_from(rig, f);
    sum_f += fi;
    sum_m += (rig.dm.tip_position_B(f) - c).cross(fi);
  }
  EXPECT_LT(sum_f.norm(), 1e-10);
  EXPECT_LT((sum_m - Eigen::Vector3d(0, 0, 0.3 * 0.1)).norm(), 1e-10);
}

// a gripper's two pads on one motor: their squeezes sum on it (before, the second finger's
// torque overwrote the first's and the motor pushed with one pad's share)
TEST(ObjectImpedance, FingersSharingADofSumTheirTorquesOnIt) {
  LawRig rig(mimic_gripper(), {"left", "right"},
             "{type: object_impedance, contact_radius_m: 0, damping_compensation: false, orientation: false, "
             "squeeze_n: 2, squeeze_gain: 0, gravity_compensation: false}");
  rig.frame.q[0] = 0.01;
  rig.tick();
  rig.hold_here();  // the object at its setpoint: only the squeeze
  rig.compute();
  const Eigen::Vector3d p0 = rig.dm.tip_position_B(0), p1 = rig.dm.tip_position_B(1), c = (p0 + p1) / 2.0;
  const double tau = rig.dm.tip_jacobian_B(0).col(0).dot(2.0 * (c - p0).normalized()) +
                     rig.dm.tip_jacobian_B(1).col(0).dot(2.0 * (c - p1).normalized());
  ASSERT_GT(std::abs(tau), 1.0);
  EXPECT_NEAR(rig.cmd.tau_ff[0], tau, 1e-12);
  EXPECT_EQ(rig.cmd.kp[0], 0.0);
}

TEST(ObjectImpedance, FourFingersShareALiftEqually) {
  LawRig rig(four_finger_hand(), {"middle", "index", "thumb", "ring"},
             "{type: object_impedance, contact_radius_m: 0, damping_compensation: false, damping: 0, mass: 0.2, squeeze_n: 0, gravity_compensation: false}");
  Eigen::VectorXd q(12);
  for (int i = 0; i < 4; ++i) q.segment<3>(3 * i) << 0.0, 0.05, 0.2;
  rig.frame.q = q;
  rig.tick();
  rig.hold_here();
  rig.compute();
  for (int f = 0; f < 4; ++f) {
    const auto& J = rig.dm.tip_jacobian_B(f);
    const Eigen::Vector3d share(0.0, 0.0, 0.2 * 9.81 / 4.0);
    for (int d : rig.hand.fingers()[static_cast<std::size_t>(f)].dofs)
      EXPECT_NEAR(rig.cmd.tau_ff[d], J.col(d).dot(share), 1e-12) << f;
  }
}

// Three of the four fingers hold the object while the fourth regrasps under its own law
// (scenes/regrasp/three_hold_one_regrasps.yaml): the grasp is the three contacts', so each
// carries a third of the weight, the squeeze has zero net wrench over the three, and the
// fourth finger's joints are left to the law of the parallel chain.
TEST(ObjectImpedance, ThreeOfFourFingersShareTheLoadAndLeaveTheFourthAlone) {
  LawRig rig(four_finger_hand(), {"middle", "thumb", "ring"},
             "{type: object_impedance, contact_radius_m: 0, damping_compensation: false, damping: 0, mass: 0.2, "
             "squeeze_n: 2, squeeze_gain: 0, gravity_compensation: false}");
  Eigen::VectorXd q(12);
  for (int i = 0; i < 4; ++i) q.segment<3>(3 * i) << 0.0, 0.05, 0.2;
  rig.frame.q = q;
  rig.tick();
  rig.hold_here();
  const int index = rig.finger("index");
  for (int d : rig.hand.fingers()[static_cast<std::size_t>(index)].dofs) {
    rig.cmd.tau_ff[d] = 0.125;
    rig.cmd.kp[d] = 7.0;
  }
  rig.compute();
  const Eigen::Vector3d weight(0.0, 0.0, 0.2 * 9.81);
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const char* name : {"middle", "thumb", "ring"}) c += rig.dm.tip_position_B(rig.finger(name)) / 3.0;
  Eigen::Vector3d sum_f = Eigen::Vector3d::Zero(), sum_m = Eigen::Vector3d::Zero();
  for (const char* name : {"middle", "thumb", "ring"}) {
    const int f = rig.finger(name);
    const Eigen::Vector3d fi = tip_force_from(rig, f);
    // a third of the weight each, up (the tips apply it); the squeeze is horizontal
    EXPECT_NEAR(fi.z(), weight.z() / 3.0, 1e-9) << name;
    sum_f += fi;
    sum_m += (rig.dm.tip_position_B(f) - c).cross(fi);
    // pressing into the object: toward the centroid's side
    EXPECT_GT(fi.dot((c - rig.dm.tip_position_B(f)).normalized()), 1.0) << name;
  }
  EXPECT_LT((sum_f - weight).norm(), 1e-9);
  EXPECT_LT(sum_m.norm(), 1e-10);
  for (int d : rig.hand.fingers()[static_cast<std::size_t>(index)].dofs) {
    EXPECT_EQ(rig.cmd.tau_ff[d], 0.125) << d;
    EXPECT_EQ(rig.cmd.kp[d], 7.0) << d;
  }
}

// Three fingers facing a thumb: toward the centroid the outer fingers squeeze mostly along
// the face they press; with squeeze_axis every contact squeezes along the axis (the faces'
// normal), and the squeeze is still internal (zero net wrench).
TEST(ObjectImpedance, SqueezeAxisPressesEveryContactAlongTheAxis) {
  Eigen::VectorXd q(12);
  for (int i = 0; i < 4; ++i) q.segment<3>(3 * i) << 0.0, 0.05, 0.2;
  q[3] = -0.5;  // index and ring swing toward the middle finger: three tips on +x, the thumb on -x
  q[9] = 0.5;
  auto forces = [&](const std::string& extra, Eigen::Vector3d* axis) {
    LawRig rig(four_finger_hand(), {"middle", "index", "thumb", "ring"},
               "{type: object_impedance, contact_radius_m: 0, damping_compensation: false, damping: 0, squeeze_n: 2, "
               "squeeze_gain: 0, gravity_compensation: false" + extra + "}");
    rig.frame.q = q;
    rig.tick();
    rig.hold_here();
    rig.compute();
    std::vector<Eigen::Vector3d> f, p;
    for (int k = 0; k < 4; ++k) {
      f.push_back(tip_force_from(rig, k));
      p.push_back(rig.dm.tip_position_B(k));
    }
    if (axis) {
      const Eigen::Vector3d others = (p[0] + p[1] + p[3]) / 3.0;
      *axis = (others - p[2]).normalized();
    }
    return std::make_pair(f, p);
  };
  Eigen::Vector3d u;
  const auto [f_c, p] = forces("", &u);
  std::ostringstream ax;
  ax.precision(17);
  ax << ", squeeze_axis: [" << u.x() << ", " << u.y() << ", " << u.z() << "]";
  const auto [f_a, p2] = forces(ax.str(), nullptr);
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& x : p) c += x / 4.0;
  Eigen::Vector3d sum_f = Eigen::Vector3d::Zero(), sum_m = Eigen::Vector3d::Zero();
  for (int k = 0; k < 4; ++k) {
    sum_f += f_a[k];
    sum_m += (p[k] - c).cross(f_a[k]);
    const double along_c = std::abs(f_c[k].dot(u)) / f_c[k].norm(), along_a = std::abs(f_a[k].dot(u)) / f_a[k].norm();
    // toward the centroid's side of the axis, along it (to rounding); toward the centroid,
    // the middle, index and ring fingers press at 70 and 60 degrees to it
    EXPECT_GT(f_a[k].dot(u) * (c - p[k]).dot(u), 0.0) << k;
    EXPECT_GT(along_a, 1.0 - 1e-12) << k;
    if (k != 2) {
      EXPECT_LT(along_c, 0.6) << k;
    }
  }
  EXPECT_LT(sum_f.norm(), 1e-10);
  EXPECT_LT(sum_m.norm(), 1e-11);
  // 2 N on each contact less its share of the net push: the three fingers 1 N, the thumb 3 N
  for (int k : {0, 1, 3}) EXPECT_NEAR(f_a[k].norm(), 1.0, 1e-9) << k;
  EXPECT_NEAR(f_a[2].norm(), 3.0, 1e-9);
}

TEST(ObjectImpedance, SqueezeAxisMustBeADirection) {
  LawRig rig(four_finger_hand(), {"middle", "index", "thumb", "ring"}, "{type: object_impedance}");
  for (const char* yaml : {"{type: object_impedance, squeeze_axis: [0, 0, 0]}", "{type: object_impedance, squeeze_axis: [0, 1]}"}) {
    Diagnostics d;
    EXPECT_FALSE(Registry::builtin().make_law(plugin(yaml, "task.phases.P.law"), rig.ctx, d)) << yaml;
    bool found = false;
    for (const Diagnostic& x : d.items()) found |= x.path == "task.phases.P.law.squeeze_axis";
    EXPECT_TRUE(found) << yaml << "\n" << d.str();
  }
}

}  // namespace
}  // namespace dexphase::testing

// The scenes of scenes/real_hands on the public hand models beside the project
// (DEXPHASE_SHARED_DIR/hands; skipped, saying why, when that folder is absent): each
// loads with no errors and the warnings its README names, and its task does in the Bullet
// world what the scene says. The scene files name the hands by a path relative to the
// source tree; the tests point `hand.urdf` (and the grippers' `hand.package_path`) at
// DEXPHASE_SHARED_DIR instead, so that a shared folder elsewhere works too.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "dexphase/sim/simulation.hpp"
#include "support/shared_hands.hpp"

namespace dexphase::sim {
namespace {

using control::Override;

control::LoadedScene load_real_hand_scene(const std::string& scene, const std::string& urdf,
                                          std::vector<Override> overrides = {}) {
  control::LoadOptions options;
  options.overrides = {{"hand.urdf", test::shared_hand(urdf)}};
  for (Override& o : overrides) options.overrides.push_back(std::move(o));
  return control::load_scene_file(std::string(DEXPHASE_SCENES_DIR) + "/real_hands/" + scene, options);
}

std::vector<std::string> messages(const control::Diagnostics& d, control::Severity s) {
  std::vector<std::string> out;
  for (const control::Diagnostic& x : d.items())
    if (x.severity == s) out.push_back(x.path + ": " + x.message);
  return out;
}

// What one run did: the phases committed to, and per phase of interest how long every
// finger touched the object.
struct RunResult {
  std::string outcome;
  std::vector<std::string> entered;
  double max_lift_m = 0.0, final_object_z = 0.0, final_tip_force_n = 0.0;
  double hold_s = 0.0;           // time spent in `Hold`
  double hold_all_touching_s = 0.0;  // of it, with every finger pressing on the object
  int hold_min_fingers_on_object = 1 << 20;  // the fewest fingers on the object during Hold
  // the smallest and largest normal force a fingertip pressed with during Hold, over the
  // fingers, once Hold has lasted 0.5 s (the squeeze has settled)
  double hold_min_tip_force_n = 1e9, hold_max_tip_force_n = 0.0;
  // over the same time, the largest | |tau_0| - the sum of the tips' normal forces |: for
  // a gripper whose one motor slides both pads along their normals (J = +-1), the motor's
  // force is the sum of the pads' (N)
  double hold_max_motor_vs_pads_n = 0.0;
};

RunResult run_scene(const control::LoadedScene& scene) {
  RunResult r;
  Simulation sim(scene);
  const double z0 = scene.spec.objects[0].pose.position.z();
  const double dt = 1.0 / scene.spec.task.control_rate_hz;
  const control::Phase* hold = sim.executive().task().find_phase("Hold");
  const std::vector<control::Finger>& fingers = scene.hand->fingers();
  sim.on_tick([&](const Simulation& s) {
    const GroundTruth& gt = s.ground_truth();
    r.max_lift_m = std::max(r.max_lift_m, gt.objects[0].X_WO.translation().z() - z0);
    bool in_hold = false;
    for (const control::Phase* p : s.executive().active_phases()) in_hold = in_hold || p == hold;
    if (!in_hold) return;
    r.hold_s += dt;
    if (r.hold_s > 0.5) {
      double pads = 0.0;
      for (const TipContact& t : gt.tips) {
        r.hold_min_tip_force_n = std::min(r.hold_min_tip_force_n, t.normal_force_n);
        r.hold_max_tip_force_n = std::max(r.hold_max_tip_force_n, t.normal_force_n);
        pads += t.normal_force_n;
      }
      r.hold_max_motor_vs_pads_n = std::max(r.hold_max_motor_vs_pads_n, std::abs(std::abs(gt.tau[0]) - pads));
    }
    // every finger presses on the object with one of its links (its tip, or the link its
    // tip is fixed to); a tip may rub its neighbour too
    std::vector<char> on_object(fingers.size(), 0);
    for (const ContactPoint& c : gt.contacts) {
      const BodyRef* link = c.a.kind == BodyRef::Kind::kHandLink ? &c.a : c.b.kind == BodyRef::Kind::kHandLink ? &c.b : nullptr;
      const BodyRef& other = link == &c.a ? c.b : c.a;
      if (link == nullptr || other.kind != BodyRef::Kind::kObject || !(c.normal_force_n > 0.0)) continue;
      for (std::size_t f = 0; f < fingers.size(); ++f)
        if (std::find(fingers[f].links.begin(), fingers[f].links.end(), link->index) != fingers[f].links.end())
          on_object[f] = 1;
    }
    const int n = static_cast<int>(std::count(on_object.begin(), on_object.end(), 1));
    r.hold_min_fingers_on_object = std::min(r.hold_min_fingers_on_object, n);
    if (n == static_cast<int>(fingers.size())) r.hold_all_touching_s += dt;
  });
  sim.run();
  r.outcome = sim.task_outcome();
  const control::Task& task = sim.executive().task();
  for (const control::Record& rec : sim.executive().recorder().records())
    if (rec.kind == control::RecordKind::kCommit && rec.phase_to >= 0)
      r.entered.push_back(task.phases()[static_cast<std::size_t>(rec.phase_to)]->name());
  r.final_object_z = sim.ground_truth().objects[0].X_WO.translation().z();
  for (const TipContact& t : sim.ground_truth().tips) r.final_tip_force_n = std::max(r.final_tip_force_n, t.normal_force_n);
  return r;
}

constexpr const char* kAllegroScene = "allegro_acquire_lift_replace.yaml";
constexpr const char* kAllegroUrdf = "allegro_simlab/allegro_hand_description_right.urdf";

TEST(RealHands, AllegroLoadsWithTheDefaultsItNeedsAndNoErrors) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const control::LoadedScene s = load_real_hand_scene(kAllegroScene, kAllegroUrdf);
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  ASSERT_TRUE(s.hand.has_value());
  EXPECT_EQ(s.hand->dof(), 16);
  ASSERT_EQ(s.hand->fingers().size(), 4u);
  for (const char* f : {"index", "middle", "ring", "thumb"}) EXPECT_GE(s.hand->finger_index(f), 0) << f;
  // what was assumed where SimLab's URDF is silent: masses and torque limits; the thumb's
  // start is given by the scene, so nothing is clamped
  const std::vector<std::string> w = messages(s.diagnostics, control::Severity::kWarning);
  ASSERT_EQ(w.size(), 2u) << s.diagnostics.str();
  EXPECT_NE(w[0].find("have no <inertial>"), std::string::npos) << w[0];
  EXPECT_NE(w[1].find("16 joints have an effort limit of 0"), std::string::npos) << w[1];
  // every moving link (all but the fixed root) got a positive mass from its collision geometry
  for (const control::Link& l : s.hand->links()) {
    if (l.parent_joint < 0) continue;
    EXPECT_GT(l.inertial.mass_kg, 0.0) << l.name;
  }
}

// The paper's task on a four-finger real hand: one parallel chain per finger acquires the
// box, the four fingers lift it (25 mm) and hold it for 1 s, put it back and let go.
TEST(RealHands, AllegroAcquireLiftReplaceRetract) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const control::LoadedScene s = load_real_hand_scene(kAllegroScene, kAllegroUrdf);
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  const RunResult r = run_scene(s);
  std::string seq;
  for (const std::string& p : r.entered) seq += p + " ";
  std::printf("allegro: %s; lift %.4f m; hold %.3f s, all four touching %.3f s; final z %.4f, tip force %.3f N\n",
              r.outcome.c_str(), r.max_lift_m, r.hold_s, r.hold_all_touching_s, r.final_object_z, r.final_tip_force_n);
  EXPECT_EQ(r.outcome, "success") << seq;
  // the top chain in order, each finger's chain through Extend and Press
  std::vector<std::string> top;
  for (const std::string& p : r.entered)
    if (p == "Lift" || p == "Hold" || p == "Replace" || p == "Retract" || p == "Relax") top.push_back(p);
  EXPECT_EQ(top, (std::vector<std::string>{"Lift", "Hold", "Replace", "Retract"})) << seq;
  for (const char* p : {"PressI", "PressM", "PressR", "PressT"})
    EXPECT_EQ(std::count(r.entered.begin(), r.entered.end(), p), 1) << p << " in " << seq;
  EXPECT_GE(r.max_lift_m, 0.02);
  EXPECT_LT(r.max_lift_m, 0.03);
  EXPECT_GE(r.hold_s, 1.0 - 1e-9);
  // every finger on the box throughout Hold: the scene squeezes along the box's face
  // normal (squeeze_axis); toward the contacts' centroid, the index finger slid onto the
  // middle finger and three of four held it
  std::printf("allegro: fewest fingers on the box during Hold: %d of 4; all four for %.3f s\n",
              r.hold_min_fingers_on_object, r.hold_all_touching_s);
  EXPECT_EQ(r.hold_min_fingers_on_object, 4);
  EXPECT_GE(r.hold_all_touching_s, 1.0 - 1e-9);
  // back on the table (its centre at 30 mm), released
  EXPECT_NEAR(r.final_object_z, 0.03, 0.002);
  EXPECT_LT(r.final_tip_force_n, 0.05);
}

// --- the parallel grippers ---
//
// A gripper's two fingers are one motor: one chain closes both (a phase over `fingers:
// [left, right]`), and each finger's J^T f sums on the shared dof. Its base is fixed, as
// every hand's in dexphase, and its one dof only closes it: it cannot lift the box. So its
// scene closes, squeezes, holds and opens, and during Hold a pull of twice the box's
// weight upward (from 1.7 s to 2.6 s) makes the pads carry the weight, reversed.

std::string sequence(const RunResult& r) {
  std::string seq;
  for (const std::string& p : r.entered) seq += p + " ";
  return seq;
}

// what both gripper tests check of a run
void expect_grasp_hold_release(const RunResult& r, const char* name) {
  std::printf("%s: %s; rise %.5f m; hold %.3f s, both pads on the box %.3f s, pad force %.3f..%.3f N; final z %.4f, "
              "tip force %.3f N\n",
              name, r.outcome.c_str(), r.max_lift_m, r.hold_s, r.hold_all_touching_s, r.hold_min_tip_force_n,
              r.hold_max_tip_force_n, r.final_object_z, r.final_tip_force_n);
  EXPECT_EQ(r.outcome, "success") << sequence(r);
  // from Close, the entry (not a committed transition)
  EXPECT_EQ(r.entered, (std::vector<std::string>{"Squeeze", "Hold", "Open"})) << sequence(r);
  EXPECT_GE(r.hold_s, 1.5 - 1e-9);
  // both fingers on the box all through Hold, each pressing with the 4 N the squeeze asks
  // (2.8 N, measured, when the second finger's torque replaced the first's on the one
  // motor: the force loop's feedback made up part of the missing half)
  EXPECT_GE(r.hold_all_touching_s, 1.5 - 1e-9);
  EXPECT_EQ(r.hold_min_fingers_on_object, 2);
  EXPECT_GT(r.hold_min_tip_force_n, 3.6);
  EXPECT_LT(r.hold_max_tip_force_n, 4.4);
  // the pull of twice the weight does not move the box up (the pads hold it; its centre
  // starts at 30 mm); it is back on the table, released, at the end
  EXPECT_LT(r.max_lift_m, 0.001);
  EXPECT_NEAR(r.final_object_z, 0.03, 0.002);
  EXPECT_LT(r.final_tip_force_n, 0.05);
}

constexpr const char* kFrankaScene = "franka_grasp_hold_release.yaml";
constexpr const char* kFrankaUrdf = "franka_hand/hand.urdf";
constexpr const char* kRobotiqScene = "robotiq_2f85_grasp_hold_release.yaml";
constexpr const char* kRobotiqUrdf = "robotiq_2f_85/robotiq_arg85_description.URDF";

// the grippers' meshes are found on hand.package_path, which moves with the shared folder
std::vector<Override> package_path(const char* folder) {
  return {{"hand.package_path", "[" + test::shared_hand(folder) + "]"}};
}

TEST(RealHands, FrankaLoadsAsOneMotorForTwoFingersWithOneWarning) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const control::LoadedScene s = load_real_hand_scene(kFrankaScene, kFrankaUrdf, package_path("franka_hand"));
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  ASSERT_TRUE(s.hand.has_value());
  EXPECT_EQ(s.hand->dof(), 1);
  ASSERT_EQ(s.hand->fingers().size(), 2u);
  for (const control::Finger& f : s.hand->fingers()) EXPECT_EQ(f.dofs, (std::vector<int>{0})) << f.name;
  // the fingers carry no <inertial>: their masses come from the finger hulls
  const std::vector<std::string> w = messages(s.diagnostics, control::Severity::kWarning);
  ASSERT_EQ(w.size(), 1u) << s.diagnostics.str();
  EXPECT_NE(w[0].find("2 moving links have no <inertial>"), std::string::npos) << w[0];
  // the declared pads: 45 mm along each finger, facing each other across the box (B's y),
  // 0.1034 m below the hand's frame; at the start 40 mm from the middle each
  std::vector<Eigen::Isometry3d> X(s.hand->links().size());
  Eigen::VectorXd q(1);
  q << 0.04;
  s.hand->forward_kinematics(q, X);
  const control::Finger& left = s.hand->fingers()[static_cast<std::size_t>(s.hand->finger_index("left"))];
  const control::Finger& right = s.hand->fingers()[static_cast<std::size_t>(s.hand->finger_index("right"))];
  const Eigen::Vector3d pl = X[static_cast<std::size_t>(left.tip_link)] * left.p_tip_L;
  const Eigen::Vector3d pr = X[static_cast<std::size_t>(right.tip_link)] * right.p_tip_L;
  EXPECT_LT((pl - Eigen::Vector3d(0, 0.04, 0.1034)).norm(), 1e-12) << pl.transpose();
  EXPECT_LT((pr - Eigen::Vector3d(0, -0.04, 0.1034)).norm(), 1e-12) << pr.transpose();
}

TEST(RealHands, FrankaClosesSqueezesHoldsAndOpens) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const control::LoadedScene s = load_real_hand_scene(kFrankaScene, kFrankaUrdf, package_path("franka_hand"));
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  const RunResult r = run_scene(s);
  expect_grasp_hold_release(r, "franka");
  // the one motor pushes with both pads' force (8 N): the mimic coupling carries the
  // leader's force to the follower finger
  std::printf("franka: | |motor force| - pad forces | <= %.4f N during Hold\n", r.hold_max_motor_vs_pads_n);
  EXPECT_LT(r.hold_max_motor_vs_pads_n, 0.1);
}

// The measure above can fail: a pull of 10 N is more than the pads' friction (2 x 4 N x
// 0.8) and the weight hold, and the box rises out of the grasp.
TEST(RealHands, FrankaLetsAPullBeyondThePadsFrictionTakeTheBox) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  std::vector<Override> o = package_path("franka_hand");
  o.push_back({"disturbances.weight_reversed.force", "[0, 0, 10]"});
  const control::LoadedScene s = load_real_hand_scene(kFrankaScene, kFrankaUrdf, o);
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  const RunResult r = run_scene(s);
  std::printf("franka, 10 N pull: %s; rise %.4f m\n", r.outcome.c_str(), r.max_lift_m);
  EXPECT_GT(r.max_lift_m, 0.005) << sequence(r);
}

TEST(RealHands, RobotiqLoadsAsOneMotorForTwoPadsWithNoWarnings) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const control::LoadedScene s = load_real_hand_scene(kRobotiqScene, kRobotiqUrdf, package_path("robotiq_2f_85"));
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  ASSERT_TRUE(s.hand.has_value());
  EXPECT_EQ(s.hand->dof(), 1);
  ASSERT_EQ(s.hand->fingers().size(), 2u);
  for (const control::Finger& f : s.hand->fingers()) EXPECT_EQ(f.dofs, (std::vector<int>{0})) << f.name;
  EXPECT_TRUE(messages(s.diagnostics, control::Severity::kWarning).empty()) << s.diagnostics.str();
  for (const char* j : {"left_inner_finger_joint", "right_inner_knuckle_joint", "right_outer_knuckle_joint"}) {
    const control::Joint& jt = s.hand->joints()[static_cast<std::size_t>(s.hand->joint_index(j))];
    EXPECT_EQ(jt.lower, -0.8757) << j;
    EXPECT_EQ(jt.upper, 0.0) << j;
  }
  // a fixed joint has no range to replace
  const control::LoadedScene fixed = load_real_hand_scene(
      kRobotiqScene, kRobotiqUrdf, {package_path("robotiq_2f_85")[0], {"hand.joint_limits", "{left_outer_finger_joint: [0, 1]}"}});
  const std::vector<std::string> e = messages(fixed.diagnostics, control::Severity::kError);
  EXPECT_EQ(e, (std::vector<std::string>{"hand.joint_limits.left_outer_finger_joint: joint `left_outer_finger_joint` "
                                         "is fixed and has no range"}));
  // the pads stay parallel to the base (the four-bar linkage) and face each other across
  // B's x: at q = 0 they are 78.5 mm apart, 0.14 m below the base frame. The URDF's two
  // sides differ by half a millimetre (the inner knuckle-to-finger offsets), so the right
  // pad reaches a centred box first.
  std::vector<Eigen::Isometry3d> X(s.hand->links().size());
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(1);
  s.hand->forward_kinematics(q, X);
  const struct { const char* name; Eigen::Vector3d p_B, n_B; } pads[] = {
      {"left", {0.0127 + 0.034585310861294 - 0.0078, 0, 0.0693074999999639 + 0.0454970193817975 + 0.025}, {-1, 0, 0}},
      {"right", {-(0.0126999999998499 + 0.0341060475457406 - 0.0078), 0, 0.0693075000000361 + 0.0458573878541688 + 0.025},
       {1, 0, 0}}};
  for (const auto& pad : pads) {
    const control::Finger& f = s.hand->fingers()[static_cast<std::size_t>(s.hand->finger_index(pad.name))];
    const Eigen::Isometry3d& X_BT = X[static_cast<std::size_t>(f.tip_link)];
    EXPECT_LT((X_BT * f.p_tip_L - pad.p_B).norm(), 1e-9) << pad.name << ": " << (X_BT * f.p_tip_L).transpose();
    EXPECT_LT((X_BT.linear() * f.pad_normal_L - pad.n_B).norm(), 1e-9) << pad.name;
  }
}

// a-price's URDF gives three followers of multiplier -1 the range [0, 0.8757], where their
// leader's [0, 0.725] takes them to [-0.725, 0]: the scene corrects them in
// hand.joint_limits. Without it the loader warns, the simulator holds them at 0, and the
// gripper cannot close.
TEST(RealHands, RobotiqWithTheURDFsFollowerLimitsCannotClose) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  std::vector<Override> o = package_path("robotiq_2f_85");
  o.push_back({"hand.joint_limits", "{}"});
  const control::LoadedScene s = load_real_hand_scene(kRobotiqScene, kRobotiqUrdf, o);
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  const std::vector<std::string> w = messages(s.diagnostics, control::Severity::kWarning);
  ASSERT_EQ(w.size(), 3u) << s.diagnostics.str();
  for (const char* j : {"left_inner_finger_joint", "right_inner_knuckle_joint", "right_outer_knuckle_joint"}) {
    const bool named = std::any_of(w.begin(), w.end(), [&](const std::string& m) {
      return m.rfind(std::string("hand.joint.") + j + ".mimic", 0) == 0 && m.find("[-0.725, 0]") != std::string::npos;
    });
    EXPECT_TRUE(named) << j << " in\n" << s.diagnostics.str();
  }
  const RunResult r = run_scene(s);
  EXPECT_EQ(r.outcome, "failure") << sequence(r);
  EXPECT_TRUE(r.entered.empty()) << sequence(r);  // Close times out into the failure outcome
}

TEST(RealHands, RobotiqClosesSqueezesHoldsAndOpens) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const control::LoadedScene s = load_real_hand_scene(kRobotiqScene, kRobotiqUrdf, package_path("robotiq_2f_85"));
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  expect_grasp_hold_release(run_scene(s), "robotiq");
}

// Without the thumb's start in the scene, the thumb would start at 0, outside its range
// [0.263, 1.396]: the loader starts it at its lower limit and says so.
TEST(RealHands, AllegroThumbStartIsClampedIntoItsRangeWithAWarning) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const control::LoadedScene s = load_real_hand_scene(
      kAllegroScene, kAllegroUrdf,
      {{"hand.initial_q", "{joint_1.0: 0.25, joint_2.0: 1.1}"}});
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  const std::vector<std::string> w = messages(s.diagnostics, control::Severity::kWarning);
  const auto clamp = std::find_if(w.begin(), w.end(), [](const std::string& m) {
    return m.rfind("hand.initial_q", 0) == 0 && m.find("joint_12.0") != std::string::npos;
  });
  ASSERT_NE(clamp, w.end()) << s.diagnostics.str();
  EXPECT_NE(clamp->find("0.263"), std::string::npos) << *clamp;
  bool started = false;
  for (const auto& [joint, q] : s.spec.hand.initial_q)
    if (joint == "joint_12.0") started = q == 0.263;
  EXPECT_TRUE(started);
}

constexpr const char* kLeapScene = "leap_grasp.yaml";
constexpr const char* kLeapUrdf = "leap_hand/robot.urdf";

// LEAP's URDF has inertias and effort limits but mesh collisions and no palm mesh: the
// scene replaces the palm's collision by a box and declares the four fingers' pads; the
// only warnings are the 16 hulls capped at 64 vertices.
TEST(RealHands, LeapLoadsWithItsPalmBoxAndPadsAndNoErrors) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const control::LoadedScene s = load_real_hand_scene(kLeapScene, kLeapUrdf);
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  ASSERT_TRUE(s.hand.has_value());
  const control::HandModel& hand = *s.hand;
  EXPECT_EQ(hand.dof(), 16);
  ASSERT_EQ(hand.fingers().size(), 4u);
  const std::vector<std::string> w = messages(s.diagnostics, control::Severity::kWarning);
  // one per moving link, each naming it: every link but the palm has a mesh of more than
  // 64 hull vertices
  ASSERT_EQ(w.size(), 16u) << s.diagnostics.str();
  std::vector<std::string> capped;
  for (const std::string& m : w) {
    EXPECT_NE(m.find("more than hand.mesh.max_hull_vertices = 64; kept 64 of them"), std::string::npos) << m;
    const std::string prefix = "hand.link.";
    ASSERT_EQ(m.rfind(prefix, 0), 0u) << m;
    capped.push_back(m.substr(prefix.size(), m.find(".collision") - prefix.size()));
  }
  std::vector<std::string> moving;
  for (const control::Link& l : hand.links())
    if (l.parent_joint >= 0) moving.push_back(l.name);
  std::sort(capped.begin(), capped.end());
  std::sort(moving.begin(), moving.end());
  EXPECT_EQ(capped, moving);
  // the palm is the scene's box (the mesh file is absent), the other links keep their hulls
  const control::Link& palm = hand.links()[static_cast<std::size_t>(hand.link_index("palm_lower"))];
  ASSERT_EQ(palm.collisions.size(), 1u);
  EXPECT_EQ(palm.collisions[0].type, control::Shape::Type::kBox);
  EXPECT_TRUE(palm.collisions[0].size.isApprox(Eigen::Vector3d(0.1, 0.135, 0.045)));
  // the box holds every joint on the palm (the three fingers' MCP joints and the thumb's
  // first joint), and the palm face (its -z side) is below them
  const Eigen::Isometry3d X_LS = palm.collisions[0].X_LS;
  for (const char* j : {"1", "5", "9", "12"}) {
    const Eigen::Vector3d p = X_LS.inverse() * hand.joints()[static_cast<std::size_t>(hand.joint_index(j))].X_PJ.translation();
    EXPECT_TRUE((p.cwiseAbs().array() <= 0.5 * palm.collisions[0].size.array()).all()) << j << ": " << p.transpose();
  }
  // the declared pads: at the scene's start the fingers' pads face the thumb's (B's -x
  // and +x), each on its tip link's hull face x = -0.0111 (the pad point is the face's
  // outermost point along the pad normal)
  Eigen::VectorXd q = Eigen::VectorXd::Zero(hand.dof());
  for (const auto& [joint, value] : s.spec.hand.initial_q) q[hand.dof_index(joint)] = value;
  std::vector<Eigen::Isometry3d> X_BL(hand.links().size());
  hand.forward_kinematics(q, X_BL);
  for (const control::Finger& f : hand.fingers()) {
    const Eigen::Vector3d n_B = X_BL[static_cast<std::size_t>(f.tip_link)].linear() * f.pad_normal_L;
    EXPECT_GT(n_B.x() * (f.name == "thumb" ? 1.0 : -1.0), 0.95) << f.name << ": " << n_B.transpose();
    const control::Link& tip = hand.links()[static_cast<std::size_t>(f.tip_link)];
    ASSERT_EQ(tip.collisions.size(), 1u) << f.name;
    ASSERT_TRUE(tip.collisions[0].mesh) << f.name;
    double outermost = -1.0;
    for (const Eigen::Vector3d& v : tip.collisions[0].mesh->vertices) outermost = std::max(outermost, (tip.collisions[0].X_LS * v).dot(f.pad_normal_L));
    EXPECT_NEAR(f.p_tip_L.dot(f.pad_normal_L), outermost, 2e-4) << f.name;
  }
}

// The paper's task on LEAP: one chain per finger acquires the box, the four fingers lift
// it (the setpoint 30 mm up and 20 mm toward the fingers), hold it 1 s, put it back and
// let go. No joint comes near Bullet's velocity clamp (100 rad/s): with the fingertip
// damper computed from the measured velocity LEAP's DIP joints reached it in Press.
TEST(RealHands, LeapAcquireLiftReplaceRetract) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const control::LoadedScene s = load_real_hand_scene(kLeapScene, kLeapUrdf);
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  const RunResult r = run_scene(s);
  std::string seq;
  for (const std::string& p : r.entered) seq += p + " ";
  std::printf("leap: %s; lift %.4f m; hold %.3f s, all four touching %.3f s, fewest %d; final z %.4f, tip force %.3f N\n",
              r.outcome.c_str(), r.max_lift_m, r.hold_s, r.hold_all_touching_s, r.hold_min_fingers_on_object,
              r.final_object_z, r.final_tip_force_n);
  EXPECT_EQ(r.outcome, "success") << seq;
  std::vector<std::string> top;
  for (const std::string& p : r.entered)
    if (p == "Lift" || p == "Hold" || p == "Replace" || p == "Retract" || p == "Relax") top.push_back(p);
  EXPECT_EQ(top, (std::vector<std::string>{"Lift", "Hold", "Replace", "Retract"})) << seq;
  for (const char* p : {"ExtendI", "ExtendM", "ExtendR", "ExtendT", "PressI", "PressM", "PressR", "PressT"})
    EXPECT_EQ(std::count(r.entered.begin(), r.entered.end(), p), 1) << p << " in " << seq;
  EXPECT_GE(r.max_lift_m, 0.02);
  EXPECT_LT(r.max_lift_m, 0.03);
  EXPECT_GE(r.hold_s, 1.0 - 1e-9);
  EXPECT_EQ(r.hold_min_fingers_on_object, 4);
  EXPECT_GE(r.hold_all_touching_s, 1.0 - 1e-9);
  // back on the table (its centre at 30 mm), released
  EXPECT_NEAR(r.final_object_z, 0.03, 0.002);
  EXPECT_LT(r.final_tip_force_n, 0.05);
}

// LEAP's distal links are light (16 g fingertips): a fingertip damper computed at 1 kHz
// from the measured velocity made the DIP joints ring up to Bullet's velocity clamp
// (100 rad/s) within 30 ms of Press. The scene's fingertip phases close the damper in the
// hand's servo (servo_damping) instead, and no joint gets near it through the task.
TEST(RealHands, LeapJointsStayFarFromBulletsVelocityClamp) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const control::LoadedScene s = load_real_hand_scene(kLeapScene, kLeapUrdf);
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  Simulation sim(s);
  double fastest = 0.0;
  sim.on_tick([&](const Simulation& x) { fastest = std::max(fastest, x.ground_truth().qd.cwiseAbs().maxCoeff()); });
  sim.run();
  std::printf("leap: fastest joint %.2f rad/s\n", fastest);
  EXPECT_EQ(sim.task_outcome(), "success");
  EXPECT_LT(fastest, 20.0);
}

// The chain does not hinge on the sensor noise: with seed 7 it ends as with the scene's.
// (Before the fingertip phases closed their damper in the servo, each seed left the
// fingers in a different posture, some against joint limits, and with seeds 6 and 7 Lower
// timed out 7 to 8 mm above the table.)
TEST(RealHands, LeapAcquireLiftReplaceRetractWithOtherSensorNoise) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  const control::LoadedScene s = load_real_hand_scene(kLeapScene, kLeapUrdf, {{"physics.seed", "7"}});
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  const RunResult r = run_scene(s);
  std::string seq;
  for (const std::string& p : r.entered) seq += p + " ";
  std::printf("leap, seed 7: %s; lift %.4f m; fewest fingers on the box during Hold %d; final z %.4f\n", r.outcome.c_str(),
              r.max_lift_m, r.hold_min_fingers_on_object, r.final_object_z);
  EXPECT_EQ(r.outcome, "success") << seq;
  EXPECT_GE(r.max_lift_m, 0.02);
  EXPECT_LT(r.max_lift_m, 0.03);
  EXPECT_EQ(r.hold_min_fingers_on_object, 4);
  EXPECT_NEAR(r.final_object_z, 0.03, 0.002);
  EXPECT_LT(r.final_tip_force_n, 0.05);
}

}  // namespace
}  // namespace dexphase::sim

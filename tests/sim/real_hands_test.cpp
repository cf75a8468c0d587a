// The scenes of scenes/real_hands on the public hand models beside the project
// (DEXPHASE_SHARED_DIR/hands; skipped, saying why, when that folder is absent): each
// loads with no errors and the warnings its README names, and its task does in the Bullet
// world what the scene says. The scene files name the hands by a path relative to the
// source tree; the tests point `hand.urdf` at DEXPHASE_SHARED_DIR instead, so that a
// shared folder elsewhere works too.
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

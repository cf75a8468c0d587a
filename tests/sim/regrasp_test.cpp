// The paper's "three fingers hold while a fourth regrasps" (scenes/regrasp/
// three_hold_one_regrasps.yaml) in the Bullet world: the four-finger hand lifts a box,
// then a manager runs two parallel chains, the middle, thumb and ring fingers holding the
// box under object impedance while the index finger lifts off, moves and comes back at a
// new point; then the four hold it together again and put it down. Measured from ground
// truth: the box does not drop, slip or turn during the regrasp, the index finger truly
// leaves it and truly comes back elsewhere on its face, and the three fingers press harder
// while they hold it alone. Then over seeded variants, the two ways the manager fails, and
// the same task on SimLab's Allegro hand (scenes/real_hands/; skipped, saying why, when the
// public hand models are absent).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "dexphase/sim/simulation.hpp"
#include "support/shared_hands.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::sim {
namespace {

using control::Override;
using testing::load_scene;

constexpr const char* kScene = "regrasp/three_hold_one_regrasps.yaml";

// What a scene's regrasp should look like: the finger that regrasps and its last phase,
// the three that hold, its shift along the face in the box's frame, the box's height on
// the table, and how far the box may turn until the end of Hold4 (degrees; 3 while the
// three hold it, in every scene).
struct Expected {
  const char* regrasper;
  const char* reheld_phase;
  const char* holders[3];
  Eigen::Vector3d shift_O;
  double table_z;
  double max_rotation_to_hold4_end_deg;
};
const Expected kFourFinger = {"index", "ReheldI", {"middle", "thumb", "ring"}, Eigen::Vector3d(0.008, 0, 0), 0.025, 3.0};
// scenes/real_hands/allegro_three_hold_one_regrasps.yaml (B's y is W's and the box's).
// When the four fingers take the box over again the box turns about 2 degrees more (the
// orientation setpoint of the four restarts from the fingertips, the ring finger's
// halted inside the box), 3.7 degrees in all.
const Expected kAllegro = {"ring", "ReheldR", {"index", "middle", "thumb"}, Eigen::Vector3d(0, 0.008, 0), 0.03, 5.0};

// What one run did during the regrasp, from ground truth.
struct RegraspResult {
  std::string outcome;
  std::vector<std::string> entered;  // phases entered by a commit, in order
  std::vector<std::string> commits;  // "From -(event)-> To" in order
  double max_lift_m = 0.0;           // highest rise of the box over its start
  double final_object_z = 0.0, final_tip_force_n = 0.0;
  bool regrasped = false;  // the Regrasp manager ran and Hold4 followed it
  double regrasp_s = 0.0;  // time in Regrasp
  // the box during Regrasp, against its pose on entry: largest height change, largest
  // displacement (m) and rotation (rad); and over Regrasp and Hold4 together
  double max_drop_m = 0.0, max_shift_m = 0.0, max_rotation_rad = 0.0;
  double max_drop_to_hold4_end_m = 0.0, max_shift_to_hold4_end_m = 0.0, max_rotation_to_hold4_end_rad = 0.0;
  // slip: the farthest a holder's contact point moved on the box (in the box's frame) from
  // where it was on entry to Regrasp, until the end of Hold4, while it touches it (m)
  double max_holder_slip_m = 0.0;
  // the regrasping finger: the longest stretch with no force on its tip (s), the farthest its
  // tip got from where it was on entry (m), its force in ReheldI and Hold4 (N, mean)
  double off_s = 0.0, tip_travel_m = 0.0, force_back_n = 0.0;
  // where the regrasping fingertip touches the box, in the box's frame, before and after (m)
  Eigen::Vector3d contact_before_O = Eigen::Vector3d::Constant(NAN), contact_after_O = Eigen::Vector3d::Constant(NAN);
  // normal force of each of the three holders (Expected::holders; N, mean): in Hold (four
  // fingers, its last 0.3 s) and in Regrasp while the regrasping finger is off the box
  double hold4_force_n[3] = {0, 0, 0}, hold3_force_n[3] = {0, 0, 0};
  double hold3_min_force_n = 1e9;  // the smallest of the three while the regrasping finger is off
  std::string describe() const {
    std::string s = outcome + ":";
    for (const std::string& p : entered) s += " " + p;
    return s;
  }
};

RegraspResult run_regrasp(const control::LoadedScene& scene, const Expected& expected) {
  RegraspResult r;
  if (!scene.ok()) return r;
  Simulation sim(scene);
  const control::HandModel& hand = *scene.hand;
  const control::Task& task = sim.executive().task();
  const control::Phase* hold = task.find_phase("Hold");
  const control::Phase* regrasp = task.find_phase("Regrasp");
  const control::Phase* hold4 = task.find_phase("Hold4");
  const control::Phase* reheld = task.find_phase(expected.reheld_phase);
  const int index = hand.finger_index(expected.regrasper);  // the finger that regrasps
  const int holders[3] = {hand.finger_index(expected.holders[0]), hand.finger_index(expected.holders[1]),
                          hand.finger_index(expected.holders[2])};
  const control::Finger& mover = hand.fingers()[static_cast<std::size_t>(index)];
  const Eigen::Isometry3d X_WB = scene.spec.hand.base.isometry();
  const double z0 = scene.spec.objects[0].pose.position.z();
  const double dt = 1.0 / scene.spec.task.control_rate_hz;
  std::vector<Eigen::Isometry3d> X_BL(hand.links().size());
  auto tip_W = [&](const GroundTruth& gt) {
    hand.forward_kinematics(gt.q, X_BL);
    return Eigen::Vector3d(X_WB * (X_BL[static_cast<std::size_t>(mover.tip_link)] * mover.p_tip_L));
  };
  auto contact_O = [&](const GroundTruth& gt) {
    const TipContact& tc = gt.tips[static_cast<std::size_t>(index)];
    return Eigen::Vector3d(gt.objects[0].X_WO.inverse() * tc.position_W);
  };
  bool was_in_regrasp = false;
  Eigen::Isometry3d X_WO_entry = Eigen::Isometry3d::Identity();
  Eigen::Vector3d tip_entry = Eigen::Vector3d::Zero();
  Eigen::Vector3d holder_entry_O[3];
  auto holder_O = [&](const GroundTruth& gt, int k) {
    const TipContact& tc = gt.tips[static_cast<std::size_t>(holders[k])];
    return Eigen::Vector3d(gt.objects[0].X_WO.inverse() * tc.position_W);
  };
  double hold_t = 0.0, off_run = 0.0, off_n = 0.0, hold4_n = 0.0, back_n = 0.0;
  sim.on_tick([&](const Simulation& s) {
    const GroundTruth& gt = s.ground_truth();
    const Eigen::Isometry3d& X_WO = gt.objects[0].X_WO;
    r.max_lift_m = std::max(r.max_lift_m, X_WO.translation().z() - z0);
    bool in_hold = false, in_regrasp = false, in_hold4 = false, in_reheld = false;
    for (const control::Phase* p : s.executive().active_phases()) {
      in_hold |= p == hold;
      in_regrasp |= p == regrasp;
      in_hold4 |= p == hold4;
      in_reheld |= p == reheld;
    }
    const TipContact& tc = gt.tips[static_cast<std::size_t>(index)];
    if (in_hold) {
      hold_t += dt;
      if (hold_t > 0.2) {
        for (int k = 0; k < 3; ++k) r.hold4_force_n[k] += gt.tips[static_cast<std::size_t>(holders[k])].normal_force_n;
        hold4_n += 1.0;
      }
      if (tc.touching) r.contact_before_O = contact_O(gt);
    }
    if (in_regrasp && !was_in_regrasp) {
      X_WO_entry = X_WO;
      tip_entry = tip_W(gt);
      for (int k = 0; k < 3; ++k) holder_entry_O[k] = holder_O(gt, k);
    }
    was_in_regrasp = in_regrasp;
    if (in_regrasp || in_hold4) {
      const double drop = std::abs(X_WO.translation().z() - X_WO_entry.translation().z());
      const double shift = (X_WO.translation() - X_WO_entry.translation()).norm();
      const double rot = Eigen::AngleAxisd(X_WO.linear() * X_WO_entry.linear().transpose()).angle();
      r.max_drop_to_hold4_end_m = std::max(r.max_drop_to_hold4_end_m, drop);
      r.max_shift_to_hold4_end_m = std::max(r.max_shift_to_hold4_end_m, shift);
      r.max_rotation_to_hold4_end_rad = std::max(r.max_rotation_to_hold4_end_rad, rot);
      for (int k = 0; k < 3; ++k) {
        const TipContact& h = gt.tips[static_cast<std::size_t>(holders[k])];
        if (h.touching) r.max_holder_slip_m = std::max(r.max_holder_slip_m, (holder_O(gt, k) - holder_entry_O[k]).norm());
      }
      if (in_regrasp) {
        r.regrasp_s += dt;
        r.max_drop_m = std::max(r.max_drop_m, drop);
        r.max_shift_m = std::max(r.max_shift_m, shift);
        r.max_rotation_rad = std::max(r.max_rotation_rad, rot);
        r.tip_travel_m = std::max(r.tip_travel_m, (tip_W(gt) - tip_entry).norm());
        // off: no force on the regrasping tip; the three carry the box alone
        if (tc.normal_force_n < 0.01) {
          off_run += dt;
          r.off_s = std::max(r.off_s, off_run);
          for (int k = 0; k < 3; ++k) {
            const double f = gt.tips[static_cast<std::size_t>(holders[k])].normal_force_n;
            r.hold3_force_n[k] += f;
            r.hold3_min_force_n = std::min(r.hold3_min_force_n, f);
          }
          off_n += 1.0;
        } else {
          off_run = 0.0;
        }
      }
    }
    if (in_reheld || in_hold4) {
      r.force_back_n += tc.normal_force_n;
      back_n += 1.0;
    }
    if (in_hold4 && tc.touching) r.contact_after_O = contact_O(gt);
    if (in_hold4) r.regrasped = true;
  });
  sim.run();
  r.outcome = sim.task_outcome();
  auto name = [&](int i) { return i >= 0 ? task.phases()[static_cast<std::size_t>(i)]->name() : std::string("-"); };
  for (const control::Record& rec : sim.executive().recorder().records()) {
    if (rec.kind != control::RecordKind::kCommit) continue;
    const std::string to = rec.phase_to >= 0 ? name(rec.phase_to) : "[" + task.outcome_name(rec.outcome) + "]";
    r.commits.push_back(name(rec.phase) + " -(" + task.event_name(rec.event) + ")-> " + to);
    if (rec.phase_to >= 0) r.entered.push_back(to);
  }
  for (int k = 0; k < 3; ++k) {
    if (hold4_n > 0) r.hold4_force_n[k] /= hold4_n;
    if (off_n > 0) r.hold3_force_n[k] /= off_n;
  }
  if (back_n > 0) r.force_back_n /= back_n;
  r.final_object_z = sim.ground_truth().objects[0].X_WO.translation().z();
  for (const TipContact& t : sim.ground_truth().tips) r.final_tip_force_n = std::max(r.final_tip_force_n, t.normal_force_n);
  return r;
}

RegraspResult run_regrasp(const std::vector<Override>& overrides = {}, std::uint64_t seed = 0) {
  control::LoadedScene scene = load_scene(kScene, overrides);
  if (seed != 0) scene.spec.physics.seed = seed;
  return run_regrasp(scene, kFourFinger);
}

void print(const char* label, const RegraspResult& r) {
  std::printf("%s: %s\n  lift %.4f m; regrasp %.3f s: box drop %.5f m, shift %.5f m, rotation %.3f deg (to the "
              "end of Hold4: %.5f m, %.5f m, %.3f deg), holders slipped %.5f m\n  regrasping finger: off the box %.3f s, tip travel %.4f m, contact point moved %.4f m "
              "(before [%.4f %.4f %.4f], after [%.4f %.4f %.4f] in the box), force back %.3f N\n"
              "  holders' normal force, four fingers: %.3f %.3f %.3f N; three: %.3f %.3f "
              "%.3f N (least %.3f N)\n  final z %.4f m, tip force %.3f N\n",
              label, r.describe().c_str(), r.max_lift_m, r.regrasp_s, r.max_drop_m, r.max_shift_m,
              r.max_rotation_rad * 180.0 / M_PI, r.max_drop_to_hold4_end_m, r.max_shift_to_hold4_end_m,
              r.max_rotation_to_hold4_end_rad * 180.0 / M_PI, r.max_holder_slip_m, r.off_s,
              r.tip_travel_m, (r.contact_after_O - r.contact_before_O).norm(), r.contact_before_O.x(),
              r.contact_before_O.y(), r.contact_before_O.z(), r.contact_after_O.x(), r.contact_after_O.y(),
              r.contact_after_O.z(), r.force_back_n, r.hold4_force_n[0], r.hold4_force_n[1], r.hold4_force_n[2],
              r.hold3_force_n[0], r.hold3_force_n[1], r.hold3_force_n[2], r.hold3_min_force_n, r.final_object_z,
              r.final_tip_force_n);
}

// The bounds a regrasp must keep, for the default run and every variant; empty: kept.
std::string check_regrasp(const RegraspResult& r, const Expected& expected = kFourFinger) {
  std::string why;
  auto need = [&](bool ok, const std::string& what) {
    if (!ok) why += " " + what + ";";
  };
  need(r.outcome == "success", "outcome " + r.outcome);
  need(r.regrasped, "no Hold4 after Regrasp");
  // the box does not drop, slip or turn while three fingers hold it, nor when the fourth
  // comes back: its height changes under 2 mm; it moves under 3 mm in all (the three
  // fingers' grasp gives about 2 mm toward the free face under the object stiffness, the
  // box moving with the fingertips); it slips on the fingertips under 2 mm; it turns under 3
  // degrees (until Hold4's end: Expected)
  need(r.max_drop_to_hold4_end_m < 0.002, "box dropped " + std::to_string(r.max_drop_to_hold4_end_m) + " m");
  need(r.max_shift_to_hold4_end_m < 0.003, "box moved " + std::to_string(r.max_shift_to_hold4_end_m) + " m");
  need(r.max_holder_slip_m < 0.002, "a holder slipped " + std::to_string(r.max_holder_slip_m) + " m on the box");
  need(r.max_rotation_rad < 3.0 * M_PI / 180.0,
       "box turned " + std::to_string(r.max_rotation_rad * 180.0 / M_PI) + " deg in Regrasp");
  need(r.max_rotation_to_hold4_end_rad < expected.max_rotation_to_hold4_end_deg * M_PI / 180.0,
       "box turned " + std::to_string(r.max_rotation_to_hold4_end_rad * 180.0 / M_PI) + " deg until Hold4's end");
  // the regrasping finger leaves the box (no force on its tip for 0.5 s: LiftOff's end,
  // Shift, most of Reach) and gets 12 mm away from where it was
  need(r.off_s > 0.5, "off the box only " + std::to_string(r.off_s) + " s");
  need(r.tip_travel_m > 0.012, "tip travelled only " + std::to_string(r.tip_travel_m) + " m");
  // and comes back at a new point, 8 mm along the face (within 2 mm; across it, where the
  // fingertip rolls as the finger reaches, within 3 mm), pressing again
  const Eigen::Vector3d moved = r.contact_after_O - r.contact_before_O;
  const Eigen::Vector3d along = expected.shift_O.normalized();
  need(moved.allFinite() && std::abs(moved.dot(along) - expected.shift_O.norm()) < 0.002 &&
           (moved - moved.dot(along) * along).norm() < 0.003,
       "contact moved [" + std::to_string(moved.x()) + ", " + std::to_string(moved.y()) + ", " +
           std::to_string(moved.z()) + "] m in the box");
  need(r.force_back_n > 0.5, "force back only " + std::to_string(r.force_back_n) + " N");
  // the three press harder while they carry the box alone (each by at least 20%), and none
  // lets go
  for (int k = 0; k < 3; ++k)
    need(r.hold3_force_n[k] > 1.2 * r.hold4_force_n[k],
         "holder " + std::to_string(k) + ": " + std::to_string(r.hold3_force_n[k]) + " N with three, " +
             std::to_string(r.hold4_force_n[k]) + " N with four");
  need(r.hold3_min_force_n > 0.5, "a holder fell to " + std::to_string(r.hold3_min_force_n) + " N");
  // then put back down on the table and released
  need(std::abs(r.final_object_z - expected.table_z) < 0.002, "final z " + std::to_string(r.final_object_z));
  need(r.final_tip_force_n < 0.05, "final tip force " + std::to_string(r.final_tip_force_n) + " N");
  return why;
}

TEST(Regrasp, ThreeFingersHoldWhileTheIndexFingerMovesToANewPoint) {
  const RegraspResult r = run_regrasp();
  print("default", r);
  // the top chain in order, the regrasp chain through each of its phases once
  std::vector<std::string> top;
  for (const std::string& p : r.entered)
    if (p == "Lift" || p == "Hold" || p == "Regrasp" || p == "Hold4" || p == "Replace" || p == "Retract" || p == "Relax")
      top.push_back(p);
  EXPECT_EQ(top, (std::vector<std::string>{"Lift", "Hold", "Regrasp", "Hold4", "Replace", "Retract"})) << r.describe();
  for (const char* p : {"ShiftI", "ReachI", "RepressI", "ReheldI"})
    EXPECT_EQ(std::count(r.entered.begin(), r.entered.end(), p), 1) << p << " in " << r.describe();
  EXPECT_GT(r.max_lift_m, 0.018);
  EXPECT_LT(r.max_lift_m, 0.03);
  EXPECT_EQ(check_regrasp(r), "");
}

// What the squeeze ramp of Hold3 is for: left at the 2 N of the four, the three press no
// harder than the four did (measured: 1.85 N against 2.0 N; in the T of three the squeeze
// toward the centroid leans off the faces' normals), while each carries a third of the
// weight along its face instead of a quarter: every contact's margin against slipping
// falls. The ramp to 3 N raises the normal forces by a third (the default run: 2.7 N).
TEST(Regrasp, WithoutTheSqueezeRampTheThreePressNoHarder) {
  const RegraspResult r = run_regrasp({{"task.phases.Hold3.startup.to_n", "2.0"}});
  print("no ramp", r);
  EXPECT_EQ(r.outcome, "success") << r.describe();
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(r.hold3_force_n[k], 1.1 * r.hold4_force_n[k]) << k;
    EXPECT_GT(r.hold3_force_n[k], 0.7 * r.hold4_force_n[k]) << k;
  }
}

// The box stripped from the three while the index finger is away: a 20 N pull down for
// 40 ms slides it through their fingertips, their skins feel it (stripped3), Hold3's chain
// ends in failure and so does the manager: the task goes to Relax, not on to Hold4.
TEST(Regrasp, BoxStrippedFromTheThreeFailsTheManager) {
  const RegraspResult r = run_regrasp({{"disturbances", "[{name: strip, type: pull, object: object, t: 2.8, "
                                                        "duration: 0.04, force: [0, 0, -20]}]"}});
  print("stripped", r);
  EXPECT_EQ(r.outcome, "failure") << r.describe();
  EXPECT_FALSE(r.regrasped) << r.describe();
  EXPECT_NE(std::find(r.commits.begin(), r.commits.end(), "Hold3 -(stripped3)-> [failure]"), r.commits.end())
      << r.describe();
  EXPECT_NE(std::find(r.commits.begin(), r.commits.end(), "Regrasp -(failure)-> Relax"), r.commits.end())
      << r.describe();
}

// The regrasp chain's failure fails the manager: an index finger sent 40 mm along the face,
// past the box's edge, reaches for nothing; ReachI's timeout ends its chain in failure and
// the task goes to Relax instead of Hold4, while the three still hold the box.
TEST(Regrasp, IndexFingerThatFindsNothingFailsTheManager) {
  const RegraspResult r = run_regrasp({{"task.phases.ShiftI.trajectory.offset.index", "[0.04, 0, 0]"}});
  print("past the edge", r);
  EXPECT_EQ(r.outcome, "failure") << r.describe();
  EXPECT_FALSE(r.regrasped) << r.describe();
  ASSERT_FALSE(r.entered.empty());
  EXPECT_EQ(r.entered.back(), "Relax") << r.describe();
  EXPECT_EQ(std::count(r.entered.begin(), r.entered.end(), "RepressI"), 0) << r.describe();
  // until then the three held it
  EXPECT_LT(r.max_drop_m, 0.002);
  EXPECT_GT(r.hold3_min_force_n, 0.5);
}

// Seeded variants: sensor noise (physics.seed and x0.5-2 of each noise), the box's start
// +-3 mm in x and y and +-3 degrees about z, its mass 70-130 g. Every bound of the default
// run holds in at least 11 of 12.
TEST(Regrasp, SeededVariantsSucceed) {
  constexpr int kVariants = 12;
  struct Variant {
    std::vector<Override> overrides;
    std::uint64_t seed;
    std::string text;
  };
  std::vector<Variant> variants;
  std::mt19937_64 rng(20261221);
  std::uniform_real_distribution<double> pos(-0.003, 0.003), yaw(-0.05, 0.05), mass(0.07, 0.13), noise(0.5, 2.0);
  for (int i = 0; i < kVariants; ++i) {
    const double x = pos(rng), y = pos(rng), a = yaw(rng), m = mass(rng), n = noise(rng);
    char buf[200];
    std::snprintf(buf, sizeof buf, "x %+.4f y %+.4f yaw %+.3f mass %.3f noise x%.2f", x, y, a, m, n);
    Variant v;
    v.text = buf;
    v.seed = 2000 + static_cast<std::uint64_t>(i);
    v.overrides = {{"objects.object.pose.position", "[" + std::to_string(x) + ", " + std::to_string(y) + ", 0.025]"},
                   {"objects.object.pose.rpy", "[0, 0, " + std::to_string(a) + "]"},
                   {"objects.object.mass", std::to_string(m)},
                   {"sensors.tip_force.noise", std::to_string(0.005 * n)},
                   {"sensors.encoder.noise", std::to_string(1e-5 * n)},
                   {"sensors.joint_torque.noise", std::to_string(0.001 * n)}};
    variants.push_back(std::move(v));
  }
  std::atomic<int> next{0};
  std::mutex mu;
  std::vector<std::string> failures;
  int successes = 0;
  auto worker = [&]() {
    for (int i = next++; i < kVariants; i = next++) {
      const Variant& v = variants[static_cast<std::size_t>(i)];
      const RegraspResult r = run_regrasp(v.overrides, v.seed);
      const std::string why = check_regrasp(r);
      std::lock_guard<std::mutex> lock(mu);
      print(("variant " + std::to_string(i) + " (" + v.text + ")").c_str(), r);
      if (why.empty()) {
        ++successes;
      } else {
        failures.push_back("variant " + std::to_string(i) + " (" + v.text + "):" + why + " " + r.describe());
      }
    }
  };
  std::thread a(worker), b(worker);
  a.join();
  b.join();
  std::printf("%d of %d variants regrasped within every bound\n", successes, kVariants);
  for (const std::string& f : failures) std::printf("FAILED %s\n", f.c_str());
  EXPECT_GE(successes, kVariants - 1);
}

// The same task on SimLab's Allegro hand (scenes/real_hands/allegro_three_hold_one_regrasps.yaml):
// the index and middle fingers and the thumb hold the box, squeezing along its faces'
// normal, while the ring finger moves 8 mm toward the middle finger; the same bounds.
TEST(Regrasp, AllegroThreeHoldWhileTheRingFingerRegrasps) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  control::LoadOptions options;
  options.overrides = {{"hand.urdf", test::shared_hand("allegro_simlab/allegro_hand_description_right.urdf")}};
  const control::LoadedScene scene = control::load_scene_file(
      std::string(DEXPHASE_SCENES_DIR) + "/real_hands/allegro_three_hold_one_regrasps.yaml", options);
  ASSERT_TRUE(scene.ok()) << scene.diagnostics.str();
  const RegraspResult r = run_regrasp(scene, kAllegro);
  print("allegro", r);
  EXPECT_EQ(check_regrasp(r, kAllegro), "");
}

}  // namespace
}  // namespace dexphase::sim

// The Acquire / Lift / Replace / Retract task of the paper's Figure 1
// (scenes/acquire_lift_replace.yaml) in the Bullet world: the default run and its phase
// sequence, the timeout branch, a strip from the grasp, seeded variants, and the Figure 5
// transition with and without its alert action.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "dexphase/record/transition_metrics.hpp"
#include "dexphase/sim/simulation.hpp"
#include "support/sim_scene.hpp"

namespace dexphase::sim {
namespace {

using control::Override;
using control::Record;
using control::RecordKind;
using testing::load_scene;

constexpr const char* kScene = "acquire_lift_replace.yaml";

// What one run did, read from its records and ground truth.
struct RunResult {
  Outcome outcome = Outcome::kRunning;
  std::string task_outcome;
  double end_t = 0.0;       // simulated time at the end (s)
  double task_lead_s = 0.0;  // the task's clock ahead of the world's (a stalled plant)
  double duration_s = 0.0;  // the scene's simulated duration (s)
  std::vector<std::string> entered;              // every phase entered by a commit, in order
  std::vector<std::string> commits;              // "From -(event)-> To" in order
  std::map<std::string, int> commits_of_event;   // event -> commits
  int budget_spent = 0;
  double max_lift_m = 0.0;                       // highest object rise over its start
  double final_object_z = 0.0;
  double final_tip_force_n = 0.0;                // largest tip normal force at the end (released: ~0)
  record::TransitionTimes transition;
  record::TransitionMeasures measures;
  // per finger (HandModel order): the first tick a fingertip truly touches the object
  // (ground truth), and the fingertip's true speed on the tick before (J(q) qd)
  std::vector<double> tip_contact_t, tip_contact_speed_m_per_s;
  // alerts that no commit of their event out of their phase followed ("phase: event at t")
  std::vector<std::string> alerts_without_commit;
  int alerts = 0;
  std::map<std::string, double> alert_t;  // event -> its first alert (s)
  // the skin_energy feature, tick by tick, on the task's clock ((m/s^2)^2)
  std::vector<double> skin_energy_t, skin_energy;
  std::string describe() const {
    std::string s = task_outcome + " at " + std::to_string(end_t) + " s:";
    for (const std::string& c : commits) s += "\n  " + c;
    return s;
  }
};

RunResult run_task(const std::vector<Override>& overrides = {}, std::uint64_t seed = 0,
                   const SimulationOptions& options = {}) {
  control::LoadedScene scene = load_scene(kScene, overrides);
  RunResult r;
  if (!scene.ok()) return r;
  if (seed != 0) scene.spec.physics.seed = seed;
  Simulation sim(scene, options);
  const int skin_feature = sim.executive().data().feature_index("skin_energy");
  const double z0 = scene.spec.objects[0].pose.position.z();
  std::vector<double> t, force, speed;
  const std::size_t ticks = static_cast<std::size_t>(sim.duration_s() * scene.spec.task.control_rate_hz) + 2;
  t.reserve(ticks);
  force.reserve(ticks);
  speed.reserve(ticks);
  const control::HandModel& hand = *scene.hand;
  const std::size_t n_fingers = hand.fingers().size();
  r.tip_contact_t.assign(n_fingers, std::nan(""));
  r.tip_contact_speed_m_per_s.assign(n_fingers, std::nan(""));
  std::vector<double> tip_speed(n_fingers, 0.0);  // on the tick before
  std::vector<Eigen::Isometry3d> X_BL(hand.links().size());
  Eigen::Matrix<double, 3, Eigen::Dynamic> J(3, hand.dof());
  sim.on_tick([&](const Simulation& s) {
    if (skin_feature >= 0) {
      r.skin_energy_t.push_back(s.executive().data().t_s());
      r.skin_energy.push_back(s.executive().data().feature(skin_feature));
    }
    const GroundTruth& gt = s.ground_truth();
    const ObjectState& o = gt.objects[0];
    r.max_lift_m = std::max(r.max_lift_m, o.X_WO.translation().z() - z0);
    // on the task's clock, as the records are (a stalled plant's world lags it)
    t.push_back(gt.t_s + s.task_lead_s());
    force.push_back(o.world_contact_force_W.norm());
    speed.push_back(o.v_W.norm());
    hand.forward_kinematics(gt.q, X_BL);
    for (std::size_t f = 0; f < n_fingers; ++f) {
      const TipContact& tc = gt.tips[f];
      if (std::isnan(r.tip_contact_t[f]) && tc.touching && tc.other.kind == BodyRef::Kind::kObject) {
        r.tip_contact_t[f] = gt.t_s + s.task_lead_s();
        r.tip_contact_speed_m_per_s[f] = tip_speed[f];
      }
      const control::Finger& finger = hand.fingers()[f];
      hand.point_jacobian(X_BL, finger.tip_link, finger.p_tip_L, J);
      tip_speed[f] = (J * gt.qd).norm();
    }
  });
  r.outcome = sim.run();
  r.task_outcome = sim.task_outcome();
  r.end_t = sim.time_s();
  r.task_lead_s = sim.task_lead_s();
  r.duration_s = sim.duration_s();
  const control::Task& task = sim.executive().task();
  auto name = [&](int i) { return i >= 0 ? task.phases()[static_cast<std::size_t>(i)]->name() : std::string("-"); };
  const std::vector<Record>& records = sim.executive().recorder().records();
  for (std::size_t i = 0; i < records.size(); ++i) {
    const Record& rec = records[i];
    if (rec.kind == RecordKind::kAlert) {
      ++r.alerts;
      r.alert_t.emplace(task.event_name(rec.event), std::chrono::duration<double>(rec.t).count());
      // the next commit out of the alert's phase must be its event's
      bool committed = false;
      for (std::size_t j = i + 1; j < records.size(); ++j) {
        if (records[j].kind != RecordKind::kCommit || records[j].phase != rec.phase) continue;
        committed = records[j].event == rec.event;
        break;
      }
      if (!committed)
        r.alerts_without_commit.push_back(name(rec.phase) + ": " + task.event_name(rec.event) + " at " +
                                          std::to_string(std::chrono::duration<double>(rec.t).count()) + " s");
    }
    if (rec.kind == RecordKind::kCommit) {
      const std::string ev = task.event_name(rec.event);
      const std::string to = rec.phase_to >= 0 ? name(rec.phase_to) : "[" + task.outcome_name(rec.outcome) + "]";
      r.commits.push_back(name(rec.phase) + " -(" + ev + ")-> " + to);
      ++r.commits_of_event[ev];
      if (rec.phase_to >= 0) r.entered.push_back(to);
    } else if (rec.kind == RecordKind::kBudgetSpent) {
      ++r.budget_spent;
    }
  }
  r.final_object_z = sim.ground_truth().objects[0].X_WO.translation().z();
  for (const TipContact& tc : sim.ground_truth().tips) r.final_tip_force_n = std::max(r.final_tip_force_n, tc.normal_force_n);
  const control::Phase* place = task.find_phase("Place");
  if (place != nullptr) {
    r.transition = record::transition_times(records, place->index());
    record::TransitionOptions o;
    o.target_force_n = 2.0;
    if (!std::isnan(r.transition.exit_t)) o.end_t = r.transition.exit_t;
    r.measures = record::measure_transition({t, force, speed}, r.transition, o);
  }
  return r;
}

// the subsequence of `entered` made of the phases in `of`
std::vector<std::string> only(const std::vector<std::string>& entered, const std::vector<std::string>& of) {
  std::vector<std::string> out;
  for (const std::string& p : entered)
    if (std::find(of.begin(), of.end(), p) != of.end()) out.push_back(p);
  return out;
}

const std::vector<std::string> kTop = {"Acquire", "Lift", "Replace", "Retract", "Relax"};

TEST(AcquireLiftReplace, DefaultSceneSucceedsInThePhaseOrderOfFigure1) {
  const RunResult r = run_task();
  std::printf("%s\n", r.describe().c_str());
  ASSERT_EQ(r.outcome, Outcome::kSuccess) << r.describe();
  // Top: Acquire is its chain's entry; then the others by commits, in order
  EXPECT_EQ(only(r.entered, kTop), (std::vector<std::string>{"Lift", "Replace", "Retract"})) << r.describe();
  // each finger: open, extend, press, held, each once
  EXPECT_EQ(only(r.entered, {"ExtendL", "PressL", "HeldL"}), (std::vector<std::string>{"ExtendL", "PressL", "HeldL"}));
  EXPECT_EQ(only(r.entered, {"ExtendR", "PressR", "HeldR"}), (std::vector<std::string>{"ExtendR", "PressR", "HeldR"}));
  EXPECT_EQ(only(r.entered, {"Place"}), (std::vector<std::string>{"Place"}));
  // the events that moved it
  EXPECT_EQ(r.commits_of_event.at("contact_left"), 1);
  EXPECT_EQ(r.commits_of_event.at("contact_right"), 1);
  EXPECT_EQ(r.commits_of_event.at("object_world_contact"), 1);
  EXPECT_EQ(r.commits_of_event.count("timeout"), 0u);
  EXPECT_EQ(r.commits_of_event.count("stripped"), 0u);
  // the object went up about 25 mm, came back to the table and was let go
  EXPECT_GT(r.max_lift_m, 0.02);
  EXPECT_LT(r.max_lift_m, 0.03);
  EXPECT_NEAR(r.final_object_z, 0.02, 2e-3);
  EXPECT_LT(r.final_tip_force_n, 0.05);
}

TEST(AcquireLiftReplace, ObjectOutOfReachEndsInTheRecoveryChainThenFailsCleanly) {
  const RunResult r = run_task({{"objects.object.pose.position", "[0.2, 0, 0.02]"}});
  std::printf("%s\n", r.describe().c_str());
  EXPECT_EQ(r.outcome, Outcome::kFailure) << r.describe();
  EXPECT_EQ(r.task_outcome, "failure");
  // each finger: three approaches (two retries), each ended by its timeout; then the budget
  EXPECT_EQ(r.commits_of_event.at("timeout"), 6) << r.describe();
  EXPECT_EQ(r.budget_spent, 2);
  EXPECT_EQ(std::count(r.entered.begin(), r.entered.end(), "OpenL"), 2);
  EXPECT_EQ(std::count(r.entered.begin(), r.entered.end(), "ExtendL"), 3);
  EXPECT_EQ(only(r.entered, kTop), (std::vector<std::string>{"Relax"}));
  EXPECT_EQ(r.commits_of_event.count("contact_left"), 0u);
  // ended by the task, before the scene's duration ran out (both simulated time)
  EXPECT_LT(r.end_t, r.duration_s);
}

TEST(AcquireLiftReplace, StrippedDuringLiftLoopsBackToAcquireThenSucceeds) {
  // a 40 ms, 20 N pull down at the top of the lift slides the cube through the fingertips
  const RunResult r = run_task({{"disturbances", "[{name: strip, type: pull, object: object, t: 2.2, "
                                                 "duration: 0.04, force: [0, 0, -20]}]"}});
  std::printf("%s\n", r.describe().c_str());
  ASSERT_EQ(r.commits_of_event.count("stripped"), 1u) << r.describe();
  EXPECT_EQ(r.commits_of_event.at("stripped"), 1);
  EXPECT_EQ(r.outcome, Outcome::kSuccess) << r.describe();
  EXPECT_EQ(only(r.entered, kTop), (std::vector<std::string>{"Lift", "Acquire", "Lift", "Replace", "Retract"}))
      << r.describe();
  EXPECT_NEAR(r.final_object_z, 0.02, 3e-3);
}

// Behind a bus the hand applies each command a period after the state it was computed
// from. At 400 Hz with that delay the task keeps the chain it has without it; the
// squeeze loop's low-pass is what keeps it (without it the squeeze rings, the tips
// micro-slip and the grasp is stripped as the lift starts). 400 Hz does not divide the
// scene's 1 kHz physics: these runs step it at 2 kHz.
TEST(AcquireLiftReplace, OnePeriodOfCommandDelayAt400HzKeepsTheChain) {
  const std::vector<Override> at400 = {{"task.control_rate_hz", "400"}, {"physics.rate_hz", "2000"}};
  std::vector<Override> delayed = at400;
  delayed.push_back({"physics.command_delay_periods", "1"});
  const RunResult ref = run_task(at400);
  const RunResult r = run_task(delayed);
  std::printf("no delay: %s\none period: %s\n", ref.describe().c_str(), r.describe().c_str());
  ASSERT_EQ(ref.outcome, Outcome::kSuccess) << ref.describe();
  ASSERT_EQ(r.outcome, Outcome::kSuccess) << r.describe();
  EXPECT_EQ(r.commits_of_event.count("stripped"), 0u) << r.describe();
  EXPECT_EQ(r.entered, ref.entered) << r.describe();
  EXPECT_NEAR(r.end_t, ref.end_t, 0.1) << r.describe();
  EXPECT_GT(r.max_lift_m, 0.02);

  std::vector<Override> unfiltered = delayed;
  unfiltered.push_back({"task.phases.Lift.law.squeeze_filter_hz", "0"});
  const RunResult u = run_task(unfiltered);
  std::printf("one period, squeeze unfiltered: %s\n", u.describe().c_str());
  EXPECT_GE(u.commits_of_event.count("stripped"), 1u) << "the delay no longer strips the unfiltered grasp; "
                                                          "this test no longer shows what the filter is for\n"
                                                       << u.describe();
}

// At 200 Hz one period of delay is 5 ms: the fingertip phases' dampers, computed on the
// delayed velocity, ring up in Extend and the task fails. With servo_damping the hand's
// joint servo closes them without the delay, and the task completes up to three periods.
TEST(AcquireLiftReplace, ServoDampingCarriesThe200HzTaskThroughThreePeriodsOfDelay) {
  auto at = [](int delay, bool servo) {
    std::vector<Override> o = {{"task.control_rate_hz", "200"},
                               {"physics.command_delay_periods", std::to_string(delay)}};
    if (servo)
      for (const char* p : {"ExtendL", "PressL", "HeldL", "ExtendR", "PressR", "HeldR", "Retract"})
        o.push_back({std::string("task.phases.") + p + ".law.servo_damping", "true"});
    return o;
  };
  const RunResult plain = run_task(at(1, false));
  std::printf("200 Hz, one period, damping in tau_ff: %s\n", plain.describe().c_str());
  EXPECT_NE(plain.outcome, Outcome::kSuccess) << "the delay no longer defeats the plain law at 200 Hz; this "
                                                 "test no longer shows what servo_damping is for";
  const RunResult ref = run_task(at(0, true));
  ASSERT_EQ(ref.outcome, Outcome::kSuccess) << ref.describe();
  for (int d : {1, 3}) {
    const RunResult r = run_task(at(d, true));
    std::printf("200 Hz, %d period(s), servo damping: %s\n", d, r.describe().c_str());
    EXPECT_EQ(r.outcome, Outcome::kSuccess) << r.describe();
    EXPECT_EQ(only(r.entered, kTop), (std::vector<std::string>{"Lift", "Replace", "Retract"})) << r.describe();
    EXPECT_EQ(r.commits_of_event.count("stripped"), 0u) << r.describe();
    EXPECT_GT(r.max_lift_m, 0.02);
  }
}

// The Figure 5 bounds: no loss of contact once the object has touched the table, and the
// object/world force's ripple about its moving average (TransitionMeasures) under 0.3 N.
// The scene before (the weight carried by the hand through the impact at 1.5 cm/s) lifted
// off for 42 ms and rang with a ripple of 1.6 N.
constexpr double kMaxRippleN = 0.3;

void show(const char* label, const RunResult& r) {
  std::printf("%-14s alert %.4f commit %.4f startup end %.4f | contact %.4f at %.4f m/s, latency %.4f s, "
              "impact %.3f N, peak %.3f N, overshoot %.1f%%, settled %.4f s after commit, final %.3f N, "
              "%g contact losses (longest %.4f s), ripple %.3f N\n",
              label, r.transition.alert_t, r.transition.commit_t, r.transition.startup_end_t, r.measures.contact_t,
              r.measures.contact_speed_m_per_s, r.measures.commit_latency_s, r.measures.impact_force_n,
              r.measures.peak_force_n, 100.0 * r.measures.overshoot, r.measures.settling_time_s,
              r.measures.final_force_n, r.measures.contact_losses, r.measures.longest_contact_loss_s,
              r.measures.force_ripple_n);
}

TEST(AcquireLiftReplace, Figure5TransitionWithAndWithoutTheAlert) {
  const RunResult with = run_task();
  const RunResult without = run_task({{"task.phases.Lower.alerts", "{}"}});
  show("with alert", with);
  show("without alert", without);
  ASSERT_EQ(with.outcome, Outcome::kSuccess) << with.describe();
  ASSERT_EQ(without.outcome, Outcome::kSuccess) << without.describe();
  // with the alert: slowed before contact, committed at it (Figure 4's detector feels the
  // impact within a few ticks), startup ended after the commit
  EXPECT_LT(with.transition.alert_t, with.measures.contact_t - 0.3);
  EXPECT_GE(with.transition.commit_t, with.measures.contact_t);
  EXPECT_LE(with.measures.commit_latency_s, 0.005);
  EXPECT_GT(with.transition.startup_end_t, with.transition.commit_t);
  // the alert has acted before contact: the object meets the table at most half as fast
  EXPECT_LT(with.measures.contact_speed_m_per_s, 0.005);
  EXPECT_GT(without.measures.contact_speed_m_per_s, 0.03);
  EXPECT_LE(with.measures.contact_speed_m_per_s, 0.5 * without.measures.contact_speed_m_per_s);
  // the goals: no bounce, little ringing, the force at 2 N
  EXPECT_EQ(with.measures.contact_losses, 0.0);
  EXPECT_EQ(with.measures.longest_contact_loss_s, 0.0);
  EXPECT_LT(with.measures.force_ripple_n, kMaxRippleN);
  EXPECT_LT(with.measures.overshoot, 0.05);
  EXPECT_LT(with.measures.settling_time_s, 0.3);
  EXPECT_NEAR(with.measures.final_force_n, 2.0, 0.05);
  EXPECT_LT(with.measures.impact_force_n, 0.5 * without.measures.impact_force_n);
  EXPECT_LT(with.measures.peak_force_n, 0.5 * without.measures.peak_force_n);
  EXPECT_LT(with.measures.force_ripple_n, 0.5 * without.measures.force_ripple_n);
}

// The table contact is Figure 4's detector (skin-acceleration energy, normal-force energy)
// where the table is expected: the contact terms alone reach neither threshold. With the
// proximity term moved where the grasp never goes, the cube lands, nothing commits, and
// Lower times out into the task's failure (the hand relaxes): a table met far from where
// the cube was taken is not taken for the table.
TEST(AcquireLiftReplace, TheTableContactNeedsItsProximityTerm) {
  const RunResult r =
      run_task({{"task.events.object_world_contact.sensor.grasp_height.cdf", "{type: ramp, from: -0.2, to: -0.21}"}});
  show("no proximity", r);
  EXPECT_EQ(r.task_outcome, "failure") << r.describe();
  EXPECT_EQ(r.commits_of_event.count("object_world_contact"), 0u) << r.describe();
  EXPECT_EQ(r.alert_t.count("object_world_contact"), 0u) << r.describe();
  EXPECT_EQ(r.commits_of_event.at("timeout"), 1) << r.describe();
  EXPECT_NE(std::find(r.commits.begin(), r.commits.end(), "Lower -(timeout)-> [failure]"), r.commits.end())
      << r.describe();
  EXPECT_NEAR(r.final_object_z, 0.02, 0.002) << "the cube is on the table";
}

// A remote loop's stalled plant (docs/hil.md): the world stops for 15 ms in mid air while
// the controller runs on with the last frame, then the hand catches up with the setpoint
// in one jolt. The skin feels it as a landing (its energy passes the detector's band) and
// the normal force stays quiet; without the table's proximity the event neither alerts nor
// commits, and the cube is placed as in the default run. Scored against the weights that
// let the contact terms commit alone (skin 2, force 2, proximity 1; 0.5 / 0.8; the skin band
// from 0.05), the same
// stall commits the table contact in mid air: the test tells the two apart.
TEST(AcquireLiftReplace, APlantStallInMidAirIsNotTheTable) {
  SimulationOptions stall;
  constexpr int kStallTicks = 15;  // 15 ms at the scene's 1 kHz
  stall.plant_stalls.push_back({3.05, kStallTicks});  // 0.22 s into Lower, 20 mm above the table
  const RunResult r = run_task({}, 0, stall);
  show("stall", r);
  ASSERT_FALSE(r.skin_energy.empty());
  double jolt = 0.0;
  for (std::size_t i = 0; i < r.skin_energy.size(); ++i)
    if (r.skin_energy_t[i] > 3.05 && r.skin_energy_t[i] < 3.25) jolt = std::max(jolt, r.skin_energy[i]);
  std::printf("skin energy after the stall: %.3f (m/s^2)^2\n", jolt);
  EXPECT_GT(jolt, 0.3) << "the stall's jolt lies in the detector's skin band";
  ASSERT_EQ(r.outcome, Outcome::kSuccess) << r.describe();
  EXPECT_EQ(r.commits_of_event.at("object_world_contact"), 1) << r.describe();
  // on the task's clock, which runs ahead of the world's by the stall
  EXPECT_NEAR(r.task_lead_s, kStallTicks / 1000.0, 1e-9);
  EXPECT_GE(r.transition.commit_t, r.measures.contact_t - 1e-9);
  EXPECT_LE(r.transition.commit_t - r.measures.contact_t, 0.005);
  EXPECT_GT(r.alert_t.at("object_world_contact"), 3.25) << "no alert at the jolt";
  // placed as in the default run
  EXPECT_EQ(r.measures.contact_losses, 0);
  EXPECT_LT(r.measures.force_ripple_n, kMaxRippleN);
  EXPECT_NEAR(r.measures.final_force_n, 2.0, 0.05);

  const RunResult old = run_task({{"task.events.object_world_contact.preparatory", "0.5"},
                                  {"task.events.object_world_contact.commitment", "0.8"},
                                  {"task.events.object_world_contact.sensor.skin_energy.weight", "2"},
                                  {"task.events.object_world_contact.sensor.grasp_height.weight", "1"},
                                  {"task.events.object_world_contact.sensor.skin_energy.cdf",
                                   "{type: trapezoid, points: [0.05, 0.1, 300, 380]}"}},
                                 0, stall);
  show("stall, contact terms alone commit", old);
  ASSERT_EQ(old.commits_of_event.count("object_world_contact"), 1u) << old.describe();
  EXPECT_LT(old.transition.commit_t, 3.3) << old.describe();
}

// The alerts come early enough to act: each contact event's proximity term raises its
// confidence past the preparatory threshold before the contact, so the fingertips
// (Acquire) and the object (Replace) meet what they touch slowed; with the alerts removed
// they arrive at the trajectory's speed. Speeds are ground truth on the tick before the
// true contact.
TEST(AcquireLiftReplace, AlertsSlowTheFingertipsAndTheObjectBeforeTheyTouch) {
  const RunResult with = run_task();
  const RunResult without = run_task({{"task.phases.ExtendL.alerts", "{}"},
                                      {"task.phases.ExtendR.alerts", "{}"},
                                      {"task.phases.Lower.alerts", "{}"}});
  ASSERT_EQ(with.outcome, Outcome::kSuccess) << with.describe();
  ASSERT_EQ(without.outcome, Outcome::kSuccess) << without.describe();
  for (std::size_t f = 0; f < with.tip_contact_t.size(); ++f) {
    std::printf("finger %zu: contact %.4f s at %.4f m/s with its alert, %.4f s at %.4f m/s without\n", f,
                with.tip_contact_t[f], with.tip_contact_speed_m_per_s[f], without.tip_contact_t[f],
                without.tip_contact_speed_m_per_s[f]);
    ASSERT_FALSE(std::isnan(with.tip_contact_t[f]));
    ASSERT_FALSE(std::isnan(without.tip_contact_t[f]));
    EXPECT_GT(without.tip_contact_speed_m_per_s[f], 0.03);
    EXPECT_LE(with.tip_contact_speed_m_per_s[f], 0.5 * without.tip_contact_speed_m_per_s[f]);
  }
  for (const char* ev : {"contact_left", "contact_right"}) {
    const double alert = with.alert_t.count(ev) ? with.alert_t.at(ev) : std::nan("");
    const std::size_t f = std::string(ev) == "contact_left" ? 0 : 1;
    std::printf("%s: alert %.4f s, true contact %.4f s\n", ev, alert, with.tip_contact_t[f]);
    EXPECT_LT(alert, with.tip_contact_t[f] - 0.2) << ev;
  }
  std::printf("object: contact at %.4f m/s with the alert, %.4f m/s without\n", with.measures.contact_speed_m_per_s,
              without.measures.contact_speed_m_per_s);
  EXPECT_LE(with.measures.contact_speed_m_per_s, 0.5 * without.measures.contact_speed_m_per_s);
}

// No alert in vain: in the default run every alert is followed by the commit of its event
// out of the phase it alerted in (no proximity alert where nothing is then touched).
TEST(AcquireLiftReplace, EveryAlertOfTheDefaultRunIsFollowedByItsCommit) {
  const RunResult r = run_task();
  ASSERT_EQ(r.outcome, Outcome::kSuccess) << r.describe();
  EXPECT_EQ(r.alerts, 3) << r.describe();  // contact_left, contact_right, object_world_contact
  EXPECT_TRUE(r.alerts_without_commit.empty()) << [&] {
    std::string s;
    for (const std::string& a : r.alerts_without_commit) s += "\n  " + a;
    return s;
  }();
}

// Seeded variants: object position +-10 mm, mass 50-150 g, friction 0.5-1.0, sensor noise
// x0.5-2; at least 98 of 100 succeed. Figure 5 over the variants: with the orientation of
// the tip-to-tip line held in Lift and Lower, a cube grasped off the fingers' centre no
// longer turns in the hand's plane and lands on an edge before the alert has slowed it;
// at most kMaxBouncingVariants of 100 lose contact after the first contact (5 do, four of
// them cubes of 138-148 g that met the table before the alert had slowed them; 49 did with
// the orientation free, 97 with the weight carried through a 1.5 cm/s impact). The
// ringing is not yet the default run's: the rotation about the tip-to-tip line, which two
// fingers cannot control, still creeps by up to ~1.5 degrees while the cube is carried;
// it lands on an edge at the approach speed and turns flat under the press. The median
// ripple stays under kMaxMedianVariantRippleN (2.73 N measured; 3.1 N with the
// orientation free).
constexpr int kMaxBouncingVariants = 7;
constexpr double kMaxMedianVariantRippleN = 3.0;

TEST(AcquireLiftReplace, HundredSeededVariantsSucceed) {
  constexpr int kVariants = 100;
  struct Variant {
    std::vector<Override> overrides;
    std::uint64_t seed;
    std::string text;
  };
  std::vector<Variant> variants;
  std::mt19937_64 rng(20261216);
  std::uniform_real_distribution<double> pos(-0.01, 0.01), mass(0.05, 0.15), mu(0.5, 1.0), noise(0.5, 2.0);
  for (int i = 0; i < kVariants; ++i) {
    const double x = pos(rng), y = pos(rng), m = mass(rng), f = mu(rng), n = noise(rng);
    char buf[256];
    std::snprintf(buf, sizeof buf, "x %+.4f y %+.4f mass %.3f friction %.2f noise x%.2f", x, y, m, f, n);
    Variant v;
    v.text = buf;
    v.seed = 1000 + static_cast<std::uint64_t>(i);
    v.overrides = {{"objects.object.pose.position", "[" + std::to_string(x) + ", " + std::to_string(y) + ", 0.02]"},
                   {"objects.object.mass", std::to_string(m)},
                   {"objects.object.friction", std::to_string(f)},
                   {"sensors.tip_force.noise", std::to_string(0.005 * n)},
                   {"sensors.encoder.noise", std::to_string(1e-5 * n)},
                   {"sensors.joint_torque.noise", std::to_string(0.001 * n)}};
    variants.push_back(std::move(v));
  }
  std::atomic<int> next{0};
  std::mutex mu_out;
  std::vector<std::string> failures, bounces;
  std::vector<double> ripples;
  int successes = 0, bouncing = 0;
  double max_ripple = 0.0, max_contact_speed = 0.0;
  auto worker = [&]() {
    for (int i = next++; i < kVariants; i = next++) {
      const RunResult r = run_task(variants[static_cast<std::size_t>(i)].overrides, variants[static_cast<std::size_t>(i)].seed);
      std::lock_guard<std::mutex> lock(mu_out);
      if (r.outcome == Outcome::kSuccess) {
        ++successes;
        const record::TransitionMeasures& m = r.measures;
        max_ripple = std::max(max_ripple, m.force_ripple_n);
        max_contact_speed = std::max(max_contact_speed, m.contact_speed_m_per_s);
        ripples.push_back(m.force_ripple_n);
        if (m.contact_losses != 0.0) ++bouncing;
        if (!(m.contact_losses == 0.0 && m.force_ripple_n < kMaxRippleN)) {
          char buf[224];
          std::snprintf(buf, sizeof buf,
                        ": %g contact losses (longest %.4f s), ripple %.3f N; contact at %.4f m/s, %.3f s after the "
                        "alert",
                        m.contact_losses, m.longest_contact_loss_s, m.force_ripple_n, m.contact_speed_m_per_s,
                        m.contact_t - r.transition.alert_t);
          bounces.push_back("variant " + std::to_string(i) + " (" + variants[static_cast<std::size_t>(i)].text + ")" +
                            buf);
        }
      } else {
        failures.push_back("variant " + std::to_string(i) + " (" + variants[static_cast<std::size_t>(i)].text + "): " +
                           r.describe());
      }
    }
  };
  std::thread a(worker), b(worker);
  a.join();
  b.join();
  std::sort(ripples.begin(), ripples.end());
  const double median_ripple = ripples.empty() ? std::nan("") : ripples[ripples.size() / 2];
  std::printf("%d of %d variants succeeded; Figure 5: %d lost contact, %zu bounced or rang over %.1f N; ripple "
              "median %.3f N, largest %.3f N; fastest contact %.4f m/s\n",
              successes, kVariants, bouncing, bounces.size(), kMaxRippleN, median_ripple, max_ripple,
              max_contact_speed);
  for (const std::string& f : failures) std::printf("FAILED %s\n", f.c_str());
  for (const std::string& v : bounces) std::printf("BOUNCED %s\n", v.c_str());
  EXPECT_GE(successes, 98);
  EXPECT_LE(bouncing, kMaxBouncingVariants);
  EXPECT_LT(median_ripple, kMaxMedianVariantRippleN);
}

}  // namespace
}  // namespace dexphase::sim

// The Acquire / Lift / Replace / Retract task of the paper's Figure 1
// (scenes/acquire_lift_replace.yaml) in the Bullet world: the default run and its phase
// sequence, the timeout branch, a strip from the grasp, seeded variants, and the Figure 5
// transition with and without its alert action.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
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
  std::string describe() const {
    std::string s = task_outcome + " at " + std::to_string(end_t) + " s:";
    for (const std::string& c : commits) s += "\n  " + c;
    return s;
  }
};

RunResult run_task(const std::vector<Override>& overrides = {}, std::uint64_t seed = 0) {
  control::LoadedScene scene = load_scene(kScene, overrides);
  RunResult r;
  if (!scene.ok()) return r;
  if (seed != 0) scene.spec.physics.seed = seed;
  Simulation sim(scene);
  const double z0 = scene.spec.objects[0].pose.position.z();
  std::vector<double> t, force, speed;
  const std::size_t ticks = static_cast<std::size_t>(sim.duration_s() * scene.spec.task.control_rate_hz) + 2;
  t.reserve(ticks);
  force.reserve(ticks);
  speed.reserve(ticks);
  sim.on_tick([&](const Simulation& s) {
    const GroundTruth& gt = s.ground_truth();
    const ObjectState& o = gt.objects[0];
    r.max_lift_m = std::max(r.max_lift_m, o.X_WO.translation().z() - z0);
    t.push_back(gt.t_s);
    force.push_back(o.world_contact_force_W.norm());
    speed.push_back(o.v_W.norm());
  });
  r.outcome = sim.run();
  r.task_outcome = sim.task_outcome();
  r.end_t = sim.time_s();
  r.duration_s = sim.duration_s();
  const control::Task& task = sim.executive().task();
  auto name = [&](int i) { return i >= 0 ? task.phases()[static_cast<std::size_t>(i)]->name() : std::string("-"); };
  const std::vector<Record>& records = sim.executive().recorder().records();
  for (const Record& rec : records) {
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
// micro-slip and the grasp is stripped as the lift starts).
TEST(AcquireLiftReplace, OnePeriodOfCommandDelayAt400HzKeepsTheChain) {
  const std::vector<Override> at400 = {{"task.control_rate_hz", "400"}};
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

TEST(AcquireLiftReplace, Figure5TransitionWithAndWithoutTheAlert) {
  const RunResult with = run_task();
  const RunResult without = run_task({{"task.phases.Lower.alerts", "{}"}});
  auto show = [](const char* label, const RunResult& r) {
    std::printf("%-14s alert %.4f commit %.4f startup end %.4f | contact %.4f at %.4f m/s, latency %.4f s, "
                "impact %.3f N, peak %.3f N, overshoot %.1f%%, settled %.4f s after commit, final %.3f N\n",
                label, r.transition.alert_t, r.transition.commit_t, r.transition.startup_end_t, r.measures.contact_t,
                r.measures.contact_speed_m_per_s, r.measures.commit_latency_s, r.measures.impact_force_n,
                r.measures.peak_force_n, 100.0 * r.measures.overshoot, r.measures.settling_time_s,
                r.measures.final_force_n);
  };
  show("with alert", with);
  show("without alert", without);
  ASSERT_EQ(with.outcome, Outcome::kSuccess) << with.describe();
  ASSERT_EQ(without.outcome, Outcome::kSuccess) << without.describe();
  // with the alert: slowed before contact, committed after it, startup ended after the commit
  EXPECT_LT(with.transition.alert_t, with.measures.contact_t);
  EXPECT_GE(with.transition.commit_t, with.measures.contact_t);
  EXPECT_GT(with.transition.startup_end_t, with.transition.commit_t);
  EXPECT_LT(with.measures.contact_speed_m_per_s, 0.02);
  EXPECT_GT(without.measures.contact_speed_m_per_s, 0.03);
  // the goals
  EXPECT_LT(with.measures.overshoot, 0.10);
  EXPECT_LT(with.measures.settling_time_s, 0.3);
  EXPECT_NEAR(with.measures.final_force_n, 2.0, 0.1);
  EXPECT_LT(with.measures.impact_force_n, 0.5 * without.measures.impact_force_n);
  EXPECT_LT(with.measures.peak_force_n, 0.5 * without.measures.peak_force_n);
}

// Seeded variants: object position +-10 mm, mass 50-150 g, friction 0.5-1.0, sensor noise
// x0.5-2; at least 98 of 100 succeed.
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
  std::vector<std::string> failures;
  int successes = 0;
  auto worker = [&]() {
    for (int i = next++; i < kVariants; i = next++) {
      const RunResult r = run_task(variants[static_cast<std::size_t>(i)].overrides, variants[static_cast<std::size_t>(i)].seed);
      std::lock_guard<std::mutex> lock(mu_out);
      if (r.outcome == Outcome::kSuccess) {
        ++successes;
      } else {
        failures.push_back("variant " + std::to_string(i) + " (" + variants[static_cast<std::size_t>(i)].text + "): " +
                           r.describe());
      }
    }
  };
  std::thread a(worker), b(worker);
  a.join();
  b.join();
  std::printf("%d of %d variants succeeded\n", successes, kVariants);
  for (const std::string& f : failures) std::printf("FAILED %s\n", f.c_str());
  EXPECT_GE(successes, 98);
}

}  // namespace
}  // namespace dexphase::sim

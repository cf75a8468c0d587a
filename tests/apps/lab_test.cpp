// apps/lab without the command line: the Figure 4 experiment's statistics (results.json's
// runs, the confusion matrix, the latency statistics) and its ground-truth onsets.
#include <gtest/gtest.h>

#include <cmath>

#include "lab/experiment.hpp"

namespace dexphase::apps::experiment {
namespace {

RunResult result(const std::string& event, const std::string& committed, double true_t, double commit_t,
                 bool ok = true) {
  RunResult r;
  r.spec = RunSpec{event, 0.02, "hard", 1};
  r.ok = ok;
  r.committed = committed;
  r.true_t = true_t;
  r.commit_sim_t = commit_t;
  return r;
}

TEST(LabStats, LatencyStatistics) {
  const nlohmann::json s = stats({0.004, 0.001, 0.003, 0.002});
  EXPECT_EQ(s["n"].get<int>(), 4);
  EXPECT_DOUBLE_EQ(s["median"].get<double>(), 0.0025);  // the mean of the middle two
  EXPECT_DOUBLE_EQ(s["mean"].get<double>(), 0.0025);
  EXPECT_DOUBLE_EQ(s["min"].get<double>(), 0.001);
  EXPECT_DOUBLE_EQ(s["max"].get<double>(), 0.004);
  EXPECT_DOUBLE_EQ(stats({0.3, 0.1, 0.2})["median"].get<double>(), 0.2);
  const nlohmann::json empty = stats({});
  EXPECT_EQ(empty["n"].get<int>(), 0);
  EXPECT_TRUE(empty["median"].is_null());
  EXPECT_TRUE(empty["max"].is_null());
}

TEST(LabStats, ConfusionCountsCommitsAndLatenciesOfTheCorrectOnes) {
  const std::vector<RunResult> runs = {
      result("object_slip", "object_slip", 1.000, 1.012),
      result("object_slip", "object_slip", 2.000, 2.020),
      result("object_slip", "link_collision", 3.000, 3.005),  // wrong: no latency counted
      result("object_slip", "", 4.000, std::nan("")),        // missed
      result("none", "", 5.000, std::nan("")),
  };
  const Tally t = tally(runs);
  EXPECT_EQ(t.count("object_slip", "object_slip"), 2);
  EXPECT_EQ(t.count("object_slip", "link_collision"), 1);
  EXPECT_EQ(t.count("object_slip", kNone), 1);
  EXPECT_EQ(t.count("link_collision", "object_slip"), 0);
  ASSERT_EQ(t.latencies.at("object_slip").size(), 2u);

  const nlohmann::json c = confusion_json(t, {"object_slip", "link_collision", kNone});
  EXPECT_EQ(c["object_slip"]["runs"].get<int>(), 4);
  EXPECT_EQ(c["object_slip"]["correct"].get<int>(), 2);
  EXPECT_EQ(c["object_slip"]["committed"]["link_collision"].get<int>(), 1);
  EXPECT_EQ(c["object_slip"]["committed"]["none"].get<int>(), 1);
  EXPECT_NEAR(c["object_slip"]["latency_s"]["mean"].get<double>(), 0.016, 1e-12);
  EXPECT_EQ(c["link_collision"]["runs"].get<int>(), 0);
  EXPECT_EQ(c["link_collision"]["latency_s"]["n"].get<int>(), 0);
  EXPECT_EQ(c["none"]["correct"].get<int>(), 1);
  EXPECT_FALSE(c["none"].contains("latency_s"));
}

TEST(LabStats, RunJsonWindowAndLatency) {
  const nlohmann::json j = run_json(result("object_slip", "object_slip", 1.0, 1.012));
  EXPECT_NEAR(j["latency_s"].get<double>(), 0.012, 1e-12);
  EXPECT_NEAR(j["commit_t"].get<double>(), kLead + 0.012, 1e-12);  // from the window's start
  const nlohmann::json missed = run_json(result("object_slip", "", 1.0, std::nan("")));
  EXPECT_TRUE(missed["committed"].is_null());
  EXPECT_TRUE(missed["latency_s"].is_null());
  const nlohmann::json failed = run_json(result("object_slip", "object_slip", 1.0, 1.01, false));
  EXPECT_TRUE(failed["latency_s"].is_null());
  EXPECT_FALSE(failed["ok"].get<bool>());
}

TEST(LabTruth, FirstSubstepThatShowsTheEvent) {
  sim::GroundTruth gt;
  for (int i = 0; i < 4; ++i) {
    sim::SubstepTruth s;
    s.t_s = 0.25 * (i + 1);
    s.object_world_contact = i >= 2;
    s.link_world_contact = i == 3;
    s.max_slip_m_per_s = i == 0 ? 0.01 : (i == 2 ? kSlipOnset : 0.0);
    gt.substeps.push_back(s);
  }
  EXPECT_DOUBLE_EQ(truth_onset("object_world_contact", gt, 0.0), 0.75);
  EXPECT_DOUBLE_EQ(truth_onset("link_collision", gt, 0.0), 1.0);
  // the slip before the pull does not count
  EXPECT_DOUBLE_EQ(truth_onset("object_slip", gt, 0.3), 0.75);
  EXPECT_DOUBLE_EQ(truth_onset("object_slip", gt, 0.0), 0.25);
  EXPECT_TRUE(std::isnan(truth_onset("object_slip", gt, 0.8)));
  EXPECT_TRUE(std::isnan(truth_onset("mechanical_disturbance", gt, 0.0)));
}

TEST(LabDesign, OverridesOfARun) {
  Figure4Args args;
  args.sets = {"duration_s=3"};
  const std::vector<control::Override> o = base_overrides(args, RunSpec{"object_slip", 0.05, "soft", 3});
  ASSERT_EQ(o.size(), 4u);
  EXPECT_EQ(o[0].path, "duration_s");
  EXPECT_EQ(o[1].path, "task.phases.Carry.trajectory.velocity");
  EXPECT_EQ(o[1].value, "[0.05, 0, 0]");
  EXPECT_EQ(o[2].path, "objects.object.contact");
  EXPECT_EQ(o[3].value, "3");
  EXPECT_EQ((RunSpec{"object_slip", 0.05, "soft", 3}.id()), "object_slip_soft_0.05_s3");
}

}  // namespace
}  // namespace dexphase::apps::experiment

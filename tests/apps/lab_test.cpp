// apps/lab without the command line: the Figure 4 experiment's statistics (results.json's
// runs, the confusion matrix, the latency statistics), its ground-truth onsets, and the
// matrix: its thresholds, its runs and results.json; what `dexphase plot` checks before
// it draws a run's transition.
#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "lab/experiment.hpp"
#include "lab/plot_figures.hpp"

namespace dexphase::apps::experiment {
namespace {

RunResult result(const std::string& event, const std::string& committed, double true_t, double commit_t,
                 bool ok = true) {
  RunResult r;
  r.spec = RunSpec{event, 0.02, "hard", 1, ""};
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
  const std::vector<control::Override> o = base_overrides(args, RunSpec{"object_slip", 0.05, "soft", 3, ""});
  ASSERT_EQ(o.size(), 6u);
  // the world model (unknown by default) of the wall and the post, before the user's --set
  EXPECT_EQ(o[0].path, "obstacles.wall.model");
  EXPECT_EQ(o[0].value, "unknown");
  EXPECT_EQ(o[1].path, "obstacles.post.model");
  EXPECT_EQ(o[2].path, "duration_s");
  EXPECT_EQ(o[3].path, "task.phases.Carry.trajectory.velocity");
  EXPECT_EQ(o[3].value, "[0.05, 0, 0]");
  EXPECT_EQ(o[4].path, "objects.object.contact");
  EXPECT_EQ(o[5].value, "3");
  EXPECT_EQ((RunSpec{"object_slip", 0.05, "soft", 3, ""}.id()), "object_slip_soft_0.05_s3");
  EXPECT_EQ((RunSpec{"object_slip", 0.05, "soft", 3, "smooth"}.id()), "object_slip-smooth_soft_0.05_s3");
  args.world_model = "offset:0.002,0,-0.001";
  EXPECT_EQ(base_overrides(args, RunSpec{"none", 0.05, "hard", 1, ""})[0].value, "{offset: [0.002, 0, -0.001]}");
  EXPECT_FALSE(world_model_yaml("offset:0.002,0"));
  EXPECT_FALSE(world_model_yaml("offset:0,nan,0"));
  EXPECT_FALSE(world_model_yaml("maybe"));
  EXPECT_EQ(*world_model_yaml("known"), "known");
}

// --- the matrix ---

const std::string kCarry = std::string(DEXPHASE_SCENES_DIR) + "/event_detection/carry.yaml";

Figure4Args carry_args() {
  Figure4Args args;
  args.scene = kCarry;
  return args;
}

TEST(LabMatrix, ThresholdsOfTheCarryScene) {
  std::string error;
  const std::optional<Thresholds> t = load_thresholds(carry_args(), 0.02, "hard", error);
  ASSERT_TRUE(t) << error;
  for (const std::string& e : kEvents) EXPECT_EQ(t->count(e), 1u) << e;
  EXPECT_DOUBLE_EQ(t->at("link_collision").first, 0.8);
  EXPECT_DOUBLE_EQ(t->at("link_collision").second, 0.9);
  EXPECT_DOUBLE_EQ(t->at("object_world_contact").first, 0.8);
  EXPECT_DOUBLE_EQ(t->at("object_slip").first, 0.5);
  EXPECT_DOUBLE_EQ(t->at("object_slip").second, 0.9);
}

TEST(LabMatrix, ATaskWithoutOneOfTheEventsIsRefused) {
  // the carry scene with its object_slip event (and the exit on it) renamed, in a temporary file
  std::ifstream in(kCarry);
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  for (std::size_t at = yaml.find("object_slip"); at != std::string::npos; at = yaml.find("object_slip", at + 1))
    yaml.replace(at, 11, "object_slide");
  const std::string hands = "../hands/";  // the copy lives elsewhere: the hand's file by its full path
  yaml.replace(yaml.find(hands), hands.size(), std::string(DEXPHASE_SCENES_DIR) + "/hands/");
  const std::string file = (std::filesystem::temp_directory_path() /
                            ("dexphase_lab_test_" + std::to_string(::getpid()) + "_carry.yaml")).string();
  std::ofstream(file) << yaml;
  Figure4Args args;
  args.scene = file;
  std::string error;
  EXPECT_FALSE(load_thresholds(args, 0.02, "hard", error));
  std::filesystem::remove(file);
  EXPECT_EQ(error, "dexphase experiment figure4: error: " + file + ": the task has no event `object_slip`\n");
}

TEST(LabMatrix, ResultsJsonHoldsTheMatrixItsRunsAndTheConfusion) {
  Figure4Args args = carry_args();
  args.seeds = 1;
  Matrix m;
  m.cases = {"object_slip", "link_collision", kNone};
  m.speeds = {0.02, 0.05};
  m.objects = {"hard"};
  for (const std::string& e : kEvents) m.thresholds[e] = {0.5, 0.9};
  m.thresholds["link_collision"] = {0.4, 0.6};
  const std::vector<RunResult> runs = {
      result("object_slip", "object_slip", 1.000, 1.012),
      result("link_collision", "object_slip", 2.000, 2.004),
      result("none", "", 3.000, std::nan("")),
  };
  const nlohmann::json j = results_json(args, m, runs, 12.5, false);
  EXPECT_EQ(j["experiment"], "figure4");
  EXPECT_EQ(j["outcome"], "complete");
  EXPECT_EQ(j["scene"], kCarry);
  EXPECT_EQ(j["events"].size(), kEvents.size());
  EXPECT_EQ(j["speeds_m_per_s"], nlohmann::json({0.02, 0.05}));
  EXPECT_EQ(j["objects"], nlohmann::json({"hard"}));
  EXPECT_EQ(j["seeds"], 1);
  EXPECT_DOUBLE_EQ(j["window"]["event_at_s"].get<double>(), kLead);
  EXPECT_DOUBLE_EQ(j["window"]["length_s"].get<double>(), kLead + kTail);
  EXPECT_DOUBLE_EQ(j["thresholds"]["link_collision"]["commitment"].get<double>(), 0.6);
  EXPECT_DOUBLE_EQ(j["thresholds"]["object_slip"]["preparatory"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["wall_time_s"].get<double>(), 12.5);
  ASSERT_EQ(j["runs"].size(), 3u);
  EXPECT_NEAR(j["runs"][0]["latency_s"].get<double>(), 0.012, 1e-12);
  EXPECT_EQ(j["confusion"]["object_slip"]["correct"], 1);
  EXPECT_EQ(j["confusion"]["link_collision"]["correct"], 0);
  EXPECT_EQ(j["confusion"]["link_collision"]["committed"]["object_slip"], 1);
  EXPECT_EQ(j["confusion"]["none"]["correct"], 1);
  EXPECT_FALSE(j["confusion"].contains("object_world_contact"));  // not a case of this matrix
  EXPECT_EQ(results_json(args, m, runs, 1.0, true)["outcome"], "interrupted");
}

TEST(LabMatrix, EveryCaseOnceInOrderAndNothingOnceStopped) {
  Figure4Args args = carry_args();
  args.seeds = 1;
  std::string error;
  const std::optional<CarryStart> start = probe(args, "hard", error);
  ASSERT_TRUE(start) << error;
  Matrix m;
  m.cases = kEvents;
  m.cases.push_back(kNone);
  for (const std::string& e : m.cases) m.runs.push_back({e, ""});
  m.speeds = {0.02};
  m.objects = {"hard"};
  const std::map<std::string, CarryStart> starts = {{"hard", *start}};
  const std::filesystem::path out = std::filesystem::temp_directory_path();  // no signals: nothing written

  std::atomic<bool> stop{true};
  int seen = 0;
  EXPECT_TRUE(run_matrix(args, m, starts, out, stop, [&](const RunResult&) { ++seen; }).empty());
  EXPECT_EQ(seen, 0);

  stop = false;
  std::vector<std::string> order;
  const std::vector<RunResult> results =
      run_matrix(args, m, starts, out, stop, [&](const RunResult& r) { order.push_back(r.spec.id()); });
  ASSERT_EQ(results.size(), m.cases.size());
  ASSERT_EQ(order.size(), m.cases.size());
  for (std::size_t i = 0; i < results.size(); ++i) {
    const RunResult& r = results[i];
    EXPECT_EQ(order[i], r.spec.id());
    EXPECT_EQ(r.spec.event, m.cases[i]);
    EXPECT_TRUE(r.ok) << r.spec.id() << ": " << r.error;
    // the carry scene's thresholds detect every event at 2 cm/s, and nothing when none happens
    EXPECT_EQ(r.committed, r.spec.event == kNone ? "" : r.spec.event) << r.spec.id();
    if (r.spec.event != kNone) {
      EXPECT_GE(r.commit_sim_t, r.true_t) << r.spec.id();
    }
  }
}

// The probe of the carry scene: where the post meets the right finger (the finger's
// outermost point, inside the knuckle's links' radius) and how fast that point moves with
// the object (the grasp's kinematics: slower than the fingertip, which moves with it).
// The event's overrides put the post that point's travel ahead, and let the wall wait
// aside of the fingertips, sliding in to stand still before the carry.
TEST(LabDesign, ThePostWhereTheFingerMeetsItTheWallOutOfTheTipsWay) {
  std::string error;
  const std::optional<CarryStart> c = probe(carry_args(), "hard", error);
  ASSERT_TRUE(c) << error;
  EXPECT_GT(c->post_contact_x, c->knuckle_W.x() + 0.5 * c->link_radius);
  EXPECT_LT(c->post_contact_x, c->knuckle_W.x() + c->link_radius);
  EXPECT_GT(c->post_speed_ratio, 0.4);
  EXPECT_LT(c->post_speed_ratio, 0.9);
  auto load_spec = [&](const std::vector<control::Override>& extra) {
    std::vector<control::Override> o = base_overrides(carry_args(), RunSpec{kNone, 0.02, "hard", 1, ""});
    o.insert(o.end(), extra.begin(), extra.end());
    std::string e;
    std::optional<control::LoadedScene> scene = load(kCarry, o, e);
    EXPECT_TRUE(scene) << e;
    return scene ? scene->spec : control::SceneSpec{};
  };
  const control::SceneSpec base = load_spec({});
  const std::vector<control::Override> post = event_overrides(RunSpec{"link_collision", 0.02, "hard", 1, ""}, *c, base);
  ASSERT_EQ(post.size(), 1u);
  const control::SceneSpec with_post = load_spec(post);
  for (const control::ObstacleSpec& o : with_post.obstacles)
    if (o.name == "post") {
      // near face = the contact point's x plus its travel in the 120 ms to the due time
      EXPECT_NEAR(o.pose.position.x() - 0.5 * o.shape.size_m.x(),
                  c->post_contact_x + c->post_speed_ratio * 0.02 * kEventAfterCarry, 1e-9);
    }
  const std::vector<control::Override> wall =
      event_overrides(RunSpec{"object_world_contact", 0.02, "hard", 1, ""}, *c, base);
  const control::SceneSpec with_wall = load_spec(wall);
  bool seen = false;
  for (const control::ObstacleSpec& o : with_wall.obstacles)
    if (o.name == "wall") {
      seen = true;
      ASSERT_EQ(o.waypoints.size(), 3u);
      EXPECT_EQ(o.waypoints[0].t, 0.0);
      EXPECT_NEAR(o.waypoints[0].position.y() - o.pose.position.y(), kWallAside, 1e-9);  // %.9g in the YAML
      EXPECT_NEAR(o.waypoints[1].t, c->t - kWallInPlace - kWallSlide, 1e-9);
      EXPECT_NEAR(o.waypoints[2].t, c->t - kWallInPlace, 1e-9);
      EXPECT_NEAR((o.waypoints[2].position - o.pose.position).norm(), 0.0, 1e-9);
      // aside by more than the cube's and the wall's half widths together: clear of the hand
      EXPECT_GT(kWallAside, 0.5 * o.shape.size_m.y() + c->object_half_x);
    }
  EXPECT_TRUE(seen);
}

// --- what `dexphase plot` draws ---

// Free until a contact commit at 0.3 s (alert at 0.1) into Contact, whose startup ends at
// 0.4; the object `object` in the ground truth.
record::Run free_to_contact() {
  record::Run run;
  run.signals = record::Signals::parse(
      "t,phase,gt_object.object.z,gt_object.object.vz\n0,1,0.05,0\n0.2,1,0.04,-0.1\n0.4,2,0.02,0\n", "signals.csv");
  run.has_events = true;
  run.records = {{"alert", 0.1, "contact", 0.6, "Free", ""},
                 {"commit", 0.3, "contact", 0.95, "Free", "Contact"},
                 {"startup_end", 0.4, "", std::nan(""), "Contact", ""}};
  return run;
}

TEST(LabPlot, TheTransitionOfAnObjectOrWhyNone) {
  const record::Run run = free_to_contact();
  const TransitionChoice drawn = choose_transition(run, "RUN", "object", "");
  ASSERT_TRUE(drawn.transition);
  EXPECT_EQ(drawn.transition->phase, "Contact");
  EXPECT_EQ(drawn.transition->event, "contact");
  EXPECT_DOUBLE_EQ(drawn.transition->alert_t.value_or(-1), 0.1);
  EXPECT_DOUBLE_EQ(drawn.transition->commit_t.value_or(-1), 0.3);
  EXPECT_DOUBLE_EQ(drawn.transition->startup_end_t.value_or(-1), 0.4);
  EXPECT_EQ(drawn.skipped, "");
  EXPECT_FALSE(drawn.no_object);

  const TransitionChoice cube = choose_transition(run, "RUN", "cube", "");
  EXPECT_FALSE(cube.transition);
  EXPECT_TRUE(cube.no_object);
  EXPECT_EQ(cube.skipped, "no object `cube` in RUN/signals.csv (no gt_object.cube.z column; objects: object)");

  const TransitionChoice elsewhere = choose_transition(run, "RUN", "object", "Elsewhere");
  EXPECT_FALSE(elsewhere.transition);
  EXPECT_FALSE(elsewhere.no_object);
  EXPECT_EQ(elsewhere.skipped, "the run has no commit into Elsewhere");

  record::Run quiet = free_to_contact();
  quiet.records.clear();
  const TransitionChoice none = choose_transition(quiet, "RUN", "object", "");
  EXPECT_FALSE(none.transition);
  EXPECT_EQ(none.skipped, "the run has no transition (no alert followed by a startup end, no figure5.* metrics)");
}

TEST(LabPlot, TheTransitionFigureSaysWhetherTheObjectBounced) {
  record::Run run = free_to_contact();
  EXPECT_EQ(bounce_text(run), "");
  run.summary.metrics = {{"figure5.contact_losses", 0.0}, {"figure5.force_ripple_n", 0.1777}};
  EXPECT_EQ(bounce_text(run), "no contact loss, ripple 0.178 N");
  run.summary.metrics = {{"figure5.contact_losses", 2.0},
                         {"figure5.longest_contact_loss_s", 0.028},
                         {"figure5.force_ripple_n", 3.5012}};
  EXPECT_EQ(bounce_text(run), "2 contact losses (longest 0.028 s), ripple 3.501 N");
  const TransitionChoice drawn = choose_transition(run, "RUN", "object", "");
  ASSERT_TRUE(drawn.transition);
  const Figure f = transition_figure(run, *drawn.transition, "object", "RUN/transition.png", 800);
  EXPECT_NE(f.description.find("; 2 contact losses (longest 0.028 s), ripple 3.501 N"), std::string::npos)
      << f.description;
}

TEST(LabPlot, ARunFolderIsAnExistingFolder) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("dexphase_lab_test_" + std::to_string(::getpid()) + "_run");
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "signals.csv") << "t\n0\n";
  EXPECT_EQ(not_a_run_dir(dir.string()), "");
  EXPECT_EQ(not_a_run_dir((dir / "signals.csv").string()),
            (dir / "signals.csv").string() +
                ": is a file, not a run folder (give the folder that holds signals.csv, summary.json, events.jsonl)");
  EXPECT_EQ(not_a_run_dir((dir / "nope").string()),
            (dir / "nope").string() + ": does not exist (expected a run folder written by `dexphase run --out`)");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dexphase::apps::experiment

// The run-folder reader (record/include/dexphase/record/run_reader.hpp) on a small hand-written run: columns by
// name, inf/nan, the phase timeline segments, the events' thresholds, the transition of
// Figure 5 from the records or from the figure5.* metrics, and the errors it names files in.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "dexphase/record/run_reader.hpp"
#include "support/temp_root.hpp"

namespace dexphase::record {
namespace {

namespace fs = std::filesystem;

// a fresh folder per test, under one removed when the test process ends
std::string work_dir(const std::string& name) {
  static const dexphase::testing::TempRoot root("dexphase_run_reader");
  return root.fresh(name);
}

void write(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

// Top = [Free, Contact]; Contact's manager Hold runs chains left and right.
// Free until 0.3 s (alert at 0.1), Contact from 0.3 (its startup ends at 0.4), the
// run ends into an outcome at 0.5.
std::string tiny_run(const std::string& name, bool with_metrics = false) {
  const std::string dir = work_dir(name);
  write(dir + "/signals.csv",
        "t,phase,phase.Hold.left,conf.contact,conf.timeout,clearance.min,gt_object.object.z\n"
        "0,1,-1,0,0,inf,0.05\n"
        "0.1,1,-1,0.6,0,inf,0.04\n"
        "0.2,1,-1,0.95,0,-inf,0.03\n"
        "0.3,2,3,0,0,nan,0.02\n"
        "0.4,2,3,0,0,0.001,0.02\n"
        "0.5,-1,4,0,1,1e-3,0.02\n");
  std::string metrics = R"("ticks": 6.0)";
  if (with_metrics) metrics += R"(, "figure5.alert_t": 0.1, "figure5.commit_t": 0.3, "figure5.startup_end_t": null)";
  write(dir + "/summary.json", R"({"outcome": "success", "scene": "tiny", "metrics": {)" + metrics +
                                   R"(}, "phases": ["Top", "Free", "Contact", "L1", "L2"],
      "events": [{"name": "contact", "preparatory": 0.5, "commitment": 0.9},
                 {"name": "timeout", "preparatory": null, "commitment": 0.5}]})");
  write(dir + "/events.jsonl",
        R"({"kind":"alert","t":0.1,"event":"contact","confidence":0.6,"phase":"Free"})"
        "\n"
        R"({"kind":"commit","t":0.3,"event":"contact","confidence":0.95,"phase":"Free","to":"Contact"})"
        "\n"
        R"({"kind":"startup_end","t":0.4,"phase":"Contact"})"
        "\n"
        R"({"kind":"commit","t":0.5,"event":"timeout","confidence":1.0,"phase":"Contact","to":"outcome:success"})"
        "\n");
  return dir;
}

TEST(RunReader, ColumnsByNameWithInfAndNan) {
  const dexphase::record::Run run = read_run(tiny_run("columns"));
  EXPECT_TRUE(run.has_summary);
  EXPECT_TRUE(run.has_events);
  EXPECT_EQ(run.signals.rows(), 6u);
  EXPECT_EQ(run.signals.column("t"), 0);
  EXPECT_EQ(run.signals.column("conf.contact"), 3);
  EXPECT_EQ(run.signals.column("nope"), -1);
  const std::vector<double>& c = run.signals.at("clearance.min");
  EXPECT_EQ(c[0], std::numeric_limits<double>::infinity());
  EXPECT_EQ(c[2], -std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(c[3]));
  EXPECT_DOUBLE_EQ(c[5], 0.001);
  EXPECT_EQ(run.signals.at("conf.contact"), (std::vector<double>{0, 0.6, 0.95, 0, 0, 0}));
  try {
    run.signals.at("nope");
    FAIL() << "no throw";
  } catch (const RunReadError& e) {
    EXPECT_NE(std::string(e.what()).find("signals.csv: no column `nope`"), std::string::npos) << e.what();
  }
  EXPECT_EQ(parse_number("-inf"), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(parse_number("+2.5"), 2.5);
  EXPECT_FALSE(parse_number("1.5x"));
  EXPECT_FALSE(parse_number(""));
}

TEST(RunReader, PhaseTimelineSegments) {
  const dexphase::record::Run run = read_run(tiny_run("segments"));
  EXPECT_EQ(run.phase_columns(), (std::vector<std::string>{"phase", "phase.Hold.left"}));
  EXPECT_EQ(run.phase_segments("phase"),
            (std::vector<PhaseSegment>{{0.0, 0.3, 1}, {0.3, 0.5, 2}, {0.5, 0.5, -1}}));
  EXPECT_EQ(run.phase_segments("phase.Hold.left"),
            (std::vector<PhaseSegment>{{0.0, 0.3, -1}, {0.3, 0.5, 3}, {0.5, 0.5, 4}}));
  EXPECT_EQ(run.phase_name(2), "Contact");
  EXPECT_EQ(run.phase_name(7), "#7");
  EXPECT_EQ(run.phase_name(-1), "");
}

TEST(RunReader, SummaryNamesThresholdsAndMetrics) {
  const dexphase::record::Run run = read_run(tiny_run("summary", true));
  EXPECT_EQ(run.summary.outcome, "success");
  EXPECT_EQ(run.summary.scene, "tiny");
  EXPECT_EQ(run.summary.phases, (std::vector<std::string>{"Top", "Free", "Contact", "L1", "L2"}));
  ASSERT_EQ(run.summary.events.size(), 2u);
  const EventThresholds* contact = run.summary.event("contact");
  ASSERT_NE(contact, nullptr);
  EXPECT_EQ(contact->preparatory, 0.5);
  EXPECT_EQ(contact->commitment, 0.9);
  EXPECT_FALSE(contact->builtin());
  const EventThresholds* timeout = run.summary.event("timeout");
  ASSERT_NE(timeout, nullptr);
  EXPECT_TRUE(timeout->builtin());
  EXPECT_EQ(timeout->commitment, 0.5);
  EXPECT_EQ(run.summary.event("nope"), nullptr);
  EXPECT_EQ(run.summary.metric("ticks"), 6.0);
  EXPECT_FALSE(run.summary.metric("figure5.startup_end_t"));  // null
  EXPECT_FALSE(run.summary.metric("absent"));
  ASSERT_EQ(run.records.size(), 4u);
  EXPECT_EQ(run.records[1].kind, "commit");
  EXPECT_EQ(run.records[1].to, "Contact");
  EXPECT_DOUBLE_EQ(run.records[1].confidence, 0.95);
  EXPECT_TRUE(std::isnan(run.records[2].confidence));
}

TEST(RunReader, TransitionFromTheRecords) {
  const dexphase::record::Run run = read_run(tiny_run("transition"));
  const std::optional<Transition> tr = run.find_transition();
  ASSERT_TRUE(tr);
  EXPECT_EQ(tr->phase, "Contact");
  EXPECT_EQ(tr->event, "contact");
  EXPECT_EQ(tr->alert_t, 0.1);
  EXPECT_EQ(tr->commit_t, 0.3);
  EXPECT_EQ(tr->startup_end_t, 0.4);
  EXPECT_FALSE(tr->from_metrics);
  // a named phase: its last commit, without an alert or a startup end here
  const std::optional<Transition> named = run.find_transition("Free");
  EXPECT_FALSE(named);  // nothing commits into Free
  const std::optional<Transition> into_contact = run.find_transition("Contact");
  ASSERT_TRUE(into_contact);
  EXPECT_EQ(into_contact->commit_t, 0.3);
}

TEST(RunReader, TransitionFromTheMetrics) {
  const dexphase::record::Run run = read_run(tiny_run("metrics", true));
  const std::optional<Transition> tr = run.find_transition();
  ASSERT_TRUE(tr);
  EXPECT_TRUE(tr->from_metrics);
  EXPECT_EQ(tr->alert_t, 0.1);
  EXPECT_EQ(tr->commit_t, 0.3);
  EXPECT_FALSE(tr->startup_end_t);
  EXPECT_EQ(tr->phase, "Contact");  // from the commit record at that time
  // --phase overrides the metrics
  EXPECT_EQ(run.find_transition("Contact")->from_metrics, false);
}

TEST(RunReader, NoTransitionWithoutAnAlert) {
  const std::string dir = tiny_run("no_alert");
  write(dir + "/events.jsonl",
        R"({"kind":"commit","t":0.3,"event":"contact","confidence":0.95,"phase":"Free","to":"Contact"})"
        "\n");
  EXPECT_FALSE(read_run(dir).find_transition());
}

TEST(RunReader, AKilledRunsLastPartialLineIsDroppedAndSummaryIsOptional) {
  const std::string dir = work_dir("killed");
  write(dir + "/signals.csv", "t,phase\n0,1\n0.001,1\n0.002,");
  const dexphase::record::Run run = read_run(dir);
  EXPECT_EQ(run.signals.rows(), 2u);
  EXPECT_FALSE(run.has_summary);
  EXPECT_FALSE(run.has_events);
  EXPECT_EQ(run.phase_name(1), "#1");
}

std::string error_of(const std::string& dir) {
  try {
    read_run(dir);
  } catch (const RunReadError& e) {
    return e.what();
  }
  return "no throw";
}

TEST(RunReader, ErrorsNameTheFileAndLine) {
  const std::string dir = work_dir("errors");
  EXPECT_EQ(error_of(dir + "/absent"), dir + "/absent: no such run directory");
  EXPECT_EQ(error_of(dir), dir + "/signals.csv: not found, nor signals.h5 (is " + dir +
                               " a `dexphase run` folder? A run with `--signals none` has no signals to read)");
  write(dir + "/signals.csv", "t,x\n0,1\n0.1,oops\n");
  EXPECT_EQ(error_of(dir), dir + "/signals.csv:3: column `x`: expected a number, got `oops`");
  write(dir + "/signals.csv", "t,x\n0,1\n0.1\n");
  EXPECT_EQ(error_of(dir), dir + "/signals.csv:3: 1 values, the header has 2 columns");
  write(dir + "/signals.csv", "x,y\n0,1\n");
  EXPECT_EQ(error_of(dir), dir + "/signals.csv:1: no column `t`");
  write(dir + "/signals.csv", "t,x\n0,1\n");
  write(dir + "/events.jsonl", "{\"kind\":\"alert\",\"t\":0.1}\n{nope\n");
  EXPECT_NE(error_of(dir).find(dir + "/events.jsonl:2: not JSON"), std::string::npos) << error_of(dir);
  write(dir + "/events.jsonl", "");
  write(dir + "/summary.json", R"({"phases": [1, 2]})");
  EXPECT_EQ(error_of(dir), dir + "/summary.json: phases: expected a list of names");
}

}  // namespace
}  // namespace dexphase::record

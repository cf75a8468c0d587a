// The paper's Figure 4 experiment as a user runs it: `dexphase experiment figure4` over
// the default matrix (four events, three variants and none, 1-10 cm/s, hard and soft, two
// seeds) with one task file and one set of thresholds, with the wall and the post unknown
// to the controller's world model (the default), known, and known 3 mm off. Every run of
// every case (the default ones, the half-strength strike, the smooth slip, the compliant
// post) commits the right event, no-event runs commit nothing and raise no alert, and each
// case's latency from the true (simulated) event time has a median of at most 10 ms and a
// maximum of at most 25 ms. Also: the output files and bad arguments.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <vector>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kBin = DEXPHASE_BIN;
const std::string kScene = std::string(DEXPHASE_SCENES_DIR) + "/event_detection/carry.yaml";

int run(const std::string& args, const fs::path& log) {
  const std::string cmd = "'" + kBin + "' experiment figure4 --scene '" + kScene + "' " + args + " > '" + log.string() +
                          "' 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// One matrix (the default one, with the world model given) and what it must show: every
// run of every case commits its event within the latency goals, no "none" run commits or
// even alerts.
void check_matrix(const std::string& world_model, const std::string& tag) {
  const fs::path out = fs::path(DEXPHASE_TEST_OUT) / ("figure4_" + tag);
  fs::remove_all(out);
  ASSERT_EQ(run("--world-model " + world_model + " --out '" + out.string() + "'", out.string() + ".log"), 0)
      << slurp(out.string() + ".log");
  std::printf("%s\n", slurp(out.string() + ".log").c_str());
  const json doc = json::parse(std::ifstream(out / "results.json"));
  EXPECT_EQ(doc.at("world_model").get<std::string>(), world_model);
  const json& runs = doc.at("runs");
  // (5 cases + 3 variants) x 4 speeds x 2 objects x 2 seeds
  ASSERT_EQ(runs.size(), 128u);
  std::map<std::string, std::vector<double>> latencies;
  for (const json& r : runs) {
    const std::string event = r.at("event");
    const std::string variant = r.at("variant").is_null() ? "" : r.at("variant").get<std::string>();
    const std::string what = event + (variant.empty() ? "" : "/" + variant) + " " +
                             r.at("object").get<std::string>() + " " +
                             std::to_string(r.at("speed_m_per_s").get<double>()) + " m/s seed " +
                             std::to_string(r.at("seed").get<int>()) + " (" + world_model + ")";
    ASSERT_TRUE(r.at("ok").get<bool>()) << what << ": " << r.value("error", "");
    const std::string committed = r.at("committed").is_null() ? "none" : r.at("committed").get<std::string>();
    if (event == "none") {
      EXPECT_EQ(committed, "none") << what;
      EXPECT_TRUE(r.at("alerts").empty()) << what << " alerted " << r.at("alerts");
      continue;
    }
    ASSERT_EQ(committed, event) << what;
    const double latency = r.at("latency_s");
    // the smooth slip's load may cross its band within the tick before the slip reaches
    // the onset speed (2 mm/s): up to one tick early
    EXPECT_GE(latency, variant == "smooth" ? -0.001 : 0.0) << what;
    EXPECT_LE(latency, 0.025) << what;
    latencies[event + (variant.empty() ? "" : "/" + variant)].push_back(latency);
    // the window: the event 50 ms after its start
    EXPECT_NEAR(r.at("commit_t").get<double>(), 0.05 + latency, 1e-9) << what;
  }
  for (const char* e : {"object_world_contact", "link_collision", "mechanical_disturbance", "object_slip",
                        "mechanical_disturbance/weak", "object_slip/smooth", "link_collision/compliant"}) {
    std::vector<double>& l = latencies[e];
    ASSERT_EQ(l.size(), 16u) << e;
    std::sort(l.begin(), l.end());
    EXPECT_LE(0.5 * (l[7] + l[8]), 0.010) << e << " median";
    EXPECT_LE(l.back(), 0.025) << e << " max";
    std::printf("%s (%s): median %.2f ms, max %.2f ms\n", e, world_model.c_str(), 500.0 * (l[7] + l[8]),
                1e3 * l.back());
  }
  EXPECT_EQ(doc.at("confusion").at("none").at("committed").at("none").get<int>(), 16);
  // one Figure 4 per (object, speed), and the representative one
  EXPECT_TRUE(fs::exists(out / "figure4.png"));
  EXPECT_TRUE(fs::exists(out / "figure4_soft_0.01.png"));
  EXPECT_GT(fs::file_size(out / "figure4.png"), 10000u);
}

// The default: the wall and the post unknown to the controller, only the sensors tell.
TEST(Figure4, UnknownObstaclesTheSensorsCommitTheRightEventQuickly) { check_matrix("unknown", "unknown"); }

// The same thresholds with the wall and the post in the world model (the clearances
// then gate the object events as context).
TEST(Figure4, KnownObstaclesTheSameThresholdsMeetTheSameGoals) { check_matrix("known", "known"); }

// The same with the model's wall and post 3 mm off where they are.
TEST(Figure4, ObstaclesKnown3mmOffTheSameThresholdsMeetTheSameGoals) {
  check_matrix("offset:0.003,0,0", "offset");
}

TEST(Figure4, BadArgumentsExit2) {
  const fs::path log = fs::path(DEXPHASE_TEST_OUT) / "figure4_bad.log";
  EXPECT_EQ(run("--speeds 0.01,fast --out /tmp/unused", log), 2);
  EXPECT_NE(slurp(log).find("--speeds"), std::string::npos) << slurp(log);
  EXPECT_EQ(run("--objects hard,glass --out /tmp/unused", log), 2);
  EXPECT_EQ(run("--set task.events.nope.commitment=1 --out /tmp/unused", log), 2);
  EXPECT_EQ(run("--world-model offset:0,0 --out /tmp/unused", log), 2);
  EXPECT_NE(slurp(log).find("--world-model"), std::string::npos) << slurp(log);
}

}  // namespace

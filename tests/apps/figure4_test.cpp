// The paper's Figure 4 experiment as a user runs it: `dexphase experiment figure4` over
// the default matrix (four events and none, 1-10 cm/s, hard and soft, two seeds) with
// one task file and one set of thresholds. Every run commits the right event, no-event
// runs commit nothing, and each event's latency from the true (simulated) event time has
// a median of at most 10 ms and a maximum of at most 25 ms. Also: the output files and
// bad arguments.
#include <gtest/gtest.h>

#include <cstdlib>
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

TEST(Figure4, DefaultMatrixCommitsTheRightEventQuickly) {
  const fs::path out = fs::path(DEXPHASE_TEST_OUT) / "figure4_default";
  fs::remove_all(out);
  ASSERT_EQ(run("--out '" + out.string() + "'", out.string() + ".log"), 0) << slurp(out.string() + ".log");
  std::printf("%s\n", slurp(out.string() + ".log").c_str());
  const json doc = json::parse(std::ifstream(out / "results.json"));
  const json& runs = doc.at("runs");
  // 5 cases x 4 speeds x 2 objects x 2 seeds
  ASSERT_EQ(runs.size(), 80u);
  for (const json& r : runs) {
    const std::string event = r.at("event");
    const std::string what = event + " " + r.at("object").get<std::string>() + " " +
                             std::to_string(r.at("speed_m_per_s").get<double>()) + " m/s seed " +
                             std::to_string(r.at("seed").get<int>());
    if (event == "none") {
      EXPECT_TRUE(r.at("committed").is_null()) << what << " committed " << r.at("committed");
      continue;
    }
    ASSERT_FALSE(r.at("committed").is_null()) << what << ": nothing committed";
    EXPECT_EQ(r.at("committed").get<std::string>(), event) << what;
    const double latency = r.at("latency_s");
    EXPECT_GE(latency, 0.0) << what;
    EXPECT_LE(latency, 0.025) << what;
    // the window: the event 50 ms after its start
    EXPECT_NEAR(r.at("commit_t").get<double>(), 0.05 + latency, 1e-9) << what;
  }
  for (const char* e : {"object_world_contact", "link_collision", "mechanical_disturbance", "object_slip"}) {
    const json& c = doc.at("confusion").at(e);
    EXPECT_EQ(c.at("correct").get<int>(), 16) << e;
    const json& lat = c.at("latency_s");
    EXPECT_LE(lat.at("median").get<double>(), 0.010) << e;
    EXPECT_LE(lat.at("max").get<double>(), 0.025) << e;
  }
  EXPECT_EQ(doc.at("confusion").at("none").at("committed").at("none").get<int>(), 16);
  // one Figure 4 per (object, speed), and the representative one
  EXPECT_TRUE(fs::exists(out / "figure4.png"));
  EXPECT_TRUE(fs::exists(out / "figure4_soft_0.01.png"));
  EXPECT_GT(fs::file_size(out / "figure4.png"), 10000u);
}

TEST(Figure4, BadArgumentsExit2) {
  const fs::path log = fs::path(DEXPHASE_TEST_OUT) / "figure4_bad.log";
  EXPECT_EQ(run("--speeds 0.01,fast --out /tmp/unused", log), 2);
  EXPECT_NE(slurp(log).find("--speeds"), std::string::npos) << slurp(log);
  EXPECT_EQ(run("--objects hard,glass --out /tmp/unused", log), 2);
  EXPECT_EQ(run("--set task.events.nope.commitment=1 --out /tmp/unused", log), 2);
}

}  // namespace

// The paper's Figure 4 experiment (docs/event-detection.md), without the command line:
//   experiment_design.cpp  the matrix's runs and the scene overrides that make each event
//   experiment_run.cpp     one run in the Bullet world: the committed event and, from the
//                          simulation's ground truth, when the true event happened
//   experiment_stats.cpp   results.json's runs, the confusion matrix, latency statistics
//   experiment_plot.cpp    the figures (gnuplot)
//   experiment_matrix.cpp  the whole matrix: its thresholds, its runs, results.json and
//                          the figures of every (object, speed)
// `dexphase experiment figure4` (commands/experiment_command.cpp) reads the arguments,
// runs the matrix and prints its tables.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "dexphase/control/spec/scene_loader.hpp"
#include "dexphase/sim/ground_truth.hpp"

namespace dexphase::apps::experiment {

// The four events, named as in the task file and every output, and the no-event case.
extern const std::vector<std::string> kEvents;
inline constexpr const char* kNone = "none";

// Timing of a run (s): the event is due kEventAfterCarry after the carry starts; the
// measured window starts kLead before the true event and the run goes on kTail after it.
inline constexpr double kEventAfterCarry = 0.12;
inline constexpr double kLead = 0.05;
inline constexpr double kTail = 0.10;
// slip onset: the first substep after the pull in which a fingertip slips this fast (m/s)
inline constexpr double kSlipOnset = 0.002;
inline constexpr const char* kCarryPhase = "Carry";
// the smooth slip's pull (`creep`) starts this long before the event is due (s)
inline constexpr double kCreepLead = 0.03;
// object_world_contact: the wall waits kWallAside (m, along +y) beside its place, out of
// the fingertips' way while the cube is grasped and lifted, and slides in over kWallSlide
// (s) to stand still kWallInPlace (s) before the carry starts
inline constexpr double kWallAside = 0.08;
inline constexpr double kWallSlide = 0.02;
inline constexpr double kWallInPlace = 0.02;

struct Figure4Args {
  std::string scene = "scenes/event_detection/carry.yaml";
  std::string speeds = "0.01,0.02,0.05,0.1";
  std::string objects = "hard,soft";
  int seeds = 2;
  std::string out = "runs/figure4";
  std::vector<std::string> sets;
  bool signals = false;
  // what the controller's world model holds of the wall and the post: `unknown` (the
  // default: only the sensors can tell), `known`, or `offset:DX,DY,DZ` (known, displaced, m)
  std::string world_model = "unknown";
};

// The `--world-model` value as the `model` of an obstacle (YAML); nothing when it is not
// one of unknown, known, offset:DX,DY,DZ (finite numbers).
std::optional<std::string> world_model_yaml(const std::string& arg);

// The variants of the events beside the default ones (docs/event-detection.md):
//   object_slip/smooth           a low-friction cube under a slowly growing pull (no jolt)
//   mechanical_disturbance/weak  a strike of half the impulse (0.006 N s)
//   link_collision/compliant     the post behind a contact spring: a softer collision
struct Case {
  std::string event;
  std::string variant;  // empty: the default one
};
extern const std::vector<Case> kVariants;

struct RunSpec {
  std::string event;  // true event or "none"
  double speed = 0.0;
  std::string object;
  int seed = 1;
  std::string variant;  // empty: the default way of making the event
  std::string id() const;
};

struct Sample {
  double t = 0.0;
  std::vector<double> conf;  // per kEvents
};

struct RunResult {
  RunSpec spec;
  bool ok = false;
  std::string error;
  double true_t = std::numeric_limits<double>::quiet_NaN();  // simulated time of the event
  bool true_from_truth = false;  // the ground truth saw it (false: none, or never happened)
  std::string committed;         // empty: nothing
  double commit_sim_t = std::numeric_limits<double>::quiet_NaN();
  std::vector<Sample> trace;
  std::vector<std::string> alerts;  // events whose confidence reached their preparatory threshold in the carry
  double wall_s = 0.0;
  bool interrupted = false;  // SIGINT or SIGTERM stopped it: not a result
};

// What a probe run measures at the start of the carry, per object.
struct CarryStart {
  double t = 0.0;                        // the first tick of the carry phase (s)
  Eigen::Vector3d object_W = Eigen::Vector3d::Zero();
  double object_bottom_z = 0.0;          // lowest point of the (box) object (m)
  double object_half_x = 0.0;            // half the object's size along the carry (x)
  Eigen::Vector3d knuckle_W = Eigen::Vector3d::Zero();  // the right finger's last joint
  double link_radius = 0.0;              // largest radius of its links' round shapes
  // where the post (at the knuckle's height, link_collision) first meets the right
  // finger: the finger's outermost x there (m, W, from the links' collision shapes), and
  // how fast that point moves along x per unit object speed in the carry (the grasp's
  // kinematics: the fingertips move with the object)
  double post_contact_x = 0.0;
  double post_speed_ratio = 0.5;
};

// --- design ---
std::vector<std::string> split(const std::string& s, char sep);
std::string num(double v);  // %.9g
// The scene's overrides for one run, before the event-specific ones.
std::vector<control::Override> base_overrides(const Figure4Args& args, const RunSpec& r);
// The event's overrides: where the step or the rod goes, when the strike or the pull comes.
std::vector<control::Override> event_overrides(const RunSpec& r, const CarryStart& c, const control::SceneSpec& spec);
// The scene file with `overrides`, checked; else nothing and `error` holds the diagnostics.
std::optional<control::LoadedScene> load(const std::string& file, std::vector<control::Override> overrides,
                                         std::string& error);

// --- runs ---
// Run the scene up to the first tick of the carry and measure where everything is.
std::optional<CarryStart> probe(const Figure4Args& args, const std::string& object, std::string& error);
// One run of the matrix; stops early (interrupted) on SIGINT or SIGTERM.
RunResult run_one(const Figure4Args& args, const RunSpec& r, const CarryStart& c, const std::filesystem::path& out);
// The ground truth's onset of `event` in one tick's substeps: the first substep in which
// the object touches the world (object_world_contact), a link touches it (link_collision)
// or, after `t_pull` s, a fingertip slips at kSlipOnset or faster (object_slip). NaN when
// none in this tick, and always for the other events.
double truth_onset(const std::string& event, const sim::GroundTruth& gt, double t_pull);

// --- statistics ---
nlohmann::json number_or_null(double v);
// latency statistics of a list (s): n, median, mean, min, max (null when empty)
nlohmann::json stats(std::vector<double> v);
// One run as results.json lists it.
nlohmann::json run_json(const RunResult& r);
// Per true event, how many runs committed each event (kNone: nothing), and the latencies
// (s) of the runs that committed the true event.
struct Tally {
  std::map<std::string, std::map<std::string, int>> counts;
  std::map<std::string, std::vector<double>> latencies;
  int count(const std::string& true_event, const std::string& committed) const;
};
Tally tally(const std::vector<RunResult>& results);
// results.json's confusion: per true event of `cases`, the committed counts, the runs,
// the correct ones and (but for kNone) the latency statistics.
nlohmann::json confusion_json(const Tally& t, const std::vector<std::string>& cases);

// --- figures ---
// Figure 4 for one (object, speed): one panel per true event, each event's confidence
// against the window's time, the thresholds dashed. Data files sit next to the PNG.
bool plot(const std::filesystem::path& out, const std::string& stem, const std::vector<const RunResult*>& panels,
          const std::map<std::string, std::pair<double, double>>& thresholds, std::string& error);

// --- the matrix ---
// Per event of kEvents: its preparatory and commitment thresholds in the task.
using Thresholds = std::map<std::string, std::pair<double, double>>;

// The matrix once the arguments were read: every true event (kEvents, then kNone) at
// every speed, with every object, seeds 1..Figure4Args::seeds.
struct Matrix {
  std::vector<std::string> cases;  // the true events (rows of the confusion), kNone last
  std::vector<Case> runs;          // what is run: every case, then kVariants, before kNone
  std::vector<double> speeds;
  std::vector<std::string> objects;
  Thresholds thresholds;
};

// The thresholds of the scene as the matrix's first run loads it; nothing when it does
// not load or its task lacks one of kEvents (`error` says why, ending in a newline).
std::optional<Thresholds> load_thresholds(const Figure4Args& args, double speed, const std::string& object,
                                          std::string& error);
// Every run of the matrix, in order (true event, speed, object, seed); `done` sees each
// as it finishes. Once `stop` is set no run starts, and the run it stopped is not kept.
std::vector<RunResult> run_matrix(const Figure4Args& args, const Matrix& m,
                                  const std::map<std::string, CarryStart>& starts, const std::filesystem::path& out,
                                  const std::atomic<bool>& stop, const std::function<void(const RunResult&)>& done);
// results.json: the matrix, its runs and the confusion matrix (docs/event-detection.md).
nlohmann::json results_json(const Figure4Args& args, const Matrix& m, const std::vector<RunResult>& results,
                            double wall_s, bool interrupted);
// The figures: figure4_<object>_<speed>.png for every (object, speed) with a run that
// ended ok, of the first seed's run of each true event, and figure4.png (the hard
// object, else the first, at the middle speed).
bool plot_matrix(const std::filesystem::path& out, const Matrix& m, const std::vector<RunResult>& results,
                 std::string& error);

}  // namespace dexphase::apps::experiment

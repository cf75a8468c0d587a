// `dexphase experiment figure4 [--scene FILE] [--speeds LIST] [--objects hard,soft]
// [--seeds N] [--out DIR] [--set PATH=VALUE]... [--signals]`: the paper's Figure 4
// experiment (docs/event-detection.md). Two fingers carry the cube downward at each
// speed, hard and soft, and each of the four events (or none) happens during the carry;
// every run is simulated in this process (sim::Simulation), the true event time comes
// from the simulation's ground truth, and the committed event and its latency from the
// task's own events. Writes DIR/results.json, DIR/figure4_<object>_<speed>.png (one
// panel per true event: each event's confidence against time, the event at 50 ms, the
// thresholds drawn) and DIR/figure4.png (the middle speed, hard object, first seed).
//
// SIGINT and SIGTERM stop the matrix: results.json is written for the runs that finished,
// with `"outcome": "interrupted"` (else "complete"), and no figures.
//
// Exit codes: 0 the matrix ran (whatever it detected); 1 a run failed or an output could
// not be written; 2 bad input; 130 stopped by SIGINT or SIGTERM.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "lab/run_report.hpp"
#include "dexphase/control/core/registry.hpp"
#include "dexphase/record/signal_log.hpp"
#include "dexphase/record/task_signals.hpp"
#include "dexphase/hil/operator_stop.hpp"
#include "dexphase/sim/simulation.hpp"

namespace dexphase::apps {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The four events, named as in the task file and every output, and the no-event case.
const std::vector<std::string> kEvents = {"object_world_contact", "link_collision", "mechanical_disturbance",
                                          "object_slip"};
constexpr const char* kNone = "none";

// Timing of a run (s): the event is due kEventAfterCarry after the carry starts; the
// measured window starts kLead before the true event and the run goes on kTail after it.
constexpr double kEventAfterCarry = 0.12;
constexpr double kLead = 0.05;
constexpr double kTail = 0.10;
// slip onset: the first substep after the pull in which a fingertip slips this fast (m/s)
constexpr double kSlipOnset = 0.002;
constexpr const char* kCarryPhase = "Carry";

struct Figure4Args {
  std::string scene = "scenes/event_detection/carry.yaml";
  std::string speeds = "0.01,0.02,0.05,0.1";
  std::string objects = "hard,soft";
  int seeds = 2;
  std::string out = "runs/figure4";
  std::vector<std::string> sets;
  bool signals = false;
};

struct RunSpec {
  std::string event;  // true event or "none"
  double speed = 0.0;
  std::string object;
  int seed = 1;
  std::string id() const {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%s_%s_%g_s%d", event.c_str(), object.c_str(), speed, seed);
    return buf;
  }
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
};

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep))
    if (!item.empty()) out.push_back(item);
  return out;
}

std::string num(double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string vec(const Eigen::Vector3d& v) { return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]"; }

// Soft object: a contact spring in series with the fingertip skin, the table and the step.
const char* kSoftContact = "{stiffness: 1500, damping: 1}";

// The scene's overrides for one run, before the event-specific ones.
std::vector<control::Override> base_overrides(const Figure4Args& args, const RunSpec& r) {
  std::vector<control::Override> o;
  for (const std::string& s : args.sets) o.push_back(control::parse_override(s));
  o.push_back({"task.phases.Carry.trajectory.velocity", "[" + num(r.speed) + ", 0, 0]"});
  if (r.object == "soft") o.push_back({"objects.object.contact", kSoftContact});
  o.push_back({"physics.seed", std::to_string(r.seed)});
  return o;
}

std::optional<control::LoadedScene> load(const std::string& file, std::vector<control::Override> overrides,
                                         std::string& error) {
  control::LoadOptions options;
  options.overrides = std::move(overrides);
  options.registry = &control::Registry::builtin();
  control::LoadedScene scene = control::load_scene_file(file, options);
  if (!scene.ok()) {
    error = scene.diagnostics.str();
    return std::nullopt;
  }
  return scene;
}

int phase_index(const control::Task& task, const std::string& name) {
  for (const auto& p : task.phases())
    if (p->name() == name) return p->index();
  return -1;
}

// Run the scene up to the first tick of the carry and measure where everything is.
std::optional<CarryStart> probe(const Figure4Args& args, const std::string& object, std::string& error) {
  RunSpec r{kNone, 0.01, object, 1};
  auto scene = load(args.scene, base_overrides(args, r), error);
  if (!scene) return std::nullopt;
  sim::Simulation s(*scene);
  const int carry = phase_index(s.executive().task(), kCarryPhase);
  if (carry < 0) {
    error = args.scene + ": the task has no phase `" + kCarryPhase + "`";
    return std::nullopt;
  }
  const control::Phase& carry_phase = *s.executive().task().phases()[static_cast<std::size_t>(carry)];
  while (s.step()) {
    if (!carry_phase.active()) continue;
    CarryStart c;
    c.t = s.executive().data().t_s();
    const sim::GroundTruth& gt = s.ground_truth();
    const control::ObjectSpec& os = s.world().scene().objects.at(0);
    c.object_W = gt.objects.at(0).X_WO.translation();
    c.object_bottom_z = c.object_W.z() - 0.5 * os.shape.size_m.z();
    const control::HandModel& hand = s.world().hand();
    const int f = hand.finger_index("right");
    if (f < 0) {
      error = "the hand has no finger `right`";
      return std::nullopt;
    }
    const control::Finger& fg = hand.fingers()[static_cast<std::size_t>(f)];
    c.object_half_x = 0.5 * os.shape.size_m.x();
    c.knuckle_W = s.world().link_pose_W(fg.tip_link).translation();
    for (int link = 0; link < static_cast<int>(hand.links().size()); ++link) {
      const bool of_finger = std::find(fg.links.begin(), fg.links.end(), link) != fg.links.end();
      if (!of_finger) continue;
      for (const control::Shape& sh : hand.links()[static_cast<std::size_t>(link)].collisions)
        if (sh.type != control::Shape::Type::kBox) c.link_radius = std::max(c.link_radius, sh.size.x());
    }
    return c;
  }
  error = "the carry phase never started (outcome " + s.task_outcome() + ")";
  return std::nullopt;
}

// The event's overrides: where the step or the rod goes, when the strike or the pull comes.
std::vector<control::Override> event_overrides(const RunSpec& r, const CarryStart& c, const control::SceneSpec& spec) {
  std::vector<control::Override> o;
  const double due = c.t + kEventAfterCarry;
  const double gap = r.speed * kEventAfterCarry;  // travel from the carry start to the event
  auto obstacle = [&](const std::string& name) -> const control::ObstacleSpec* {
    for (const auto& ob : spec.obstacles)
      if (ob.name == name) return &ob;
    return nullptr;
  };
  if (r.event == "object_world_contact") {
    // from the table up to 8 mm above the cube's bottom: below the fingertips
    const control::ObstacleSpec* wall = obstacle("wall");
    const double w = wall ? wall->shape.size_m.x() : 0.01;
    const double h = c.object_bottom_z + 0.008;
    const Eigen::Vector3d p(c.object_W.x() + c.object_half_x + gap + 0.5 * w, c.object_W.y(), 0.5 * h);
    o.push_back({"obstacles.wall.pose.position", vec(p)});
    o.push_back({"obstacles.wall.shape.size", "[" + num(w) + ", 0.06, " + num(h) + "]"});
  } else if (r.event == "link_collision") {
    // ahead of the right finger's middle joint (its outermost point, the links' radius out)
    const control::ObstacleSpec* post = obstacle("post");
    const double w = post ? post->shape.size_m.x() : 0.01;
    const double h = post ? post->shape.size_m.z() : 0.03;
    // the joint moves at about half the object's speed along x
    const Eigen::Vector3d p(c.knuckle_W.x() + c.link_radius + 0.5 * gap + 0.5 * w, c.knuckle_W.y(),
                            c.knuckle_W.z() - 0.005 + 0.5 * h);
    o.push_back({"obstacles.post.pose.position", vec(p)});
  } else if (r.event == "mechanical_disturbance") {
    o.push_back({"disturbances.strike.t", num(due)});
  } else if (r.event == "object_slip") {
    o.push_back({"disturbances.pull.t", num(due)});
  }
  return o;
}

RunResult run_one(const Figure4Args& args, const RunSpec& r, const CarryStart& c, const fs::path& out) {
  RunResult res;
  res.spec = r;
  const auto wall0 = std::chrono::steady_clock::now();
  std::string error;
  std::vector<control::Override> overrides = base_overrides(args, r);
  auto first = load(args.scene, overrides, error);
  if (!first) {
    res.error = error;
    return res;
  }
  for (control::Override& o : event_overrides(r, c, first->spec)) overrides.push_back(std::move(o));
  const double due = c.t + kEventAfterCarry;
  overrides.push_back({"duration_s", num(due + 0.08 + kTail)});
  auto scene = load(args.scene, overrides, error);
  if (!scene) {
    res.error = error;
    return res;
  }

  sim::Simulation s(*scene);
  const control::Task& task = s.executive().task();
  const int carry = phase_index(task, kCarryPhase);
  std::vector<int> event_index;
  for (const std::string& e : kEvents) {
    int k = -1;
    for (std::size_t i = 0; i < task.event_names().size(); ++i)
      if (task.event_names()[i] == e) k = static_cast<int>(i);
    if (k < 0) {
      res.error = args.scene + ": the task has no event `" + e + "`";
      return res;
    }
    event_index.push_back(k);
  }
  const control::Phase& carry_phase = *task.phases()[static_cast<std::size_t>(carry)];

  // the optional signal log of the run
  std::unique_ptr<record::SignalLog> log;
  std::unique_ptr<record::TaskSignals> signals;
  std::vector<int> gt_columns;  // the ground truth the signal log adds (gt_ columns)
  if (args.signals) {
    const fs::path dir = out / "runs" / r.id();
    fs::create_directories(dir);
    log = std::make_unique<record::SignalLog>();
    signals = std::make_unique<record::TaskSignals>(s.executive(), *log);
    for (const char* name : {"gt_t", "gt_object.x", "gt_object.z", "gt_object.vx", "gt_object.vz", "gt_object.world_force",
                          "gt_slip.max", "gt_link_distance.min", "gt_object_world_contact"})
      gt_columns.push_back(log->add_column(name));
    log->open((dir / "signals.csv").string());
  }

  // per tick: confidences (as the signal log has them) and the ground truth's onsets
  bool carrying = false;
  double truth_t = std::numeric_limits<double>::quiet_NaN();
  const int strike = [&] {
    for (std::size_t i = 0; i < scene->spec.disturbances.size(); ++i)
      if (scene->spec.disturbances[i].name == (r.event == "object_slip" ? "pull" : "strike")) return static_cast<int>(i);
    return -1;
  }();
  std::size_t next_record = 0;
  std::vector<double> conf(task.event_names().size(), 0.0);
  s.on_tick([&](const sim::Simulation& sim) {
    const control::DataManager& dm = sim.executive().data();
    if (signals) {
      signals->sample(std::chrono::nanoseconds(std::llround(dm.t_s() * 1e9)));
      const sim::GroundTruth& g = sim.ground_truth();
      const sim::ObjectState& ob = g.objects.at(0);
      double slip = 0.0, dist = std::numeric_limits<double>::infinity();
      bool touch = false;
      for (const sim::SubstepTruth& st : g.substeps) {
        slip = std::max(slip, st.max_slip_m_per_s);
        dist = std::min(dist, st.link_world_distance_m);
        touch = touch || st.object_world_contact;
      }
      const double v[] = {g.t_s, ob.X_WO.translation().x(), ob.X_WO.translation().z(), ob.v_W.x(), ob.v_W.z(),
                          ob.world_contact_force_W.norm(), slip, dist, touch ? 1.0 : 0.0};
      for (std::size_t i = 0; i < gt_columns.size(); ++i) log->set(gt_columns[i], v[i]);
      log->commit();
    }
    std::fill(conf.begin(), conf.end(), 0.0);
    for (const auto& p : task.phases()) {
      if (!p->active()) continue;
      for (const control::Exit& e : p->exits())
        if (e.event_name >= 0) conf[static_cast<std::size_t>(e.event_name)] = std::max(conf[static_cast<std::size_t>(e.event_name)], e.confidence);
    }
    const auto& records = sim.executive().recorder().records();
    for (; next_record < records.size(); ++next_record) {
      const control::Record& rec = records[next_record];
      if (rec.kind != control::RecordKind::kCommit || rec.event < 0) continue;
      conf[static_cast<std::size_t>(rec.event)] = std::max(conf[static_cast<std::size_t>(rec.event)], rec.confidence);
      if (rec.phase == carry && res.committed.empty()) {
        const std::string& name = task.event_names()[static_cast<std::size_t>(rec.event)];
        if (std::find(kEvents.begin(), kEvents.end(), name) != kEvents.end()) {
          res.committed = name;
          res.commit_sim_t = std::chrono::duration<double>(rec.t).count();
        }
      }
    }
    Sample smp;
    smp.t = dm.t_s();
    for (int k : event_index) smp.conf.push_back(conf[static_cast<std::size_t>(k)]);
    res.trace.push_back(std::move(smp));

    // the true event: the first substep in which it shows (carry phase on)
    if (carry_phase.active()) carrying = true;
    if (!carrying || !std::isnan(truth_t)) return;
    const sim::GroundTruth& gt = sim.ground_truth();
    if (r.event == "object_world_contact") {
      for (const sim::SubstepTruth& st : gt.substeps)
        if (st.object_world_contact) {
          truth_t = st.t_s;
          break;
        }
    } else if (r.event == "link_collision") {
      for (const sim::SubstepTruth& st : gt.substeps)
        if (st.link_world_contact) {
          truth_t = st.t_s;
          break;
        }
    } else if (r.event == "object_slip" && strike >= 0) {
      const double t_pull = scene->spec.disturbances[static_cast<std::size_t>(strike)].t_s;
      for (const sim::SubstepTruth& st : gt.substeps)
        if (st.t_s > t_pull && st.max_slip_m_per_s >= kSlipOnset) {
          truth_t = st.t_s;
          break;
        }
    }
  });
  // the strike's time is the scripted one: it acts in the first substep that ends after it
  if (r.event == "mechanical_disturbance" && strike >= 0) {
    const double t = scene->spec.disturbances[static_cast<std::size_t>(strike)].t_s;
    const double dt = s.world().physics_dt_s();
    truth_t = std::floor(t / dt + 1e-9) * dt;
  }

  // run until the tail after the event (or after when it was due) has passed, or a signal
  const std::atomic<bool>& stop = hil::operator_stop_flag();
  while (!stop.load(std::memory_order_relaxed) && s.step()) {
    const double t_end = (std::isnan(truth_t) ? due + 0.08 : truth_t) + kTail;
    if (s.executive().data().t_s() >= t_end) break;
  }
  if (log) log->close();
  if (stop.load(std::memory_order_relaxed)) {
    res.interrupted = true;
    return res;
  }

  if (r.event != kNone) {
    res.true_t = truth_t;
    res.true_from_truth = !std::isnan(truth_t);
    // a commit before the event stops the carry, and the event may then never come: the
    // run counts as the wrong commit, its window aligned on when the event was due
    if (!res.true_from_truth && !res.committed.empty() && res.commit_sim_t < due) {
      res.true_t = due;
    } else if (!res.true_from_truth) {
      res.error = "the " + r.event + " never happened during the run (ground truth)";
      return res;
    }
  } else {
    res.true_t = due;
  }
  res.ok = true;
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// latency statistics of a list (s): n, median, mean, min, max
json stats(std::vector<double> v) {
  json j;
  j["n"] = v.size();
  if (v.empty()) {
    j["median"] = j["mean"] = j["min"] = j["max"] = nullptr;
    return j;
  }
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  j["median"] = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  double sum = 0.0;
  for (double x : v) sum += x;
  j["mean"] = sum / static_cast<double>(n);
  j["min"] = v.front();
  j["max"] = v.back();
  return j;
}

// Figure 4 for one (object, speed): one panel per true event, each event's confidence
// against the window's time, the thresholds dashed. Data files sit next to the PNG.
bool plot(const fs::path& out, const std::string& stem, const std::vector<const RunResult*>& panels,
          const std::map<std::string, std::pair<double, double>>& thresholds, std::string& error) {
  const fs::path dat_dir = out / "traces";
  fs::create_directories(dat_dir);
  std::ostringstream gp;
  gp << "set terminal pngcairo size 1400,900 font 'Sans,10' noenhanced\n"
     << "set output '" << (out / (stem + ".png")).string() << "'\n"
     << "set multiplot layout 2,3 title '" << stem << ": event confidences, the true event at 50 ms'\n"
     << "set xrange [0:" << (kLead + kTail) * 1e3 << "]\nset yrange [0:1.05]\n"
     << "set xlabel 'time (ms)'\nset ylabel 'confidence'\nset key bottom right font ',8'\n"
     << "set arrow 1 from 50,0 to 50,1.05 nohead dt 3 lc 'gray'\n";
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd"};
  for (const RunResult* r : panels) {
    const fs::path dat = dat_dir / (r->spec.id() + ".dat");
    std::ofstream f(dat);
    const double t0 = r->true_t - kLead;
    for (const Sample& s : r->trace) {
      const double tw = s.t - t0;
      if (tw < -1e-9 || tw > kLead + kTail + 1e-9) continue;
      f << tw * 1e3;
      for (double c : s.conf) f << " " << c;
      f << "\n";
    }
    if (!f) {
      error = "cannot write " + dat.string();
      return false;
    }
    std::string title = "true: " + r->spec.event + "  committed: " + (r->committed.empty() ? "none" : r->committed);
    if (!r->committed.empty()) {
      char buf[64];
      std::snprintf(buf, sizeof buf, " (%+.1f ms)", (r->commit_sim_t - r->true_t) * 1e3);
      title += buf;
    }
    gp << "set title \"" << title << "\" font ',9'\nplot ";
    for (std::size_t k = 0; k < kEvents.size(); ++k) {
      gp << "'" << dat.string() << "' using 1:" << k + 2 << " with lines lw 2 lc '" << colours[k] << "' title '"
         << kEvents[k] << "', ";
      const auto th = thresholds.at(kEvents[k]);
      gp << th.second << " with lines dt 2 lc '" << colours[k] << "' notitle, ";
    }
    gp << "\n";
  }
  gp << "unset multiplot\n";
  const fs::path script = dat_dir / (stem + ".gp");
  {
    std::ofstream f(script);
    f << gp.str();
  }
  const std::string cmd = "gnuplot '" + script.string() + "' 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) {
    error = "cannot run gnuplot";
    return false;
  }
  std::string msg;
  char buf[256];
  while (std::fgets(buf, sizeof buf, p)) msg += buf;
  const int rc = pclose(p);
  if (rc != 0) {
    error = "gnuplot failed on " + script.string() + ": " + msg;
    return false;
  }
  return true;
}

int figure4(const Figure4Args& args) {
  const auto wall0 = std::chrono::steady_clock::now();
  // arguments
  std::vector<double> speeds;
  for (const std::string& s : split(args.speeds, ',')) {
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0' || !(v > 0.0) || v > 1.0) {
      std::cerr << "dexphase experiment figure4: error: --speeds: `" << s << "` is not a speed in (0, 1] m/s\n";
      return kExitBadInput;
    }
    speeds.push_back(v);
  }
  std::vector<std::string> objects = split(args.objects, ',');
  for (const std::string& o : objects)
    if (o != "hard" && o != "soft") {
      std::cerr << "dexphase experiment figure4: error: --objects: `" << o << "` is not hard or soft\n";
      return kExitBadInput;
    }
  if (speeds.empty() || objects.empty() || args.seeds < 1) {
    std::cerr << "dexphase experiment figure4: error: need at least one speed, one object and one seed\n";
    return kExitBadInput;
  }
  if (!fs::exists(args.scene)) {
    std::cerr << "dexphase experiment figure4: error: " << args.scene << ": no such scene file\n";
    return kExitBadInput;
  }
  for (const std::string& s : args.sets) {
    try {
      control::parse_override(s);
    } catch (const std::invalid_argument& e) {
      std::cerr << "dexphase experiment figure4: error: --set " << s << ": " << e.what() << "\n";
      return kExitBadInput;
    }
  }
  std::string error;
  auto scene0 = load(args.scene, base_overrides(args, RunSpec{kNone, speeds[0], objects[0], 1}), error);
  if (!scene0) {
    std::cerr << error;
    return kExitBadInput;
  }
  std::map<std::string, std::pair<double, double>> thresholds;
  for (const control::EventSpec& e : scene0->spec.task.events) thresholds[e.name] = {e.preparatory, e.commitment};
  for (const std::string& e : kEvents)
    if (!thresholds.count(e)) {
      std::cerr << "dexphase experiment figure4: error: " << args.scene << ": the task has no event `" << e << "`\n";
      return kExitBadInput;
    }
  const fs::path out(args.out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) {
    std::cerr << "dexphase experiment figure4: error: cannot create " << out << ": " << ec.message() << "\n";
    return kExitFailure;
  }

  // where the carry starts, per object
  std::map<std::string, CarryStart> starts;
  for (const std::string& o : objects) {
    auto c = probe(args, o, error);
    if (!c) {
      std::cerr << "dexphase experiment figure4: error: probe (" << o << "): " << error << "\n";
      return kExitFailure;
    }
    starts[o] = *c;
  }

  // the matrix; SIGINT and SIGTERM end it after the run in progress stops
  const std::atomic<bool>& stop = hil::install_operator_stop();
  std::vector<std::string> cases = kEvents;
  cases.push_back(kNone);
  std::vector<RunResult> results;
  bool failed = false;
  for (const std::string& ev : cases)
    for (double v : speeds)
      for (const std::string& o : objects)
        for (int seed = 1; seed <= args.seeds && !stop.load(); ++seed) {
          RunSpec r{ev, v, o, seed};
          RunResult res;
          try {
            res = run_one(args, r, starts.at(o), out);
          } catch (const std::exception& e) {
            res.spec = r;
            res.error = e.what();
          }
          if (res.interrupted) break;
          if (!res.ok) {
            std::cerr << "dexphase experiment figure4: error: run " << r.id() << ": " << res.error << "\n";
            failed = true;
          }
          std::printf("%-44s committed %-24s latency %s\n", r.id().c_str(),
                      res.committed.empty() ? "-" : res.committed.c_str(),
                      res.committed.empty() || !res.ok ? "-"
                                                       : (num((res.commit_sim_t - res.true_t) * 1e3) + " ms").c_str());
          std::fflush(stdout);
          results.push_back(std::move(res));
        }

  // results.json
  json runs = json::array();
  std::map<std::string, std::map<std::string, int>> counts;
  std::map<std::string, std::vector<double>> latencies;
  for (const RunResult& r : results) {
    json j;
    j["event"] = r.spec.event;
    j["speed_m_per_s"] = r.spec.speed;
    j["object"] = r.spec.object;
    j["seed"] = r.spec.seed;
    j["committed"] = r.committed.empty() ? json(nullptr) : json(r.committed);
    const double t0 = r.true_t - kLead;  // the measured window's start
    j["commit_t"] = r.committed.empty() ? json(nullptr) : number_or_null(r.commit_sim_t - t0);
    const bool has_latency = !r.committed.empty() && r.spec.event != kNone && r.ok;
    j["latency_s"] = has_latency ? number_or_null(r.commit_sim_t - r.true_t) : json(nullptr);
    j["true_t_s"] = number_or_null(r.true_t);
    j["commit_sim_t_s"] = number_or_null(r.commit_sim_t);
    j["ok"] = r.ok;
    if (!r.ok) j["error"] = r.error;
    runs.push_back(j);
    counts[r.spec.event][r.committed.empty() ? kNone : r.committed] += 1;
    if (has_latency && r.committed == r.spec.event) latencies[r.spec.event].push_back(r.commit_sim_t - r.true_t);
  }
  json confusion = json::object();
  for (const std::string& ev : cases) {
    json row;
    json committed = json::object();
    for (const std::string& c : cases) committed[c] = counts[ev][c];
    row["committed"] = committed;
    row["runs"] = 0;
    for (const auto& kv : counts[ev]) row["runs"] = row["runs"].get<int>() + kv.second;
    row["correct"] = counts[ev][ev];
    if (ev != kNone) row["latency_s"] = stats(latencies[ev]);
    confusion[ev] = row;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const bool interrupted = stop.load();
  json doc;
  doc["experiment"] = "figure4";
  doc["outcome"] = interrupted ? "interrupted" : "complete";
  doc["scene"] = args.scene;
  doc["events"] = kEvents;
  doc["speeds_m_per_s"] = speeds;
  doc["objects"] = objects;
  doc["seeds"] = args.seeds;
  doc["window"] = {{"event_at_s", kLead}, {"length_s", kLead + kTail}};
  doc["thresholds"] = json::object();
  for (const std::string& e : kEvents)
    doc["thresholds"][e] = {{"preparatory", thresholds[e].first}, {"commitment", thresholds[e].second}};
  doc["wall_time_s"] = wall;
  doc["runs"] = runs;
  doc["confusion"] = confusion;
  if (!write_output("experiment figure4", out.string(), "results.json", doc.dump(2) + "\n")) return kExitFailure;
  if (interrupted) {
    std::printf("\ninterrupted (%s) after %zu runs; wrote %s\n", hil::operator_stop_signal_name(), results.size(),
                (out / "results.json").string().c_str());
    return kExitInterrupted;
  }

  // the figures: per (object, speed), the first seed's run of each true event
  for (const std::string& o : objects)
    for (double v : speeds) {
      std::vector<const RunResult*> panels;
      for (const std::string& ev : cases)
        for (const RunResult& r : results)
          if (r.ok && r.spec.event == ev && r.spec.object == o && r.spec.speed == v && r.spec.seed == 1) panels.push_back(&r);
      if (panels.empty()) continue;
      if (!plot(out, "figure4_" + o + "_" + num(v), panels, thresholds, error)) {
        std::cerr << "dexphase experiment figure4: error: " << error << "\n";
        return kExitFailure;
      }
    }
  {
    const std::string o = std::find(objects.begin(), objects.end(), "hard") != objects.end() ? "hard" : objects[0];
    const double v = speeds[speeds.size() / 2];
    std::error_code copy_ec;
    fs::copy_file(out / ("figure4_" + o + "_" + num(v) + ".png"), out / "figure4.png",
                  fs::copy_options::overwrite_existing, copy_ec);
  }

  // the confusion matrix and the latency table on the terminal
  std::printf("\nconfusion (rows: true event; columns: committed)\n%-24s", "");
  for (const std::string& c : cases) std::printf(" %8.8s", c.c_str());
  std::printf("\n");
  for (const std::string& ev : cases) {
    std::printf("%-24s", ev.c_str());
    for (const std::string& c : cases) std::printf(" %8d", counts[ev][c]);
    std::printf("\n");
  }
  std::printf("\nlatency (ms)             n   median     mean      min      max\n");
  for (const std::string& ev : kEvents) {
    const json st = confusion[ev]["latency_s"];
    auto ms = [](const json& x) { return x.is_null() ? std::nan("") : x.get<double>() * 1e3; };
    std::printf("%-24s %2d %8.2f %8.2f %8.2f %8.2f\n", ev.c_str(), st["n"].get<int>(), ms(st["median"]),
                ms(st["mean"]), ms(st["min"]), ms(st["max"]));
  }
  std::printf("\n%zu runs in %.1f s wall; wrote %s\n", results.size(), wall, (out / "results.json").string().c_str());
  return failed ? kExitFailure : kExitOk;
}

}  // namespace

Command add_experiment_command(CLI::App& app) {
  CLI::App* sub = app.add_subcommand("experiment", "Run one of the paper's experiments in the Bullet world");
  sub->require_subcommand(1);
  auto args = std::make_shared<Figure4Args>();
  CLI::App* f4 = sub->add_subcommand(
      "figure4", "Event detection in cooperative motion (the paper's Figure 4): the four events and none, at each "
                 "speed, hard and soft objects, N noise seeds; writes DIR/results.json and Figure 4 PNGs");
  f4->add_option("--scene", args->scene, "The carry scene")->default_val(args->scene);
  f4->add_option("--speeds", args->speeds, "Carry speeds, m/s, comma separated")->default_val(args->speeds);
  f4->add_option("--objects", args->objects, "Objects: hard, soft or hard,soft")->default_val(args->objects);
  f4->add_option("--seeds", args->seeds, "Noise seeds per case (1..N)")->default_val(args->seeds)->check(whole_number_in(1, 1000));
  f4->add_option("--out", args->out, "Output folder")->default_val(args->out);
  f4->add_option("--set", args->sets, "Override a scene value for every run: PATH=VALUE (repeatable)")
      ->type_name("PATH=VALUE")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  f4->add_flag("--signals", args->signals, "Also write DIR/runs/<run>/signals.csv for every run");
  return {sub, [args, f4]() {
            if (f4->parsed()) return figure4(*args);
            return kExitBadInput;
          }};
}

}  // namespace dexphase::apps

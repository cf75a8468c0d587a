// The peer benchmark: the same world in Bullet (dexphase's sim::World) and in MuJoCo, in
// one process, timed interleaved, for the 2-, 3- and 4-finger hands of scenes/hands and
// SimLab's Allegro hand (DEXPHASE_SHARED_DIR/hands), each with 0, 20 and 100 posts
// standing on the table around the workspace.
//
// One scene (YAML, loaded by dexphase) per case; MuJoCo's model is generated from the
// loaded scene and HandModel (mjcf_scene.hpp), so both engines have the same bodies,
// joints, inertias, collision geometry, friction, object, table and posts. Both run the
// same joint-space PD close-and-hold (min-jerk to the closed posture in 0.5 s, then hold;
// the same gains, targets updated at the 1 kHz control rate, torque clamped at the URDF
// effort, no gravity compensation) at the scene's 4 kHz physics rate. From 0.7 s an upward
// pull of twice the object's weight acts on it: the table carries nothing, and the hand
// must hold the object's weight by friction. Timing starts at 1.2 s.
//
// Each round times, on CPU time of this thread (CLOCK_THREAD_CPUTIME_ID), one chunk of
// 10 ms of simulated time (10 control periods) of each loop, the order rotating from
// round to round, so that the machine's noise falls on all three alike:
//   bare:   World::bare_substep(): Bullet's stepSimulation alone, holding the last joint
//           torques (and the pull)
//   closed: Simulation::step(): dexphase's closed loop (controller, sensors, joint law at
//           the physics rate, Bullet), on the same World
//   mujoco: mj_step(): MuJoCo 2.2, Newton solver, elliptic cones, condim 4, impratio 10,
//           implicit integrator (mjcf_scene.hpp)
// The bare and closed loops step one World in turn, so both see the same contacts; the
// closed loop's law keeps the grasp that the bare loop's held torques leave undamped (in
// 50 ms chunks the bare loop lets the Allegro hand drop its box).
//
// Held, the same test in both engines: over the timed window the object's centre stays
// within 5 mm of where it was when timing started (checked after every chunk), and at
// the end at least two fingers touch it and nothing else does (no table, post or palm). A
// case in which either engine drops the object prints that instead of a ratio. No post
// may touch the hand or the object (the row says so if one does).
//
//   build/bin/mujoco_bench [--seconds S] [--bullet-iterations N] [--filter TEXT] [--write-mjcf DIR]
//
// --seconds: simulated seconds timed per loop and case (default 2); --bullet-iterations:
// Bullet's physics.solver_iterations (default 50, as the shipped scenes); --filter: only
// the cases whose name ("2 fingers 20", "allegro_simlab 0") contains TEXT; --write-mjcf:
// write each case's MJCF into the folder DIR. Exits 1 when a case could not run or an
// engine dropped the object.
#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <mujoco/mujoco.h>
#include <time.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <memory>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "dexphase/control/spec/scene_loader.hpp"
#include "dexphase/sim/simulation.hpp"
#include "mjcf_scene.hpp"

namespace dexphase::bench {
namespace {

using JointValues = std::vector<std::pair<std::string, double>>;

constexpr double kCloseS = 0.5;            // the min-jerk close
constexpr double kPullStartS = 0.7;        // the upward pull from here on
constexpr double kTimingStartS = 1.2;      // untimed before
constexpr double kChunkS = 0.01;           // simulated time per loop and round
constexpr double kHoldToleranceM = 0.005;  // held: the object stays this close

// One hand and how it closes on its object resting on the table.
struct HandCase {
  std::string name;
  std::string urdf;                  // absolute
  std::string base;                  // hand.base, a pose
  std::string fingers;               // hand.fingers ("" to detect them)
  std::vector<std::string> closing;  // the fingers the task drives (all of them)
  JointValues initial_q;
  JointValues target;  // the close's joint targets
  double kp = 2.0, kd = 0.05;
  std::string object;  // `shape: ..., pose: ...`
  double object_mass_kg = 0.075;
};

std::vector<HandCase> hand_cases() {
  const std::string hands = std::string(DEXPHASE_SCENES_DIR) + "/hands/";
  const JointValues three{{"f1_abd", 0.0}, {"f1_j1", 0.1},  {"f1_j2", 0.25}, {"f2_abd", 0.0}, {"f2_j1", 0.1},
                          {"f2_j2", 0.25}, {"f3_abd", 0.0}, {"f3_j1", 0.1},  {"f3_j2", 0.25}};
  JointValues four;
  for (const char* f : {"middle", "index", "thumb", "ring"})
    for (const auto& [j, v] : JointValues{{"_abd", 0.0}, {"_j1", 0.1}, {"_j2", 0.25}}) four.emplace_back(f + j, v);
  const std::string cube = "shape: {type: box, size: [0.04, 0.04, 0.04]}, pose: {position: [0, 0, 0.02]}";
  // the cube on the table between the fingers, as sim_bench; the 3- and 4-finger palms
  // 10 mm higher (at 0.12 m their fingertips start 3 mm into the table)
  std::vector<HandCase> cases{
      {"2 fingers",
       hands + "two_finger.urdf",
       "{position: [0, 0, 0.14]}",
       "",
       {"left", "right"},
       {},
       {{"left_j1", 0.1}, {"left_j2", 0.2}, {"right_j1", 0.1}, {"right_j2", 0.2}},
       2.0,
       0.05,
       cube,
       0.075},
      {"3 fingers",
       hands + "three_finger.urdf",
       "{position: [0, 0, 0.13]}",
       "",
       {"f1", "f2", "f3"},
       {},
       three,
       2.0,
       0.05,
       cube,
       0.075},
      {"4 fingers",
       hands + "four_finger.urdf",
       "{position: [0, 0, 0.13]}",
       "",
       {"middle", "index", "thumb", "ring"},
       {},
       four,
       2.0,
       0.05,
       cube,
       0.075},
  };
  // as real_hands_bench (scenes/real_hands/allegro_acquire_lift_replace.yaml): boxes and spheres only
  HandCase allegro{"allegro_simlab",
                   std::string(DEXPHASE_SHARED_DIR) + "/hands/allegro_simlab/allegro_hand_description_right.urdf",
                   "{position: [0, 0, 0.13], rpy: [0, 1.9198621771937625, 0]}",
                   "[{name: index, tip_link: link_3.0_tip}, {name: middle, tip_link: link_7.0_tip}, "
                   "{name: ring, tip_link: link_11.0_tip}, {name: thumb, tip_link: link_15.0_tip}]",
                   {"index", "middle", "ring", "thumb"},
                   {},
                   {},
                   2.0,
                   0.05,
                   "shape: {type: box, size: [0.045, 0.12, 0.06]}, pose: {position: [-0.0075, 0, 0.03]}",
                   0.05};
  const double open[16] = {0.0, 0.25, 1.1, 0.8, 0.0, 0.25, 1.1, 0.8, 0.0, 0.25, 1.1, 0.8, 1.396, 0.3, 0.5, 0.6};
  const double closed[16] = {0.0, 0.55, 1.4, 1.0, 0.0, 0.55, 1.4, 1.0, 0.0, 0.55, 1.4, 1.0, 1.396, 0.5, 0.9, 1.0};
  for (int i = 0; i < 16; ++i) {
    const std::string j = "joint_" + std::to_string(i) + ".0";
    allegro.initial_q.emplace_back(j, open[i]);
    allegro.target.emplace_back(j, closed[i]);
  }
  if (std::filesystem::is_regular_file(allegro.urdf))
    cases.push_back(allegro);
  else
    std::printf("mujoco_bench: %s is missing (DEXPHASE_SHARED_DIR): the real hand is left out\n", allegro.urdf.c_str());
  return cases;
}

// Posts (10 x 10 mm, 20 to 40 mm tall) standing on the table in rings of 20 around the
// workspace, from 0.12 m out from the hand's axis: clear of every hand's sweep.
struct Post {
  Eigen::Vector3d size, position;
};
std::vector<Post> posts(int count) {
  std::vector<Post> out;
  for (int i = 0; i < count; ++i) {
    const int ring = i / 20, k = i % 20;
    const double r = 0.12 + 0.035 * ring;
    const double a = 2.0 * std::numbers::pi * (k + 0.5 * ring) / 20.0;
    const double h = 0.02 + 0.01 * (i % 3);
    out.push_back({{0.01, 0.01, h}, {r * std::cos(a), r * std::sin(a), 0.5 * h}});
  }
  return out;
}

std::string joint_map(const JointValues& values) {
  std::ostringstream y;
  y << "{";
  for (std::size_t i = 0; i < values.size(); ++i)
    y << (i ? ", " : "") << "\"" << values[i].first << "\": " << values[i].second;
  y << "}";
  return y.str();
}

std::string scene_yaml(const HandCase& h, int obstacles, int bullet_iterations) {
  std::ostringstream y;
  y << std::setprecision(17);
  y << "name: mujoco_bench\nduration_s: 86400\n";
  y << "hand:\n  urdf: " << h.urdf << "\n  base: " << h.base << "\n";
  if (!h.fingers.empty()) y << "  fingers: " << h.fingers << "\n";
  if (!h.initial_q.empty()) y << "  initial_q: " << joint_map(h.initial_q) << "\n";
  y << "  fingertip: {contact: {stiffness: 3000, damping: 1}}\n";
  y << "objects:\n  - {name: object, " << h.object << ", mass: " << h.object_mass_kg << ", friction: 0.8}\n";
  y << "table: {height: 0, size: [0.6, 0.6, 0.05]}\n";
  if (obstacles > 0) {
    y << "obstacles:\n";
    int i = 0;
    for (const Post& p : posts(obstacles))
      y << "  - {name: post" << i++ << ", shape: {type: box, size: [" << p.size.x() << ", " << p.size.y() << ", "
        << p.size.z() << "]}, pose: {position: [" << p.position.x() << ", " << p.position.y() << ", " << p.position.z()
        << "]}}\n";
  }
  const double pull_n = 2.0 * h.object_mass_kg * 9.81;
  y << "disturbances:\n  - {name: pull, type: pull, object: object, t: " << kPullStartS
    << ", duration: 86400, force: [0, 0, " << pull_n << "]}\n";
  y << "sensors: {encoder: {noise: 1e-5}, joint_torque: {noise: 0.001}, tip_force: {noise: 0.005}, "
       "skin_accel: {rate_hz: 4000, noise: 0.05}, stress_rate: {noise: 0.5}}\n";
  y << "physics: {rate_hz: 4000, gravity: [0, 0, -9.81], solver_iterations: " << bullet_iterations << ", seed: 1}\n";
  // the task: every finger closes to its target, then holds for ever
  std::ostringstream names;
  for (std::size_t f = 0; f < h.closing.size(); ++f) names << (f ? ", " : "") << h.closing[f];
  const std::string law = "{type: joint_impedance, kp: " + std::to_string(h.kp) + ", kd: " + std::to_string(h.kd) +
                          ", gravity_compensation: false}";
  // (a crushing squeeze ends it: the hold needs an exit)
  y << "task:\n  root: Top\n  control_rate_hz: 1000\n  features:\n";
  for (const std::string& f : h.closing)
    y << "    - {name: force_" << f << ", type: force_magnitude, finger: " << f << "}\n";
  y << "  events:\n    - name: crushed\n      sensor:\n";
  for (const std::string& f : h.closing)
    y << "        - {feature: force_" << f << ", cdf: {type: ramp, from: 50, to: 60}}\n";
  y << "  phases:\n";
  y << "    - {name: Top, type: manager, chains: [{name: main, entry: Close, phases: [Close, Hold]}]}\n";
  y << "    - name: Close\n      fingers: [" << names.str() << "]\n      law: " << law << "\n";
  y << "      trajectory: {type: min_jerk, duration_s: " << kCloseS << ", target: " << joint_map(h.target) << "}\n";
  y << "      exits: {trajectory_done: Hold}\n";
  y << "    - name: Hold\n      fingers: [" << names.str() << "]\n      law: " << law << "\n";
  y << "      trajectory: {type: hold}\n      exits: {crushed: {outcome: failure}}\n";
  return y.str();
}

double thread_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// MuJoCo's model from MJCF text (through a one-file virtual file system)
struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using MjModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;

MjModelPtr load_mjcf(const std::string& xml) {
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* file = "mujoco_bench.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("mujoco_bench: MuJoCo's virtual file system refused the model text");
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), file)], xml.data(), xml.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML(file, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (!m) throw std::runtime_error(std::string("mujoco_bench: MuJoCo refused the generated MJCF: ") + error);
  return MjModelPtr(m);
}

// The same close-and-hold as the Bullet task's: min-jerk from q0 to the target over
// kCloseS, sampled at the control ticks, then held; the PD actuators take
// ctrl = q_des + (kd / kp) qd_des (mjcf_scene.hpp).
struct MujocoPd {
  Eigen::VectorXd q0, q1, kp, kd;
  void set_ctrl(double t_s, mjData& d) const {
    const double s = std::clamp(t_s / kCloseS, 0.0, 1.0);
    const double pos = s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
    const double vel = s * s * (30.0 + s * (-60.0 + 30.0 * s)) / kCloseS;
    for (Eigen::Index i = 0; i < q0.size(); ++i) {
      const double dq = q1[i] - q0[i];
      d.ctrl[i] = q0[i] + pos * dq + (kd[i] / kp[i]) * vel * dq;
    }
  }
};

// One engine's run of a case: its costs and whether it held.
struct Loop {
  double cpu_s = 0.0, sim_s = 0.0;
  double ms_per_s() const { return 1e3 * cpu_s / sim_s; }
};

// Held: over the timed window (the pull acting) the object's centre stays within
// kHoldToleranceM of where it was when timing started, and at the end it hangs in the
// fingers: at least two fingers touch it, and nothing else does (no table, post, palm).
struct Hold {
  Eigen::Vector3d p_timed = Eigen::Vector3d::Zero();  // the object's centre when timing started
  double drift_m = 0.0;                               // the largest distance from p_timed since
  std::set<int> fingers;                              // the fingers touching it at the end
  std::string other;                                  // what else touches it ("" for nothing)
  void note(const Eigen::Vector3d& p) { drift_m = std::max(drift_m, (p - p_timed).norm()); }
  void touch_other(const std::string& what) {
    if (other.find(what) == std::string::npos) other += (other.empty() ? "" : ", ") + what;
  }
  bool held() const { return drift_m < kHoldToleranceM && fingers.size() >= 2 && other.empty(); }
  std::string why_not() const {
    if (drift_m >= kHoldToleranceM) return "moved " + std::to_string(1e3 * drift_m) + " mm";
    if (!other.empty()) return "rests on " + other;
    return std::to_string(fingers.size()) + " finger(s) on it";
  }
};

struct CaseResult {
  std::string name;
  int obstacles = 0;
  Loop bare, closed, mujoco;
  Hold bullet_hold, mujoco_hold;
  std::size_t bullet_contacts = 0;
  int mujoco_contacts = 0;
  double mujoco_iterations = 0.0;  // per step, mean
  std::string posts_touched;       // "" when no post touches the hand or the object
  std::string error;
};

// the object's rigid body in a World (its only dynamic btRigidBody)
btRigidBody& bullet_object(sim::World& world) {
  btCollisionObjectArray& objects = world.bullet_world().getCollisionObjectArray();
  for (int i = 0; i < objects.size(); ++i)
    if (btRigidBody* b = btRigidBody::upcast(objects[i]); b && b->getInvMass() > 0.0) return *b;
  throw std::logic_error("mujoco_bench: the Bullet world has no dynamic object");
}

Eigen::Vector3d to_eigen(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

CaseResult run_case(const HandCase& h, int obstacles, double seconds, int bullet_iterations,
                    const std::string& mjcf_dir) {
  CaseResult r;
  r.name = h.name;
  r.obstacles = obstacles;
  // the scene, loaded by dexphase
  const control::LoadedScene scene =
      control::load_scene_string(scene_yaml(h, obstacles, bullet_iterations), "mujoco_bench.yaml", DEXPHASE_SCENES_DIR);
  if (!scene.ok()) {
    r.error = scene.diagnostics.str();
    return r;
  }
  const control::HandModel& hand = *scene.hand;
  const control::SceneSpec& spec = scene.spec;

  // Bullet: the closed loop on its World
  sim::Simulation sim(scene);
  sim::World& world = sim.world();
  btRigidBody& bt_object = bullet_object(world);
  const btVector3 pull(0.0, 0.0, 2.0 * h.object_mass_kg * 9.81);

  // MuJoCo: the same scene
  Eigen::VectorXd kp = Eigen::VectorXd::Constant(hand.dof(), h.kp), kd = Eigen::VectorXd::Constant(hand.dof(), h.kd);
  const std::string xml = mjcf_from_scene(spec, hand, kp, kd);
  if (!mjcf_dir.empty()) {
    std::string file = h.name + "_" + std::to_string(obstacles) + ".xml";
    std::replace(file.begin(), file.end(), ' ', '_');
    const std::filesystem::path path = std::filesystem::path(mjcf_dir) / file;
    std::ofstream out(path);
    if (!(out << xml)) throw std::runtime_error("mujoco_bench: --write-mjcf: cannot write " + path.string());
  }
  const MjModelPtr m = load_mjcf(xml);
  const MjDataPtr d(mj_makeData(m.get()));
  MujocoPd pd{Eigen::VectorXd::Zero(hand.dof()), Eigen::VectorXd::Zero(hand.dof()), kp, kd};
  const auto dof = [&](const std::string& joint) {
    const int i = hand.dof_index(joint);
    if (i < 0) throw std::invalid_argument("mujoco_bench: " + h.name + ": no actuated joint named " + joint);
    return i;
  };
  for (const auto& [name, v] : spec.hand.initial_q) pd.q0[dof(name)] = v;
  pd.q1 = pd.q0;
  for (const auto& [name, v] : h.target) pd.q1[dof(name)] = v;
  for (const control::Joint& j : hand.joints())
    if (j.dof >= 0)
      d->qpos[m->jnt_qposadr[mj_name2id(m.get(), mjOBJ_JOINT, mj_joint_name(j.name).c_str())]] = j.position(pd.q0);
  const int mj_object = mj_name2id(m.get(), mjOBJ_BODY, mj_object_name("object").c_str());
  mj_forward(m.get(), d.get());
  const auto mj_object_p = [&] {
    return Eigen::Vector3d(d->xpos[3 * mj_object], d->xpos[3 * mj_object + 1], d->xpos[3 * mj_object + 2]);
  };
  const auto bt_object_p = [&] { return to_eigen(bt_object.getWorldTransform().getOrigin()); };

  const int n_sub = world.substeps_per_tick();
  const double period_s = world.control_period_s();
  const auto mj_tick = [&] {
    pd.set_ctrl(d->time, *d);  // at the tick's start, as the controller
    for (int s = 0; s < n_sub; ++s) mj_step(m.get(), d.get());
  };

  // close and settle, untimed; the pull from kPullStartS (the Bullet scene's disturbance)
  const int untimed_ticks = static_cast<int>(std::lround(kTimingStartS / period_s));
  for (int k = 0; k < untimed_ticks; ++k) {
    sim.step();
    if (d->time + 0.5 * m->opt.timestep >= kPullStartS) d->xfrc_applied[6 * mj_object + 2] = pull.z();
    mj_tick();
  }
  r.bullet_hold.p_timed = bt_object_p();
  r.mujoco_hold.p_timed = mj_object_p();

  // timed: rounds of one chunk per loop, the order rotating
  const int chunk_ticks = static_cast<int>(std::lround(kChunkS / period_s));
  const int rounds = std::max(1, static_cast<int>(std::lround(seconds / kChunkS)));
  long mj_steps = 0, mj_iterations = 0;
  for (int round = 0; round < rounds; ++round)
    for (int slot = 0; slot < 3; ++slot) {
      const int loop = (slot + round) % 3;
      const double t0 = thread_cpu_s();
      if (loop == 0) {
        for (int s = 0; s < chunk_ticks * n_sub; ++s) {
          bt_object.applyCentralForce(pull);
          world.bare_substep();
        }
      } else if (loop == 1) {
        for (int k = 0; k < chunk_ticks; ++k) sim.step();
      } else {
        for (int k = 0; k < chunk_ticks; ++k) {
          for (int s = 0; s < n_sub; ++s) {
            mj_step(m.get(), d.get());
            mj_iterations += d->solver_iter;
          }
        }
        mj_steps += static_cast<long>(chunk_ticks) * n_sub;
      }
      const double cpu = thread_cpu_s() - t0;
      Loop& l = loop == 0 ? r.bare : loop == 1 ? r.closed : r.mujoco;
      l.cpu_s += cpu;
      l.sim_s += chunk_ticks * period_s;
      if (loop == 2)
        r.mujoco_hold.note(mj_object_p());
      else
        r.bullet_hold.note(bt_object_p());
    }
  if (sim.finished()) r.error = "the Bullet task ended during the run (" + sim.task_outcome() + ")";

  // what the engines saw at the end
  sim.step();
  mj_step(m.get(), d.get());
  r.bullet_contacts = sim.ground_truth().contacts.size();
  r.mujoco_contacts = d->ncon;
  r.mujoco_iterations = static_cast<double>(mj_iterations) / static_cast<double>(std::max(1L, mj_steps));
  for (int w = 0; w < mjNWARNING; ++w)
    if (d->warning[w].number > 0)
      r.error += (r.error.empty() ? "" : "; ") + std::string("MuJoCo warning ") + std::to_string(w) + " (" +
                 std::to_string(d->warning[w].number) + " times)";
  // what holds the object, and no post may touch the hand or the object, in either engine
  const std::vector<int> link_finger = link_fingers(hand);
  for (const sim::ContactPoint& c : sim.ground_truth().contacts) {
    if (c.a.kind == sim::BodyRef::Kind::kObstacle || c.b.kind == sim::BodyRef::Kind::kObstacle)
      r.posts_touched = "Bullet";
    if (c.a.kind != sim::BodyRef::Kind::kObject && c.b.kind != sim::BodyRef::Kind::kObject) continue;
    const sim::BodyRef& other = c.a.kind == sim::BodyRef::Kind::kObject ? c.b : c.a;
    if (other.kind != sim::BodyRef::Kind::kHandLink)
      r.bullet_hold.touch_other(sim::to_string(other.kind));
    else if (const int f = link_finger[static_cast<std::size_t>(other.index)]; f >= 0)
      r.bullet_hold.fingers.insert(f);
    else
      r.bullet_hold.touch_other(hand.links()[static_cast<std::size_t>(other.index)].name);
  }
  std::vector<int> body_link(static_cast<std::size_t>(m->nbody), -1);
  for (std::size_t l = 0; l < hand.links().size(); ++l)
    if (const int b = mj_name2id(m.get(), mjOBJ_BODY, mj_link_body_name(hand.links()[l].name).c_str()); b >= 0)
      body_link[static_cast<std::size_t>(b)] = static_cast<int>(l);
  for (int i = 0; i < d->ncon; ++i) {
    const int g[2] = {d->contact[i].geom1, d->contact[i].geom2};
    for (int k = 0; k < 2; ++k) {
      const std::string name = mj_id2name(m.get(), mjOBJ_GEOM, g[k]) ? mj_id2name(m.get(), mjOBJ_GEOM, g[k]) : "";
      if (name.rfind("obstacle:", 0) == 0) r.posts_touched += r.posts_touched.empty() ? "MuJoCo" : ", MuJoCo";
    }
    for (int k = 0; k < 2; ++k) {
      if (m->geom_bodyid[g[k]] != mj_object) continue;
      const int other = m->geom_bodyid[g[1 - k]];
      const int link = body_link[static_cast<std::size_t>(other)];
      if (link < 0)
        r.mujoco_hold.touch_other(other == 0 ? "table or post" : mj_id2name(m.get(), mjOBJ_BODY, other));
      else if (const int f = link_finger[static_cast<std::size_t>(link)]; f >= 0)
        r.mujoco_hold.fingers.insert(f);
      else
        r.mujoco_hold.touch_other(hand.links()[static_cast<std::size_t>(link)].name);
    }
  }
  return r;
}

std::string fixed(double v, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

void print_header() {
  std::printf(
      "| hand | posts | contacts Bullet / MuJoCo | fingers on object Bullet / MuJoCo | drift mm Bullet / MuJoCo "
      "| bare Bullet | closed loop | MuJoCo | MuJoCo solver iterations | Bullet / MuJoCo | closed / bare |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
}

void print_row(const CaseResult& r) {
  if (r.bare.sim_s == 0.0) {
    std::printf("| %s | %d | error: %s |\n", r.name.c_str(), r.obstacles, r.error.c_str());
    std::fflush(stdout);
    return;
  }
  const bool bt_held = r.bullet_hold.held(), mj_held = r.mujoco_hold.held();
  std::string ratio = fixed(r.bare.ms_per_s() / r.mujoco.ms_per_s(), 2);
  if (!bt_held || !mj_held) {
    ratio = "none:";
    if (!bt_held) ratio += " Bullet drops the object (" + r.bullet_hold.why_not() + ")";
    if (!mj_held) ratio += " MuJoCo drops the object (" + r.mujoco_hold.why_not() + ")";
  }
  std::printf("| %s | %d | %zu / %d | %zu / %zu | %.2f / %.2f | %.0f | %.0f | %.0f | %.1f | **%s** | %.2f |",
              r.name.c_str(), r.obstacles, r.bullet_contacts, r.mujoco_contacts, r.bullet_hold.fingers.size(),
              r.mujoco_hold.fingers.size(), 1e3 * r.bullet_hold.drift_m, 1e3 * r.mujoco_hold.drift_m, r.bare.ms_per_s(),
              r.closed.ms_per_s(), r.mujoco.ms_per_s(), r.mujoco_iterations, ratio.c_str(),
              r.closed.ms_per_s() / r.bare.ms_per_s());
  if (!r.posts_touched.empty()) std::printf(" posts touch the hand or object in %s", r.posts_touched.c_str());
  if (!r.error.empty()) std::printf(" %s", r.error.c_str());
  std::printf("\n");
  std::fflush(stdout);
}

}  // namespace
}  // namespace dexphase::bench

int main(int argc, char** argv) {
  using namespace dexphase::bench;
  double seconds = 2.0;
  int bullet_iterations = 50;  // the shipped scenes' physics.solver_iterations
  std::string filter, mjcf_dir;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--seconds" && has_value) {
      seconds = std::atof(argv[++i]);
      if (!(seconds > 0.0)) {
        std::fprintf(stderr, "mujoco_bench: --seconds: expected a positive number of simulated seconds, got \"%s\"\n",
                     argv[i]);
        return 2;
      }
    } else if (a == "--bullet-iterations" && has_value) {
      bullet_iterations = std::atoi(argv[++i]);
      if (bullet_iterations < 1) {
        std::fprintf(stderr, "mujoco_bench: --bullet-iterations: expected a positive whole number, got \"%s\"\n",
                     argv[i]);
        return 2;
      }
    } else if (a == "--filter" && has_value) {
      filter = argv[++i];
    } else if (a == "--write-mjcf" && has_value) {
      mjcf_dir = argv[++i];
    } else {
      std::fprintf(stderr,
                   "usage: mujoco_bench [--seconds S] [--bullet-iterations N] [--filter TEXT] [--write-mjcf DIR]\n");
      return 2;
    }
  }
  std::printf(
      "mujoco_bench: MuJoCo %s; Bullet %d solver iterations; %.1f simulated s per loop and case, in %.0f ms "
      "chunks; costs in ms of CPU per simulated second\n\n",
      mj_versionString(), bullet_iterations, seconds, 1e3 * kChunkS);
  print_header();
  int failures = 0;
  for (const HandCase& h : hand_cases())
    for (int obstacles : {0, 20, 100}) {
      const std::string name = h.name + " " + std::to_string(obstacles);
      if (!filter.empty() && name.find(filter) == std::string::npos) continue;
      CaseResult r;
      try {
        r = run_case(h, obstacles, seconds, bullet_iterations, mjcf_dir);
      } catch (const std::exception& e) {
        r.name = h.name;
        r.obstacles = obstacles;
        r.error = e.what();
      }
      const bool held = r.bare.sim_s > 0.0 && r.bullet_hold.held() && r.mujoco_hold.held();
      failures += r.error.empty() && held ? 0 : 1;
      print_row(r);
    }
  return failures == 0 ? 0 : 1;
}

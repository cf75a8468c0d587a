#include "lab/experiment.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>

#include "dexphase/record/event_confidences.hpp"
#include "dexphase/record/signal_log.hpp"
#include "dexphase/record/task_signals.hpp"
#include "dexphase/hil/operator_stop.hpp"
#include "dexphase/control/model/geometry.hpp"
#include "dexphase/sim/simulation.hpp"

namespace dexphase::apps::experiment {

namespace fs = std::filesystem;

namespace {

// Where a post like the scene's, standing as event_overrides puts it, meets the right
// finger, and how fast that point moves with the object: the finger at the carry's start
// (its true joint positions) against a post 10 mm beyond the knuckle's links in the
// controller's geometry (FCL, the links' collision shapes), and the grasp's kinematics
// (the joint rates that move the fingertip with the object, J_tip^+ v).
bool measure_post_contact(const sim::Simulation& s, const control::Finger& fg, CarryStart& c, std::string& error) {
  const control::HandModel& hand = s.world().hand();
  const control::SceneSpec& scene = s.world().scene();
  control::ObstacleSpec post;
  for (const control::ObstacleSpec& o : scene.obstacles)
    if (o.name == "post") post = o;
  if (post.name.empty()) {
    error = "the scene has no obstacle `post`";
    return false;
  }
  post.waypoints.clear();
  const Eigen::Vector3d& size = post.shape.size_m;
  const double ref = c.knuckle_W.x() + c.link_radius + 0.01;  // the post's near face, clear of the finger
  post.pose.position = Eigen::Vector3d(ref + 0.5 * size.x(), c.knuckle_W.y(), c.knuckle_W.z() - 0.005 + 0.5 * size.z());
  control::TableSpec no_table;
  no_table.present = false;
  control::Geometry geometry(hand, {post}, no_table);
  std::vector<Eigen::Isometry3d> X_BL(hand.links().size());
  const Eigen::VectorXd q = s.ground_truth().q;
  hand.forward_kinematics(q, X_BL);
  const Eigen::Isometry3d X_WB = s.world().X_WB();
  geometry.update(X_WB, X_BL, 0.0);
  int nearest = -1;
  double d = std::numeric_limits<double>::infinity();
  for (int link : fg.links)
    if (geometry.distance(link, 0) < d) {
      d = geometry.distance(link, 0);
      nearest = link;
    }
  if (nearest < 0 || !std::isfinite(d)) {
    error = "the post's place could not be measured (no finger link near it)";
    return false;
  }
  c.post_contact_x = ref - d;
  // the contact point's velocity when the fingertip moves with the object along x
  const Eigen::Vector3d p_W = geometry.nearest_on_link_W(nearest, 0);
  const Eigen::Vector3d p_L = (X_WB * X_BL[static_cast<std::size_t>(nearest)]).inverse() * p_W;
  Eigen::Matrix<double, 3, Eigen::Dynamic> J_c(3, hand.dof()), J_t(3, hand.dof());
  hand.point_jacobian(X_BL, nearest, p_L, J_c);
  hand.point_jacobian(X_BL, fg.tip_link, fg.p_tip_L, J_t);
  const Eigen::Vector3d v_B = X_WB.linear().transpose() * Eigen::Vector3d::UnitX();
  const Eigen::VectorXd qd = J_t.completeOrthogonalDecomposition().solve(v_B);
  c.post_speed_ratio = (X_WB.linear() * (J_c * qd)).x();
  if (!(c.post_speed_ratio > 0.05)) {
    error = "the right finger does not move towards the post with the object";
    return false;
  }
  return true;
}

}  // namespace

std::optional<CarryStart> probe(const Figure4Args& args, const std::string& object, std::string& error) {
  RunSpec r{kNone, 0.01, object, 1, ""};
  auto scene = load(args.scene, base_overrides(args, r), error);
  if (!scene) return std::nullopt;
  sim::Simulation s(*scene);
  const control::Phase* carry = s.executive().task().find_phase(kCarryPhase);
  if (!carry) {
    error = args.scene + ": the task has no phase `" + kCarryPhase + "`";
    return std::nullopt;
  }
  const control::Phase& carry_phase = *carry;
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
        if (sh.type != control::Shape::Type::kBox && sh.type != control::Shape::Type::kMesh)
          c.link_radius = std::max(c.link_radius, sh.size.x());
    }
    if (!measure_post_contact(s, fg, c, error)) return std::nullopt;
    return c;
  }
  error = "the carry phase never started (outcome " + s.task_outcome() + ")";
  return std::nullopt;
}

double truth_onset(const std::string& event, const sim::GroundTruth& gt, double t_pull) {
  for (const sim::SubstepTruth& st : gt.substeps) {
    if (event == "object_world_contact" && st.object_world_contact) return st.t_s;
    if (event == "link_collision" && st.link_world_contact) return st.t_s;
    if (event == "object_slip" && st.t_s > t_pull && st.max_slip_m_per_s >= kSlipOnset) return st.t_s;
  }
  return std::numeric_limits<double>::quiet_NaN();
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
  const control::Phase* carry = task.find_phase(kCarryPhase);
  if (!carry) {
    res.error = args.scene + ": the task has no phase `" + kCarryPhase + "`";
    return res;
  }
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
  const control::Phase& carry_phase = *carry;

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
      if (scene->spec.disturbances[i].name ==
          (r.event == "object_slip" ? (r.variant == "smooth" ? "creep" : "pull") : "strike"))
        return static_cast<int>(i);
    return -1;
  }();
  std::vector<double> preparatory;
  for (const std::string& e : kEvents)
    for (const control::EventSpec& es : scene->spec.task.events)
      if (es.name == e) preparatory.push_back(es.preparatory);
  record::EventConfidences conf(task);
  const control::PhaseIndex carry_index = carry_phase.index();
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
    // the first commit out of the carry phase by one of the four events
    conf.update();
    const control::Phase::Commitment* k = conf.new_commitment(carry_index);
    if (k && k->event.is_valid() && res.committed.empty()) {
      const std::string& name = task.event_names()[static_cast<std::size_t>(k->event)];
      if (std::find(kEvents.begin(), kEvents.end(), name) != kEvents.end()) {
        res.committed = name;
        res.commit_sim_t = std::chrono::duration<double>(k->t).count();
      }
    }
    Sample smp;
    smp.t = dm.t_s();
    for (int e : event_index) smp.conf.push_back(conf.values()[static_cast<std::size_t>(e)]);
    // an alert: a confidence at its preparatory threshold while the carry watches it
    if (carry_phase.active() || carrying)
      for (std::size_t i = 0; i < smp.conf.size() && i < preparatory.size(); ++i)
        if (smp.conf[i] >= preparatory[i] && res.committed.empty() &&
            std::find(res.alerts.begin(), res.alerts.end(), kEvents[i]) == res.alerts.end())
          res.alerts.push_back(kEvents[i]);
    res.trace.push_back(std::move(smp));

    // the true event: the first substep in which it shows (carry phase on)
    if (carry_phase.active()) carrying = true;
    if (!carrying || !std::isnan(truth_t)) return;
    if (r.event == "object_slip" && strike < 0) return;
    const double t_pull = strike >= 0 ? scene->spec.disturbances[static_cast<std::size_t>(strike)].t : 0.0;
    truth_t = truth_onset(r.event, sim.ground_truth(), t_pull);
  });
  // the strike's time is the scripted one: it acts in the first substep that ends after it
  if (r.event == "mechanical_disturbance" && strike >= 0) {
    const double t = scene->spec.disturbances[static_cast<std::size_t>(strike)].t;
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

}  // namespace dexphase::apps::experiment

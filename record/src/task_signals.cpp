#include "dexphase/record/task_signals.hpp"

#include <algorithm>

#include "dexphase/control/model/geometry.hpp"

namespace dexphase::record {

using namespace control;  // the framework's types, whose runs this records

TaskSignals::TaskSignals(const Executive& exec, SignalLog& log, SignalColumns columns)
    : exec_(exec), log_(log), hand_columns_(columns == SignalColumns::kAll), conf_(exec.task()) {
  const Task& task = exec.task();
  const DataManager& dm = exec.data();
  const HandModel& hand = dm.hand();

  t_ = log.add_column("t");
  std::vector<std::string> phase_names;
  for (const auto& p : task.phases()) phase_names.push_back(p->name());
  phase_ = log.add_index_column("phase", phase_names);
  for (const auto& p : task.phases()) {
    const auto* m = dynamic_cast<const ManagerPhase*>(p.get());
    if (!m || m->chains().size() < 2) continue;
    for (const Chain* c : m->chains())
      chains_.push_back({c, log.add_index_column("phase." + m->name() + "." + c->name(), phase_names)});
  }

  // columns of a kind are consecutive: remember the first of each
  conf0_ = static_cast<int>(log.columns());
  for (const std::string& e : task.event_names()) log.add_column("conf." + e);

  const std::vector<std::string> joints = hand_columns_ ? hand.dof_names() : std::vector<std::string>{};
  const std::vector<Finger> fingers = hand_columns_ ? hand.fingers() : std::vector<Finger>{};
  q0_ = static_cast<int>(log.columns());
  for (const char* s : {"q.", "qd.", "tau."})
    for (const std::string& j : joints) log.add_column(s + j);
  cmd0_ = static_cast<int>(log.columns());
  for (const char* s : {"cmd.tau_ff.", "cmd.q_des.", "cmd.qd_des.", "cmd.kp.", "cmd.kd."})
    for (const std::string& j : joints) log.add_column(s + j);

  force0_ = static_cast<int>(log.columns());
  for (const Finger& f : fingers)
    for (const char* a : {".x", ".y", ".z"}) log.add_column("tip_force." + f.name + a);
  skin0_ = static_cast<int>(log.columns());
  for (const Finger& f : fingers) log.add_column("skin_peak." + f.name);
  stress0_ = static_cast<int>(log.columns());
  for (const Finger& f : fingers) log.add_column("stress_rate." + f.name);

  feature0_ = static_cast<int>(log.columns());
  for (const std::string& f : dm.feature_names()) log.add_column("feature." + f);

  if (const Geometry* g = dm.geometry()) {
    clearance0_ = static_cast<int>(log.columns());
    for (int l = 0; l < g->link_count(); ++l) {
      if (!g->link_has_shapes(l)) continue;
      clearance_links_.push_back(l);
      log.add_column("clearance." + hand.links()[static_cast<std::size_t>(l)].name);
    }
    clearance_min_ = log.add_column("clearance.min");
  }
}

const Phase* TaskSignals::first_active_action(const Phase& p) const {
  if (!p.active()) return nullptr;
  if (p.type() == PhaseType::kAction) return &p;
  const auto& m = static_cast<const ManagerPhase&>(p);
  for (const Chain* c : m.chains())
    if (const Phase* a = c->active())
      if (const Phase* found = first_active_action(*a)) return found;
  return nullptr;
}

void TaskSignals::sample(std::chrono::nanoseconds t) {
  const Task& task = exec_.task();
  const DataManager& dm = exec_.data();
  const SensorFrame& s = dm.sensors();
  const HandCommand& cmd = exec_.command();

  log_.set(t_, std::chrono::duration<double>(t).count());
  const Phase* active = nullptr;
  if (exec_.status() == Executive::Status::kSafe) active = task.safe_phase();
  else active = first_active_action(task.root());
  log_.set(phase_, active ? active->index() : -1);
  for (const ChainColumn& c : chains_) {
    const Phase* a = c.chain->active();
    log_.set(c.column, a ? a->index() : -1);
  }

  conf_.update();
  const std::vector<double>& conf = conf_.values();
  for (std::size_t i = 0; i < conf.size(); ++i) log_.set(conf0_ + static_cast<int>(i), conf[i]);

  const int n = hand_columns_ ? static_cast<int>(s.q.size()) : 0;
  for (int j = 0; j < n; ++j) {
    log_.set(q0_ + j, s.q[j]);
    log_.set(q0_ + n + j, s.qd[j]);
    log_.set(q0_ + 2 * n + j, s.tau[j]);
    log_.set(cmd0_ + j, cmd.tau_ff[j]);
    log_.set(cmd0_ + n + j, cmd.q_des[j]);
    log_.set(cmd0_ + 2 * n + j, cmd.qd_des[j]);
    log_.set(cmd0_ + 3 * n + j, cmd.kp[j]);
    log_.set(cmd0_ + 4 * n + j, cmd.kd[j]);
  }
  const int nf = hand_columns_ ? static_cast<int>(s.tip_force.cols()) : 0;
  for (int f = 0; f < nf; ++f) {
    for (int a = 0; a < 3; ++a) log_.set(force0_ + 3 * f + a, s.tip_force(a, f));
    log_.set(skin0_ + f, s.skin_accel.cols() > 0 ? s.skin_accel.row(f).cwiseAbs().maxCoeff() : 0.0);
    log_.set(stress0_ + f, s.stress_rate[f]);
  }
  const auto& values = dm.feature_values();
  for (std::size_t i = 0; i < values.size(); ++i) log_.set(feature0_ + static_cast<int>(i), values[i]);

  if (clearance_min_ >= 0) {
    if (const Geometry* g = dm.geometry()) {
      for (std::size_t i = 0; i < clearance_links_.size(); ++i)
        log_.set(clearance0_ + static_cast<int>(i), g->link_clearance(clearance_links_[i]));
      log_.set(clearance_min_, g->min_clearance());
    }
  }
}

}  // namespace dexphase::record

#include "dexphase/sim/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "dexphase/control/core/registry.hpp"
#include "dexphase/control/setup/make_executive.hpp"

namespace dexphase::sim {

const char* to_string(Outcome o) {
  switch (o) {
    case Outcome::kRunning: return "running";
    case Outcome::kSuccess: return "success";
    case Outcome::kFailure: return "failure";
    case Outcome::kAborted: return "aborted";
  }
  return "?";
}

namespace {

const control::SceneSpec& checked_spec(const control::LoadedScene& scene) {
  if (!scene.ok()) throw std::invalid_argument("sim::Simulation: the scene has errors: " + scene.spec.file);
  if (!scene.hand) throw std::invalid_argument("sim::Simulation: the scene was loaded without its hand model");
  return scene.spec;
}

}  // namespace

Simulation::Simulation(const control::LoadedScene& scene, const SimulationOptions& options)
    : Simulation(checked_spec(scene), *scene.hand, options) {}

Simulation::Simulation(const control::SceneSpec& spec, const control::HandModel& hand, const SimulationOptions& options)
    : world_(std::make_unique<World>(spec, hand)), hand_(std::make_unique<SimHand>(*world_)) {
  const control::Registry& registry = options.registry ? *options.registry : control::Registry::builtin();
  control::SceneExecutive built = control::make_executive(world_->scene(), world_->hand(), hand_->layout(), registry);
  geometry_ = std::move(built.geometry);
  executive_ = std::move(built.executive);
  frame_.resize(hand_->layout());
  duration_s_ = options.duration_s > 0.0 ? options.duration_s : spec.duration_s;
  stalls_ = options.plant_stalls;
  std::string why;
  hand_->activate(&why);
  // the signal log's names of the object state checked after each step (gt_object.*)
  for (const control::ObjectSpec& o : world_->scene().objects)
    for (const char* k : {".x", ".y", ".z", ".qw", ".vx", ".vy", ".vz"})
      object_columns_.push_back("gt_object." + o.name + k);
}

Simulation::~Simulation() = default;

std::string Simulation::task_outcome() const { return executive_->outcome_name(); }

bool Simulation::step() {
  if (finished()) return false;
  if (stall_left_ == 0 && next_stall_ < stalls_.size() && world_->time_s() >= stalls_[next_stall_].t_s)
    stall_left_ = std::max(stalls_[next_stall_++].ticks, 0);
  if (stall_left_ == 0) hand_->read(frame_);  // stalled: the last frame again
  const std::chrono::nanoseconds t = world_->stamp() + stall_offset_;
  const control::HandCommand& cmd = executive_->tick(t, frame_);
  hand_->write(cmd);
  if (stall_left_ > 0) {
    --stall_left_;
    stall_offset_ += std::chrono::nanoseconds(std::llround(world_->control_period_s() * 1e9));
  } else {
    world_->step(hand_->command());
  }
  ++ticks_;
  check_objects(t);
  check_end();
  if (callback_) callback_(*this);
  return true;
}

void Simulation::check_objects(std::chrono::nanoseconds t) {
  const std::vector<ObjectState>& objects = world_->ground_truth().objects;
  for (std::size_t i = 0; i < objects.size() && 7 * i + 6 < object_columns_.size(); ++i) {
    const ObjectState& o = objects[i];
    // position, orientation (any entry of the rotation: the quaternion's columns), velocity
    int bad = -1;
    double value = 0.0;
    for (int a = 0; a < 3 && bad < 0; ++a)
      if (!std::isfinite(o.X_WO.translation()[a])) bad = a, value = o.X_WO.translation()[a];
    for (int k = 0; k < 9 && bad < 0; ++k)
      if (!std::isfinite(o.X_WO.linear().data()[k])) bad = 3, value = o.X_WO.linear().data()[k];
    for (int a = 0; a < 3 && bad < 0; ++a)
      if (!std::isfinite(o.v_W[a])) bad = 4 + a, value = o.v_W[a];
    if (bad >= 0) {
      executive_->fault_non_finite(t, object_columns_[7 * i + static_cast<std::size_t>(bad)].c_str(), value);
      return;
    }
  }
}

void Simulation::check_end() {
  if (executive_->finished()) {
    if (executive_->status() == control::Executive::Status::kSafe) outcome_ = Outcome::kAborted;
    // the name by reference: the tick that ends the task allocates nothing either
    else outcome_ = executive_->task().outcome_name(executive_->outcome()) == control::kSuccessOutcome
                        ? Outcome::kSuccess
                        : Outcome::kFailure;
    return;
  }
  // half a physics step of slack against rounding of the duration
  if (world_->time_s() >= duration_s_ - 0.5 * world_->physics_dt_s()) outcome_ = Outcome::kAborted;
}

Outcome Simulation::run(double duration_s) {
  if (duration_s > 0.0) {
    duration_s_ = duration_s;
    if (outcome_ == Outcome::kAborted && !executive_->finished()) outcome_ = Outcome::kRunning;
  }
  while (step()) {
  }
  return outcome_;
}

}  // namespace dexphase::sim

#include "dexphase/sim/simulation.hpp"

#include <stdexcept>

#include "dexphase/control/registry.hpp"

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
  control::ExecutiveOptions eo;
  eo.gravity_B = world_->X_WB().linear().transpose() * spec.physics.gravity_m_per_s2;
  const control::Registry& registry = options.registry ? *options.registry : control::Registry::builtin();
  executive_ = std::make_unique<control::Executive>(world_->scene().task, world_->hand(), hand_->layout(), registry, eo);
  frame_.resize(hand_->layout());
  duration_s_ = options.duration_s > 0.0 ? options.duration_s : spec.duration_s;
  std::string why;
  hand_->activate(&why);
}

Simulation::~Simulation() = default;

std::string Simulation::task_outcome() const { return executive_->outcome_name(); }

bool Simulation::step() {
  if (finished()) return false;
  hand_->read(frame_);
  const control::HandCommand& cmd = executive_->tick(world_->stamp(), frame_);
  hand_->write(cmd);
  world_->step(hand_->command());
  ++ticks_;
  check_end();
  if (callback_) callback_(*this);
  return true;
}

void Simulation::check_end() {
  if (executive_->finished()) {
    if (executive_->status() == control::Executive::Status::kSafe) outcome_ = Outcome::kAborted;
    else outcome_ = executive_->outcome_name() == control::kSuccessOutcome ? Outcome::kSuccess : Outcome::kFailure;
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

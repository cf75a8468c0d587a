// Test support: build TaskSpecs in code, and a scripted hand whose sensor readings are
// functions of time. A test double for unit tests of the phase/event core only.
#pragma once

#include <yaml-cpp/yaml.h>

#include <functional>
#include <string>
#include <vector>

#include "dexphase/control/core/hand_backend.hpp"
#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/control/spec/task_spec.hpp"

namespace dexphase::testing {

using namespace dexphase::control;

inline PluginSpec plugin(const std::string& yaml, const std::string& path = "test") {
  PluginSpec p;
  p.params = YAML::Load(yaml);
  p.type = p.params["type"].as<std::string>();
  p.path = path;
  return p;
}

inline TargetSpec to_phase(const std::string& name) { return {TargetSpec::Kind::kPhase, name, {}}; }
inline TargetSpec to_outcome(const std::string& name) { return {TargetSpec::Kind::kOutcome, name, {}}; }

class TaskBuilder {
 public:
  TaskBuilder() { spec_.root = "Top"; }

  TaskBuilder& feature(const std::string& name, const std::string& yaml) {
    FeatureSpec f;
    f.name = name;
    f.impl = plugin(yaml, "task.features." + name);
    f.path = f.impl.path;
    spec_.features.push_back(f);
    return *this;
  }

  // An event with sensor terms {feature, weight, cdf} and context terms {feature, cdf}.
  TaskBuilder& event(const std::string& name, double prep, double commit, double hyst,
                     std::vector<EventTermSpec> sensor, std::vector<EventTermSpec> context = {}) {
    EventSpec e;
    e.name = name;
    e.preparatory = prep;
    e.commitment = commit;
    e.hysteresis = hyst;
    e.sensor = std::move(sensor);
    e.context = std::move(context);
    e.path = "task.events." + name;
    spec_.events.push_back(e);
    return *this;
  }

  PhaseSpec& action(const std::string& name, std::vector<std::string> fingers = {},
                    const std::string& law = "{type: joint_impedance, kp: 2.0, kd: 0.05}") {
    PhaseSpec p;
    p.name = name;
    p.type = PhaseType::kAction;
    p.fingers = std::move(fingers);
    if (!p.fingers.empty()) p.law = plugin(law, "task.phases." + name + ".law");
    p.path = "task.phases." + name;
    spec_.phases.push_back(p);
    return spec_.phases.back();
  }

  // chains: {name, entry, phases}
  PhaseSpec& manager(const std::string& name, std::vector<ChainSpec> chains) {
    PhaseSpec p;
    p.name = name;
    p.type = PhaseType::kManager;
    p.chains = std::move(chains);
    p.path = "task.phases." + name;
    spec_.phases.push_back(p);
    return spec_.phases.back();
  }

  PhaseSpec& phase(const std::string& name) {
    for (auto& p : spec_.phases)
      if (p.name == name) return p;
    throw std::runtime_error("no phase " + name);
  }

  TaskSpec& spec() { return spec_; }

 private:
  TaskSpec spec_;
};

inline ChainSpec chain(const std::string& name, const std::string& entry, std::vector<std::string> phases) {
  ChainSpec c;
  c.name = name;
  c.entry = entry;
  c.phases = std::move(phases);
  c.path = "chain." + name;
  return c;
}

inline ExitSpec exit_to(const std::string& event, TargetSpec to, int retries = -1, TargetSpec exhausted = {}) {
  ExitSpec e;
  e.event = event;
  e.to = std::move(to);
  e.retries = retries;
  e.exhausted = std::move(exhausted);
  e.path = "exit." + event;
  return e;
}

inline EventTermSpec term(const std::string& feature, Cdf cdf, double weight = 1.0) {
  EventTermSpec t;
  t.feature = feature;
  t.cdf = cdf;
  t.weight = weight;
  t.path = "term." + feature;
  return t;
}

// The paper's two planar fingers.
inline const HandModel& two_finger_hand() {
  static const HandModel hand = HandModel::from_urdf_file(DEXPHASE_SCENES_DIR "/hands/two_finger.urdf");
  return hand;
}

// Sensor readings as functions of time; everything else stays zero.
class ScriptedHand final : public HandBackend {
 public:
  using TipForce = std::function<double(double t_s)>;  // normal force along the tip z axis

  explicit ScriptedHand(const HandModel& hand, int skin_samples = 4) {
    layout_.dof = hand.dof();
    layout_.fingers = static_cast<int>(hand.fingers().size());
    layout_.skin_samples_per_tick = skin_samples;
    frame_.resize(layout_);
    force_.assign(static_cast<std::size_t>(layout_.fingers), [](double) { return 0.0; });
  }
  void set_force(int finger, TipForce f) { force_[static_cast<std::size_t>(finger)] = std::move(f); }
  // advance the script to time t (the test's "physics")
  void advance(double t_s) {
    t_s_ = t_s;
    for (int f = 0; f < layout_.fingers; ++f) frame_.tip_force(2, f) = force_[static_cast<std::size_t>(f)](t_s);
    frame_.stamp = std::chrono::nanoseconds(static_cast<std::int64_t>(t_s * 1e9));
    ++frame_.sequence;
  }

  SensorLayout layout() const override { return layout_; }
  bool activate(std::string*) override {
    state_ = HandState::kActive;
    return true;
  }
  void deactivate() override { state_ = HandState::kInactive; }
  HandState state() const override { return state_; }
  bool read(SensorFrame& out) override {
    out = frame_;
    return true;
  }
  bool write(const HandCommand& cmd) override {
    last_ = cmd;
    ++writes_;
    return state_ == HandState::kActive;
  }
  const HandCommand& last_command() const { return last_; }
  const SensorFrame& frame() const { return frame_; }

 private:
  SensorLayout layout_;
  SensorFrame frame_;
  std::vector<TipForce> force_;
  HandState state_ = HandState::kInactive;
  HandCommand last_;
  int writes_ = 0;
  double t_s_ = 0.0;
};

}  // namespace dexphase::testing

// Simulation: a loaded scene run in closed loop. Owns the World, the SimHand and the
// control::Executive (control::make_executive: with the workspace geometry attached when
// the task reads it), and runs one control tick at a time:
//
//   hand.read(frame) -> executive.tick(t, frame) -> hand.write(command) -> world.step(command)
//
// then calls the per-tick callback (if any). t is the simulated time at which the frame
// was sampled. A run ends when the executive finishes (its task reached an outcome or
// went to the safe phase) or when the duration passes. An object whose pose or velocity
// goes non-finite in a step is a fault (control::Executive::fault_non_finite, named by its
// gt_object.* column): the executive goes to the safe phase and the run ends aborted.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "dexphase/control/core/executive.hpp"
#include "dexphase/control/spec/scene_loader.hpp"
#include "dexphase/sim/sim_hand.hpp"
#include "dexphase/sim/world.hpp"

namespace dexphase::sim {

enum class Outcome {
  kRunning,
  kSuccess,  // the task ended with outcome "success"
  kFailure,  // the task ended with any other outcome
  kAborted,  // the duration passed first, or the executive went to the safe phase
};
const char* to_string(Outcome o);

// A stalled plant, as a remote loop has one (the hand side's process not scheduled for a
// while, docs/hil.md): from the first tick at or after `t_s` (world time) the world does not
// run for `ticks` control periods, while the controller ticks on with the last sensor frame
// (stale, as a session's controller gets it) and its clock advances; then the world resumes
// under the newest command. The world's time lags the task's by the stalls from then on.
struct PlantStall {
  double t_s = 0.0;
  int ticks = 0;
};

struct SimulationOptions {
  double duration_s = 0.0;  // > 0 overrides the scene's duration_s
  const control::Registry* registry = nullptr;  // null: control::Registry::builtin()
  std::vector<PlantStall> plant_stalls;  // in time order (fault injection; none by default)
};

class Simulation {
 public:
  using TickCallback = std::function<void(const Simulation&)>;

  // Throws std::invalid_argument when the scene has errors or no hand model; World's
  // exceptions; control::LoadError when the task does not compile.
  explicit Simulation(const control::LoadedScene& scene, const SimulationOptions& options = {});
  Simulation(const control::SceneSpec& spec, const control::HandModel& hand, const SimulationOptions& options = {});
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  // Called after each tick with the simulation in its post-tick state (not realtime: the
  // callback may log, allocate and write files; it runs outside the tick itself).
  void on_tick(TickCallback callback) { callback_ = std::move(callback); }

  // One control tick. Returns false, doing nothing, once the run has ended.
  bool step();
  // Tick until the run ends. duration_s > 0 replaces the run's duration first.
  Outcome run(double duration_s = 0.0);

  Outcome outcome() const { return outcome_; }
  // The task's own outcome name ("success", "failure", a custom one), "aborted" for the
  // safe phase, "running" before the end.
  std::string task_outcome() const;
  bool finished() const { return outcome_ != Outcome::kRunning; }
  double duration_s() const { return duration_s_; }
  double time_s() const { return world_->time_s(); }
  // how far the task's clock runs ahead of the world's: the plant stalls so far (s; 0
  // without SimulationOptions::plant_stalls)
  double task_lead_s() const { return std::chrono::duration<double>(stall_offset_).count(); }
  std::uint64_t ticks() const { return ticks_; }

  World& world() { return *world_; }
  const World& world() const { return *world_; }
  SimHand& hand() { return *hand_; }
  const SimHand& hand() const { return *hand_; }
  control::Executive& executive() { return *executive_; }
  const control::Executive& executive() const { return *executive_; }
  // the workspace geometry the executive reads, null when the task reads none
  const control::Geometry* geometry() const { return geometry_.get(); }
  const GroundTruth& ground_truth() const { return world_->ground_truth(); }
  // the frame the executive saw in the last tick, and the command it wrote
  const control::SensorFrame& frame() const { return frame_; }
  const control::HandCommand& command() const { return hand_->command(); }

 private:
  void check_objects(std::chrono::nanoseconds t);
  void check_end();

  std::unique_ptr<World> world_;
  std::unique_ptr<SimHand> hand_;
  std::unique_ptr<control::Geometry> geometry_;  // when the task reads it; outlives the executive
  std::unique_ptr<control::Executive> executive_;
  control::SensorFrame frame_;
  TickCallback callback_;
  double duration_s_ = 0.0;
  std::uint64_t ticks_ = 0;
  std::vector<PlantStall> stalls_;
  std::size_t next_stall_ = 0;
  int stall_left_ = 0;                        // control periods the world still waits
  std::chrono::nanoseconds stall_offset_{0};  // the task's clock ahead of the world's
  std::vector<std::string> object_columns_;  // 7 per object: .x .y .z .qw .vx .vy .vz
  Outcome outcome_ = Outcome::kRunning;
};

}  // namespace dexphase::sim

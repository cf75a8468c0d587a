// The Figure 5 measurement of a simulated run: samples the object/world force and the
// object's speed from ground truth every tick (into storage reserved up front, so the tick
// never allocates), then turns them and the executive's records into `figure5.*` metrics
// (record/transition_metrics.hpp; docs/outputs.md).
#pragma once

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "dexphase/control/core/executive.hpp"
#include "dexphase/control/spec/scene_spec.hpp"
#include "dexphase/record/transition_metrics.hpp"
#include "dexphase/sim/simulation.hpp"

namespace dexphase::apps {

class TransitionProbe {
 public:
  // Inactive (samples nothing, adds no metrics) when the scene names no transition.
  TransitionProbe(const control::SceneSpec& scene, const sim::Simulation& s) : spec_(scene.metrics.transition) {
    if (!spec_.present) return;
    for (std::size_t i = 0; i < scene.objects.size(); ++i)
      if (scene.objects[i].name == spec_.object) object_ = static_cast<int>(i);
    if (const control::Phase* p = s.executive().task().find_phase(spec_.phase)) phase_ = p->index();
    if (object_ < 0 || phase_ < 0) return;
    const std::size_t ticks = static_cast<std::size_t>(std::ceil(s.duration_s() * scene.task.control_rate_hz)) + 2;
    t_.reserve(ticks);
    force_.reserve(ticks);
    speed_.reserve(ticks);
  }

  // realtime: once per tick, after the world stepped
  void sample(const sim::GroundTruth& gt) {
    if (object_ < 0 || phase_ < 0 || t_.size() == t_.capacity()) return;
    const sim::ObjectState& o = gt.objects[static_cast<std::size_t>(object_)];
    t_.push_back(gt.t_s);
    force_.push_back(o.world_contact_force_W.norm());
    speed_.push_back(o.v_W.norm());
  }

  // `figure5.*` metrics (NaN ones left out); nothing when the transition never happened
  void append_metrics(const control::Executive& exec, std::vector<std::pair<std::string, double>>& metrics) const {
    if (object_ < 0 || phase_ < 0) return;
    const record::TransitionTimes times = record::transition_times(exec.recorder().records(), phase_);
    record::TransitionOptions options;
    options.target_force_n = spec_.force_n;
    options.band = spec_.band;
    if (!std::isnan(times.exit_t)) options.end_t = times.exit_t;
    const record::TransitionMeasures m =
        record::measure_transition({t_, force_, speed_}, times, options);
    metrics.emplace_back("figure5.target_force_n", spec_.force_n);
    for (auto& kv : record::transition_metric_list(times, m, "figure5.")) metrics.push_back(std::move(kv));
  }

 private:
  control::MetricsSpec::Transition spec_;
  int object_ = -1;
  int phase_ = -1;
  std::vector<double> t_, force_, speed_;
};

}  // namespace dexphase::apps

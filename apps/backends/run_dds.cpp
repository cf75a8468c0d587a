#include "backends/run_dds.hpp"

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>

#include "dexphase/bridge/dds/dds_hand.hpp"

namespace dexphase::apps {
namespace {

// The controller's side over Cyclone DDS: DdsHand (docs/hil.md).
class DdsTransport : public HilTransport {
 public:
  std::string backend() const override { return "dds"; }

  hil::ControllerLink* open(const HilSession& s, int& exit_code) override {
    const std::string problem = dds_security_problem(s.args.dds);
    if (!problem.empty()) {
      std::cerr << problem << "\n";
      exit_code = kExitBadInput;
      return nullptr;
    }
    const std::string naming = dds_naming_problem(s.args.dds, "dexphase run", &s.spec.dds);
    if (!naming.empty()) {
      std::cerr << naming << "\n";
      exit_code = kExitBadInput;
      return nullptr;
    }
    const bridge::dds::DdsOptions dds = dds_options(s.args.dds, &s.spec.dds);
    domain_ = s.args.dds.domain;
    where_ = dds_where(dds);
    try {
      hand_ = std::make_unique<bridge::dds::DdsHand>(dds, s.layout);
    } catch (const std::runtime_error& e) {
      std::cerr << "dexphase run: error: DDS: " << e.what() << "\n";
      exit_code = kExitFailure;
      return nullptr;
    }
    hand_->set_task(&s.task);
    return hand_.get();
  }

  std::string where() const override { return "DDS domain " + std::to_string(domain_) + ", " + where_; }

  void add_metrics(std::vector<std::pair<std::string, double>>& m) const override {
    m.push_back({"dds.deadline_misses", static_cast<double>(hand_->deadline_misses())});
    m.push_back({"dds.bad_samples", static_cast<double>(hand_->bad_samples())});
    m.push_back({"dds.foreign_states", static_cast<double>(hand_->foreign_states())});
  }

 private:
  int domain_ = 0;
  std::string where_;
  std::unique_ptr<bridge::dds::DdsHand> hand_;
};

}  // namespace

int run_dds(const SceneArgs& scene_args, double duration_s, const std::string& out_arg, const SignalArgs& signals,
            const HilArgs& args) {
  DdsTransport dds;
  return run_hil(scene_args, duration_s, out_arg, signals, args, dds);
}

}  // namespace dexphase::apps

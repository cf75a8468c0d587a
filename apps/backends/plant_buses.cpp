// The plant's side of the buses in the backend table: DDS (DdsPlantServer, docs/hil.md)
// and SocketCAN (CanPlantLink, docs/can-protocol.md).
#include <algorithm>
#include <chrono>
#include <iostream>
#include <memory>

#include "backends/backends.hpp"
#include "backends/dds_args.hpp"
#include "backends/run_can.hpp"
#include "dexphase/bridge/can/can_plant_link.hpp"
#include "dexphase/bridge/dds/dds_plant_server.hpp"

namespace dexphase::apps {
namespace {

class DdsPlantBus : public PlantBus {
 public:
  int check_args(const PlantArgs& args) override {
    // DDS Security's files first: nothing starts with an identity that cannot load
    const std::string problem = dds_security_problem(args.dds);
    if (!problem.empty()) {
      std::cerr << problem << "\n";
      return kExitBadInput;
    }
    return kExitOk;
  }

  int serve(const PlantArgs& args, const PlantServe& s, hil::PlantResult& result) override {
    const std::string naming = dds_naming_problem(args.dds, "dexphase plant", &s.spec.dds);
    if (!naming.empty()) {
      std::cerr << naming << "\n";
      return kExitBadInput;
    }
    const bridge::dds::DdsOptions dds = dds_options(args.dds, &s.spec.dds);
    std::unique_ptr<bridge::dds::DdsPlantServer> server;
    try {
      server = std::make_unique<bridge::dds::DdsPlantServer>(s.plant, s.hello, s.options, dds, s.log, s.advance);
    } catch (const std::runtime_error& e) {
      std::cerr << "dexphase plant: error: DDS: " << e.what() << "\n";
      return kExitFailure;
    }
    std::cout << "plant " << s.spec.name << ": serving hand " << s.model.name() << " (" << s.model.hash()
              << ") on DDS domain " << args.dds.domain << ", " << dds_where(dds) << ", " << s.options.rate_hz << " Hz" << std::endl;
    result = server->run(&s.stop);
    return kExitOk;
  }
};

class CanPlantBus : public PlantBus {
 public:
  int prepare(const PlantArgs& args, const control::SceneSpec& spec, const control::HandModel& model,
              const control::SensorLayout& layout, const hil::PlantOptions& options, double rate_hz) override {
    can_.socket.iface = args.iface;
    can_.socket.fd = args.fd;
    can_.liveliness_timeout =
        std::max<std::chrono::nanoseconds>(std::chrono::milliseconds(150), 2 * options.command_timeout);
    if (!load_can_key(args.can_key, "dexphase plant", args.iface, can_.key, std::cerr)) return kExitBadInput;
    const bridge::can::BusLayout bus = bridge::can::BusLayout::of(
        model, layout, args.fd ? bridge::can::BusKind::kFd : bridge::can::BusKind::kClassic, !can_.key.empty());
    std::string refusal = bridge::can::world_marks_problem(spec, bus.kind);
    if (refusal.empty()) refusal = can_budget_refusal(spec, bus, can_, rate_hz);
    if (!refusal.empty()) {
      std::cerr << "dexphase plant: error: " << refusal << "\n";
      return kExitBadInput;
    }
    const std::string problem = can_interface_problem(args.iface, args.fd);
    if (!problem.empty()) {
      std::cerr << "dexphase plant: error: " << problem << "\n";
      return kExitFailure;
    }
    return kExitOk;
  }

  int serve(const PlantArgs& args, const PlantServe& s, hil::PlantResult& result) override {
    try {
      link_ = std::make_unique<bridge::can::CanPlantLink>(s.model, s.layout, can_);
    } catch (const std::exception& e) {
      std::cerr << "dexphase plant: error: " << e.what() << "\n";
      return kExitFailure;
    }
    hil::PlantSession session(*link_, s.plant, s.hello, s.options, s.log, s.advance);
    std::cout << "plant " << s.spec.name << ": serving hand " << s.model.name() << " (" << s.model.hash() << ") on "
              << bridge::can::to_string(link_->bus().kind) << " " << args.iface << ", " << s.options.rate_hz
              << " Hz, "
              << (can_.key.empty() ? std::string("unauthenticated")
                                   : std::string("authenticated (") + link_->stats().authentication + ")")
              << std::endl;
    result = session.run(&s.stop);
    return kExitOk;
  }

  std::string log_fields() const override {
    if (!link_) return {};
    return ",\"can\":{\"rejects\":" + std::to_string(link_->stats().rejects) +
           ",\"error_frames\":" + std::to_string(link_->stats().error_frames) + "," + link_->stats().auth_json() + "}";
  }

  std::string end_note() const override {
    if (!link_) return {};
    const bridge::can::CanStats& st = link_->stats();
    if (!st.authentication) return ", CAN unauthenticated";
    return ", CAN frames refused " + std::to_string(st.auth.refused()) + " (bad MAC " + std::to_string(st.auth.bad_mac) +
           ", replay " + std::to_string(st.auth.replay) + ", missing MAC " + std::to_string(st.auth.missing) + ")";
  }

  std::string stats() const override { return link_ ? link_->stats().describe() + "\n" : std::string(); }

 private:
  bridge::can::CanOptions can_;
  std::unique_ptr<bridge::can::CanPlantLink> link_;
};

}  // namespace

std::unique_ptr<PlantBus> make_dds_plant_bus() { return std::make_unique<DdsPlantBus>(); }
std::unique_ptr<PlantBus> make_can_plant_bus() { return std::make_unique<CanPlantBus>(); }

}  // namespace dexphase::apps

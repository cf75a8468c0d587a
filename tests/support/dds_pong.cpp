// The hand side of a round trip in a process of its own: a DdsPlantLink (4 joints, 2
// fingers) that answers every command from its listener with a state echoing its sequence,
// as dds_bench's pong does; with DDS Security when a directory is given. Prints "ready"
// once the link exists and runs until killed.
//
//   dds_pong DOMAIN PREFIX [SECURITY_DIR]
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>

#include "dexphase/bridge/dds/dds_plant_server.hpp"
#include "dexphase/hil/rt_loop.hpp"

namespace {

using namespace dexphase;

struct Pong {
  bridge::dds::DdsPlantLink* link = nullptr;
  control::HandCommand cmd;
  control::SensorFrame frame;
};

void answer(void* arg) {
  auto* p = static_cast<Pong*>(arg);
  if (p->link->take_command(p->cmd)) {
    p->frame.stamp = hil::monotonic_now();
    p->frame.sequence = p->cmd.sequence;
    p->link->publish_state(p->frame, p->cmd.sequence, control::HandState::kActive);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 && argc != 4) {
    std::fprintf(stderr, "usage: dds_pong DOMAIN PREFIX [SECURITY_DIR]\n");
    return 2;
  }
  bridge::dds::DdsOptions o;
  o.domain = std::atoi(argv[1]);
  o.prefix = argv[2];
  o.config = std::string("file://") + DEXPHASE_DDS_LOOPBACK_CONFIG_FILE;
  if (argc == 4) o.security_dir = argv[3];
  control::SensorLayout layout;
  layout.dof = 4;
  layout.fingers = 2;
  layout.skin_samples_per_tick = 4;
  try {
    bridge::dds::DdsPlantLink link(o, layout);
    link.accept_session(1);
    Pong p;
    p.link = &link;
    p.cmd.resize(layout.dof);
    p.frame.resize(layout);
    link.set_command_hook(answer, &p);
    std::printf("ready\n");
    std::fflush(stdout);
    for (;;) pause();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds_pong: %s\n", e.what());
    return 1;
  }
}

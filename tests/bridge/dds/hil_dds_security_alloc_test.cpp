// What DDS Security costs the tick path in heap allocations: DdsHand::write (encode and
// dds_write, on the calling thread, as on the controller's tick) with the controller's
// identity, against a hand side in another process (tests/support/dds_pong.cpp, the
// plant's identity) that echoes each command: the network path, where Cyclone's crypto
// plugin protects each submessage (in one process Cyclone delivers locally and encodes
// nothing). Identities from scripts/make-lab-identities.sh: with the streams NONE
// (authentication and access control only) the writes allocate nothing; with the streams
// SIGN, Cyclone 0.10's crypto plugin allocates in every write (docs/hil.md: the streams'
// protection and the tick). Domain 74.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "dexphase/bridge/dds/dds_hand.hpp"
#include "support/alloc_counter.hpp"
#include "support/temp_root.hpp"

extern char** environ;

namespace dexphase {
namespace {

constexpr int kDomain = 74;

struct Counts {
  std::uint64_t writes = 0, echoed = 0, allocations = 0;
  bool started = false, answered = false;
  char error[256] = {};
};

// `n` round trips from a DdsHand with ids/controller to a pong with ids/plant; the
// allocations counted over the writes only
Counts round_trips(const std::string& ids, const std::string& prefix, int n) {
  Counts c;
  const std::string domain = std::to_string(kDomain), plant = ids + "/plant";
  char* argv[] = {const_cast<char*>(DEXPHASE_DDS_PONG), const_cast<char*>(domain.c_str()),
                  const_cast<char*>(prefix.c_str()), const_cast<char*>(plant.c_str()), nullptr};
  pid_t pong = 0;
  if (posix_spawn(&pong, DEXPHASE_DDS_PONG, nullptr, nullptr, argv, environ) != 0) return c;
  c.started = true;
  try {
    bridge::dds::DdsOptions o;
    o.domain = kDomain;
    o.prefix = prefix;
    o.security_dir = ids + "/controller";
    control::SensorLayout layout;
    layout.dof = 4;
    layout.fingers = 2;
    layout.skin_samples_per_tick = 4;
    bridge::dds::DdsHand hand(o, layout);
    hand.activate_without_handshake(1);
    control::HandCommand cmd;
    cmd.resize(4);
    control::SensorFrame frame;
    frame.resize(layout);
    // until the pong answers (discovery, authentication, key exchange); ctest's timeout bounds it
    for (int i = 0; i < 3000 && !c.answered; ++i) {
      cmd.sequence = 1;
      const std::uint64_t seen = hand.states_received();
      hand.write(cmd);
      c.answered = hand.wait_for_state(seen, std::chrono::milliseconds(20));
    }
    for (int i = 0; i < n + 100 && c.answered; ++i) {
      cmd.sequence = 2 + static_cast<std::uint64_t>(i);
      const std::uint64_t seen = hand.states_received();
      if (i < 100) {
        hand.write(cmd);  // warm-up: not counted
      } else {
        testing::CountAllocations count;
        hand.write(cmd);
        c.allocations += count.count();
        ++c.writes;
      }
      bool got = false;
      for (int tries = 0; tries < 50 && !got; ++tries) {
        hand.wait_for_state(seen, std::chrono::milliseconds(100));
        got = hand.read(frame) && hand.echoed_command_sequence() == cmd.sequence;
      }
      if (got && i >= 100) ++c.echoed;
    }
  } catch (const std::exception& e) {
    std::snprintf(c.error, sizeof c.error, "%s", e.what());
  }
  kill(pong, SIGKILL);
  waitpid(pong, nullptr, 0);
  return c;
}

// round_trips in a child process of its own: Cyclone's access control keeps one local
// permissions document per domain in a process, for the process's life (docs/hil.md), so
// each identity set gets a fresh process; this one creates no DDS entity.
Counts in_child(const std::string& ids, const std::string& prefix, int n) {
  Counts c;
  int fds[2];
  if (pipe(fds) != 0) return c;
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    const Counts r = round_trips(ids, prefix, n);
    const ssize_t w = write(fds[1], &r, sizeof r);
    _exit(w == static_cast<ssize_t>(sizeof r) ? 0 : 1);
  }
  close(fds[1]);
  if (read(fds[0], &c, sizeof c) != static_cast<ssize_t>(sizeof c)) std::snprintf(c.error, sizeof c.error, "no report");
  close(fds[0]);
  waitpid(pid, nullptr, 0);
  return c;
}

std::string identities(const std::string& root, const std::string& prefix, const char* streams) {
  const std::string ids = root + "/" + streams;
  const std::string cmd = "bash " DEXPHASE_SOURCE_DIR "/scripts/make-lab-identities.sh " + ids + " --prefix " +
                          prefix + " --domain " + std::to_string(kDomain) + " --streams " + streams + " >/dev/null";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return ids;
}

TEST(HilDdsSecurityAlloc, WriteWithUnprotectedStreamsAllocatesNothingWithSignedOnesCycloneAllocates) {
  ASSERT_TRUE(testing::AllocCounter::available()) << "allocation counter unavailable (sanitizer build)";
  const testing::TempRoot dir("dexphase_hil_dds_security_alloc");
  const std::string root = dir.path().string();
  // one after the other, each set with a prefix of its own, each in a process of its own
  const std::string none_ids = identities(root, "dexphase_secalloc_none", "NONE");
  const std::string sign_ids = identities(root, "dexphase_secalloc_sign", "SIGN");
  const Counts none = in_child(none_ids, "dexphase_secalloc_none", 1000);
  const Counts sign = in_child(sign_ids, "dexphase_secalloc_sign", 1000);
  for (const Counts* c : {&none, &sign}) {
    EXPECT_TRUE(c->started) << "the pong " << DEXPHASE_DDS_PONG << " started";
    EXPECT_STREQ(c->error, "") << "the controller's side";
    EXPECT_TRUE(c->answered) << "the pong answered";
  }
  std::printf("streams NONE: %llu allocations in %llu writes (%llu echoed); streams SIGN: %llu in %llu (%llu echoed)\n",
              static_cast<unsigned long long>(none.allocations), static_cast<unsigned long long>(none.writes),
              static_cast<unsigned long long>(none.echoed), static_cast<unsigned long long>(sign.allocations),
              static_cast<unsigned long long>(sign.writes), static_cast<unsigned long long>(sign.echoed));
  ASSERT_EQ(none.writes, 1000u);
  EXPECT_GE(none.echoed, 990u) << "the writes crossed to the other process and came back";
  // Authentication and access control add nothing per write: 0 in 1000 on an idle machine
  // and under stress-ng --cpu 2 alone. Once, with the whole suite running beside other
  // DDS sessions under stress-ng, 2 writes of 1000 allocated inside Cyclone (cause not
  // identified); a per-write cost, as with SIGN below, is 1000 or more.
  EXPECT_LE(none.allocations, 4u) << "authentication and access control add nothing to the write";
  ASSERT_EQ(sign.writes, 1000u);
  EXPECT_GE(sign.echoed, 990u) << "the signed writes crossed and came back";
  // measured: 8 per write (dds_bench); the test holds that they happen (docs/hil.md), not their number
  EXPECT_GE(sign.allocations, sign.writes) << "Cyclone's crypto plugin allocates in every protected write";
}

}  // namespace
}  // namespace dexphase

// An intruder on a DDS session's command topic, as any Cyclone program could be: a
// participant of its own (with DDS Security credentials when --security DIR names them,
// the same six files as dexphase's --security), reading the hand's state to learn the
// session and writing commands with the IDL's own type: NaN torques, huge torques, a stale
// sequence number (1), and a takeover (the session id heard, or --session, with a sequence
// number far ahead and every gain zero: the hand would go limp and the controller's later
// commands would look stale). Not the bridge's code: plain Cyclone C API.
//
//   dds_attacker --domain N [--prefix P] [--security DIR] [--session ID] [--dof N]
//                [--duration S] [--period-ms MS]
//
// Prints one JSON line: {"participant": rc text, "command_writer": rc text, "written": n,
// "states_heard": n, "session": id, "kinds": {...}}. Exit 0 when it wrote for the whole
// duration, 3 when the participant could not be created, 4 when the command writer was
// refused (e.g. "Not Allowed By Security").
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <thread>

#include "dds/dds.h"
#include "dexphase_hand.h"

namespace {

struct Args {
  int domain = 0;
  std::string prefix = "dexphase/hand";
  std::string security;
  unsigned long long session = 0;
  int dof = 4;
  double duration_s = 3.0;
  int period_ms = 5;
};

bool parse(int argc, char** argv, Args& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (i + 1 >= argc) return false;
    const char* v = argv[++i];
    if (k == "--domain") a.domain = std::atoi(v);
    else if (k == "--prefix") a.prefix = v;
    else if (k == "--security") a.security = v;
    else if (k == "--session") a.session = std::strtoull(v, nullptr, 0);
    else if (k == "--dof") a.dof = std::atoi(v);
    else if (k == "--duration") a.duration_s = std::atof(v);
    else if (k == "--period-ms") a.period_ms = std::atoi(v);
    else return false;
  }
  return a.dof > 0 && a.dof <= dexphase_msg_MAX_DOF;
}

dds_qos_t* participant_qos(const std::string& dir) {
  if (dir.empty()) return nullptr;
  dds_qos_t* q = dds_create_qos();
  const char* plugins[][3] = {{"auth", "dds_security_auth", "authentication"},
                              {"access", "dds_security_ac", "access_control"},
                              {"crypto", "dds_security_crypto", "crypto"}};
  for (auto& p : plugins) {
    const std::string base = std::string("dds.sec.") + p[0] + ".library.";
    dds_qset_prop(q, (base + "path").c_str(), p[1]);
    dds_qset_prop(q, (base + "init").c_str(), (std::string("init_") + p[2]).c_str());
    dds_qset_prop(q, (base + "finalize").c_str(), (std::string("finalize_") + p[2]).c_str());
  }
  const char* files[][2] = {{"dds.sec.auth.identity_ca", "identity_ca.pem"},
                            {"dds.sec.auth.identity_certificate", "cert.pem"},
                            {"dds.sec.auth.private_key", "key.pem"},
                            {"dds.sec.access.permissions_ca", "permissions_ca.pem"},
                            {"dds.sec.access.governance", "governance.p7s"},
                            {"dds.sec.access.permissions", "permissions.p7s"}};
  for (auto& f : files) dds_qset_prop(q, f[0], ("file:" + dir + "/" + f[1]).c_str());
  return q;
}

const char* rc_text(dds_return_t rc) { return rc < 0 ? dds_strretcode(rc) : "OK"; }

}  // namespace

int main(int argc, char** argv) {
  Args a;
  if (!parse(argc, argv, a)) {
    std::fprintf(stderr, "usage: dds_attacker --domain N [--prefix P] [--security DIR] [--session ID] [--dof N] "
                         "[--duration S] [--period-ms MS]\n");
    return 2;
  }
  // the project's loopback configuration (compiled in by the build), unless CYCLONEDDS_URI says otherwise
  const char* env = std::getenv("CYCLONEDDS_URI");
  if (!(env && *env)) setenv("CYCLONEDDS_URI", "file://" DEXPHASE_DDS_LOOPBACK_CONFIG_FILE, 1);
  dds_qos_t* pq = participant_qos(a.security);
  const dds_entity_t participant = dds_create_participant(static_cast<dds_domainid_t>(a.domain), pq, nullptr);
  if (pq) dds_delete_qos(pq);
  if (participant < 0) {
    std::printf("{\"participant\":\"%s\"}\n", rc_text(participant));
    return 3;
  }
  const std::string p = a.prefix + "/";
  const dds_entity_t command_topic =
      dds_create_topic(participant, &dexphase_msg_HandCommand_desc, (p + "hand_command").c_str(), nullptr, nullptr);
  const dds_entity_t state_topic =
      dds_create_topic(participant, &dexphase_msg_HandState_desc, (p + "hand_state").c_str(), nullptr, nullptr);
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  const dds_entity_t state_reader =
      state_topic < 0 ? state_topic : dds_create_reader(participant, state_topic, q, nullptr);
  const dds_entity_t writer =
      command_topic < 0 ? command_topic : dds_create_writer(participant, command_topic, q, nullptr);
  dds_delete_qos(q);
  if (writer < 0) {
    std::printf("{\"participant\":\"OK\",\"command_topic\":\"%s\",\"state_reader\":\"%s\",\"command_writer\":\"%s\"}\n",
                rc_text(command_topic), rc_text(state_reader), rc_text(writer));
    dds_delete(participant);
    return 4;
  }

  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const char* kinds[] = {"nan", "huge", "stale", "takeover"};
  unsigned long long written[4] = {0, 0, 0, 0};
  unsigned long long states = 0, heard_seq = 0, session = a.session;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(a.duration_s);
  unsigned long long seq = 1000000;
  for (int k = 0; std::chrono::steady_clock::now() < end; ++k) {
    if (state_reader > 0) {
      dexphase_msg_HandState s{};
      void* buf[1] = {&s};
      dds_sample_info_t info;
      while (dds_take(state_reader, buf, &info, 1, 1) > 0) {
        if (!info.valid_data) continue;
        ++states;
        if (s.session_id != 0) session = s.session_id;
        heard_seq = s.command_seq;
      }
    }
    dexphase_msg_HandCommand m{};
    m.session_id = session;
    m.dof = static_cast<std::uint16_t>(a.dof);
    m.sequence_number = ++seq + heard_seq;
    for (int i = 0; i < a.dof; ++i) {
      m.kp[i] = 2.0;
      m.kd[i] = 0.05;
    }
    const int kind = k % 4;
    for (int i = 0; i < a.dof; ++i) {
      if (kind == 0) m.tau_ff[i] = kNaN;
      if (kind == 1) m.tau_ff[i] = 1e6;
      if (kind == 3) m.kp[i] = m.kd[i] = 0.0;  // limp: a valid command of the session, far ahead
    }
    if (kind == 2) m.sequence_number = 1;
    if (dds_write(writer, &m) == DDS_RETCODE_OK) ++written[kind];
    std::this_thread::sleep_for(std::chrono::milliseconds(a.period_ms));
  }
  std::printf("{\"participant\":\"OK\",\"command_writer\":\"OK\",\"written\":%llu,\"states_heard\":%llu,"
              "\"session\":%llu,\"kinds\":{",
              written[0] + written[1] + written[2] + written[3], states, session);
  for (int i = 0; i < 4; ++i) std::printf("%s\"%s\":%llu", i ? "," : "", kinds[i], written[i]);
  std::printf("}}\n");
  dds_delete(participant);
  return 0;
}

// A session's subscriber written with Fast DDS (fastdds_peer.hpp), no part of dexphase: it
// reads the Hellos, the session messages, the event records and the hand's states under
// either naming, with the QoS a late joiner needs (reliable, transient-local, keep-all for
// the records).
//
// Usage: fastdds_listener SECONDS [--domain D] [--naming dexphase|ros2] [--prefix P]
//                         [--namespace NS]
// Prints one JSON object per line on stdout for every sample (the format of
// ros2_listener.cpp): {"topic":"listening"} once its readers exist, then hello, session,
// events and hand_state lines. Ends SECONDS after it started (exit 1) or 0.5 s after the
// controller's stop (exit 0); exit 2 on a bad argument.
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <string>
#include <thread>

#include "fastdds_peer.hpp"

namespace {

using namespace dexphase::fastdds_peer;

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
      continue;
    }
    out += c;
  }
  return out + "\"";
}

template <class T>
int listen(const Where& where, double seconds) {
  Participant p = Participant::make<T>(where, "fastdds_listener");
  fdds::DataReader* state = p.reader(p.state, stream_reader_qos<T>(), nullptr);
  fdds::DataReader* events = p.reader(p.events, latched_reader_qos(0), nullptr);
  fdds::DataReader* session = p.reader(p.session, latched_reader_qos(0), nullptr);
  fdds::DataReader* hello = p.reader(p.hello, latched_reader_qos(16), nullptr);
  std::printf("{\"topic\":\"listening\"}\n");
  std::fflush(stdout);

  using clock = std::chrono::steady_clock;
  auto stop_at = clock::now() + std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(seconds));
  bool stopped = false;
  fdds::SampleInfo info;
  const auto ok = eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  while (clock::now() < stop_at) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    {
      typename T::HandState m;
      while (state->take_next_sample(&m, &info) == ok) {
        if (!info.valid_data) continue;
        std::printf("{\"topic\":\"hand_state\",\"session_id\":\"%016" PRIx64 "\",\"frame_seq\":%" PRIu64
                    ",\"state\":%u,\"dof\":%u,\"q\":[",
                    m.session_id(), m.frame_seq(), m.state(), m.dof());
        for (unsigned i = 0; i < m.dof() && i < m.q().size(); ++i) std::printf("%s%.17g", i ? "," : "", m.q()[i]);
        std::printf("]}\n");
      }
    }
    {
      typename T::Event m;
      while (events->take_next_sample(&m, &info) == ok) {
        if (!info.valid_data) continue;
        std::printf("{\"topic\":\"events\",\"session_id\":\"%016" PRIx64 "\",\"t_ns\":%" PRId64
                    ",\"kind\":%u,\"event\":%s,\"phase\":%s,\"to\":%s,\"reason\":%s}\n",
                    m.session_id(), m.t_ns(), m.kind(), quoted(m.event_name().to_string()).c_str(),
                    quoted(m.phase_name().to_string()).c_str(), quoted(m.to_name().to_string()).c_str(),
                    quoted(m.reason().to_string()).c_str());
      }
    }
    {
      typename T::Session m;
      while (session->take_next_sample(&m, &info) == ok) {
        if (!info.valid_data) continue;
        std::printf("{\"topic\":\"session\",\"session_id\":\"%016" PRIx64 "\",\"kind\":%u,\"from_role\":%u}\n",
                    m.session_id(), m.kind(), T::from(m));
        if (m.kind() == 3 && T::from(m) == 0 && !stopped) {  // the controller's stop
          stopped = true;
          stop_at = clock::now() + std::chrono::milliseconds(500);
        }
      }
    }
    {
      typename T::Hello m;
      while (hello->take_next_sample(&m, &info) == ok) {
        if (!info.valid_data) continue;
        std::printf("{\"topic\":\"hello\",\"role\":%u,\"hash\":%s,\"joint_count\":%u,\"joint_names\":[", m.role(),
                    quoted(m.hand_model_hash().to_string()).c_str(), m.joint_count());
        for (unsigned i = 0; i < m.joint_count() && i < m.joint_names().size(); ++i)
          std::printf("%s%s", i ? "," : "", quoted(m.joint_names()[i].value().to_string()).c_str());
        std::printf("]}\n");
      }
    }
    std::fflush(stdout);
  }
  return stopped ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const char* usage =
      "usage: fastdds_listener SECONDS [--domain D] [--naming dexphase|ros2] [--prefix P] [--namespace NS]\n";
  if (argc < 2) {
    std::fputs(usage, stderr);
    return 2;
  }
  char* end = nullptr;
  const double seconds = std::strtod(argv[1], &end);
  if (*end || !(seconds > 0 && seconds <= 3600)) {
    std::fprintf(stderr, "fastdds_listener: error: SECONDS: expected a number in (0, 3600], got `%s`\n", argv[1]);
    return 2;
  }
  Where where;
  for (int i = 2; i < argc; i += 2) {
    std::string bad;
    const int r = i + 1 < argc ? where_arg(argv[i], argv[i + 1], where, &bad) : 0;
    if (r <= 0) {
      std::fprintf(stderr, "fastdds_listener: error: %s\n%s",
                   r < 0 ? bad.c_str() : (std::string(argv[i]) + ": not an option (or its value is missing)").c_str(),
                   usage);
      return 2;
    }
  }
  try {
    return where.ros2() ? listen<Ros2Types>(where, seconds) : listen<DexphaseTypes>(where, seconds);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fastdds_listener: error: %s\n", e.what());
    return 3;
  }
}

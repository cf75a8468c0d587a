#include "dexphase/bridge/can/bus_load.hpp"

#include <cmath>
#include <cstdio>

namespace dexphase::bridge::can {

int classic_frame_bits(int bytes) {
  const int stuffed = 34 + 8 * bytes;   // SOF, id, RTR, IDE, r0, DLC, data, CRC
  const int stuff = (stuffed - 1) / 4;  // worst case: one stuff bit per 4 bits after the first 5
  return stuffed + stuff + 3 + 7 + 3;   // CRC delimiter + ACK slot + ACK delimiter, EOF, interframe space
}

double classic_frame_time_s(int bytes, const BitTiming& timing) {
  return classic_frame_bits(bytes) / timing.nominal_bps;
}

double fd_frame_time_s(int len, const BitTiming& timing) {
  // arbitration phase: SOF, 11-bit id, RRS, IDE, FDF, res, BRS and their worst-case stuff bits
  const int arbitration = 17 + (17 - 1) / 4;
  // end of frame: CRC delimiter, ACK slot and delimiter, EOF (7), interframe space (3)
  const int tail = 13;
  // data phase: ESI, DLC, data (dynamic stuffing), stuff count (4), CRC with fixed stuff bits
  const int crc = len <= 16 ? 17 : 21;
  const int dynamic = 5 + 8 * len;
  const int data_bits = dynamic + dynamic / 4 + 4 + crc + 1 + (4 + crc) / 4;
  return (arbitration + tail) / timing.nominal_bps + data_bits / timing.data_bps;
}

BusLoad bus_load(const BusLayout& layout, const BitTiming& timing, double rate_hz, double ceiling) {
  BusLoad b;
  b.rate_hz = rate_hz;
  b.ceiling = ceiling;
  for (int n = 0; n < layout.node_count(); ++n) {
    b.frames_per_cycle += layout.command_frames(n) + layout.state_frames(n);
    if (layout.kind == BusKind::kFd) {
      if (layout.command_frames(n) > 0) b.cycle_time_s += fd_frame_time_s(layout.command_len(n), timing);
      b.cycle_time_s += fd_frame_time_s(layout.state_len(n), timing);
    } else {
      b.cycle_time_s += (layout.command_frames(n) + layout.state_frames(n)) * classic_frame_time_s(8, timing);
    }
  }
  // a heartbeat per node, the controller's session alive frame (each with its AUTH
  // companion when the bus is secured) and both sides' hellos, classic 8-byte frames
  const int per_heartbeat = layout.secured ? 2 : 1;
  b.periodic_time_s = ((layout.node_count() + 1) * per_heartbeat * kHeartbeatHz + 2 * kHelloFrames * kHelloHz) *
                      classic_frame_time_s(8, timing);
  b.load = b.cycle_time_s * rate_hz + b.periodic_time_s;
  b.max_rate_hz = b.cycle_time_s > 0.0 ? std::floor((ceiling - b.periodic_time_s) / b.cycle_time_s) : 0.0;
  if (b.max_rate_hz < 0.0) b.max_rate_hz = 0.0;
  return b;
}

std::string BusLoad::describe(const BusLayout& layout, const BitTiming& timing) const {
  char rates[96];
  if (layout.kind == BusKind::kFd)
    std::snprintf(rates, sizeof rates, "%g/%g Mbit/s", timing.nominal_bps / 1e6, timing.data_bps / 1e6);
  else
    std::snprintf(rates, sizeof rates, "%g Mbit/s", timing.nominal_bps / 1e6);
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "bus load %.1f%% of %s%s at %s at %g Hz (%d frames per cycle, %.1f us of bus per cycle) is %s the "
                "%.0f%% ceiling; the highest rate that fits is %.0f Hz",
                100.0 * load, to_string(layout.kind), layout.secured ? " (authenticated)" : "", rates, rate_hz,
                frames_per_cycle, cycle_time_s * 1e6,
                fits() ? "within" : "above", 100.0 * ceiling, max_rate_hz);
  return buf;
}

double pick_rate(const BusLayout& layout, const BitTiming& timing, double ceiling, const std::vector<double>& candidates_hz) {
  double best = 0.0;
  for (double r : candidates_hz)
    if (r > best && bus_load(layout, timing, r, ceiling).fits()) best = r;
  return best;
}

}  // namespace dexphase::bridge::can

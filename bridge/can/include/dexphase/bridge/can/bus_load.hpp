// Bus-load budget: the time every frame of a layout occupies the bus, from the bit
// timings, with worst-case bit stuffing and the interframe space; the load at a control
// rate; and the highest rate under a ceiling. Checked when a session starts.
#pragma once

#include <string>

#include "dexphase/bridge/can/protocol.hpp"

namespace dexphase::bridge::can {

struct BitTiming {
  double nominal_bps = 1e6;  // arbitration (and classic) bit rate
  double data_bps = 5e6;     // CAN FD data phase (bit-rate switch); = nominal_bps without BRS
};

// Worst-case bits of a classic base-format (11-bit id) data frame with `bytes` (0..8):
// 34 + 8 n bits under stuffing (SOF..CRC), floor((34 + 8 n - 1) / 4) stuff bits, then CRC
// delimiter, ACK slot and delimiter, EOF (7) and the interframe space (3).
int classic_frame_bits(int bytes);
// Worst-case time (s) of a CAN FD base-format frame with `len` payload bytes (a valid DLC
// length) and the bit-rate switch: arbitration and the end of frame at the nominal rate,
// the data phase (ESI, DLC, data, stuff count, CRC 17 or 21 with fixed stuff bits) at the
// data rate.
double fd_frame_time_s(int len, const BitTiming& timing);
// the same, for a classic frame
double classic_frame_time_s(int bytes, const BitTiming& timing);

struct BusLoad {
  double cycle_time_s = 0.0;     // bus time of one control cycle's frames (commands + states)
  double periodic_time_s = 0.0;  // bus time per second of heartbeats and session frames
  int frames_per_cycle = 0;
  double rate_hz = 0.0;
  double load = 0.0;             // fraction of the bus at rate_hz
  double ceiling = 0.7;
  double max_rate_hz = 0.0;      // the highest whole rate (Hz) whose load stays within the ceiling
  bool fits() const { return load <= ceiling; }
  // "bus load 162.4% of classic CAN at 1 Mbit/s at 1000 Hz is above the 70% ceiling; the highest rate that fits is 432 Hz"
  std::string describe(const BusLayout& layout, const BitTiming& timing) const;
};

BusLoad bus_load(const BusLayout& layout, const BitTiming& timing, double rate_hz, double ceiling = 0.7);

// The highest of `candidates_hz` (any order) whose load fits, 0 when none does.
double pick_rate(const BusLayout& layout, const BitTiming& timing, double ceiling, const std::vector<double>& candidates_hz);

}  // namespace dexphase::bridge::can

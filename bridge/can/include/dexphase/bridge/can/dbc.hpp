// The DBC description of a bus layout, and a small DBC reader that decodes frames with it
// (any tool that reads DBC files, e.g. a bus analyser, sees the same signals).
//
// dbc_text(layout) writes every frame of the protocol for that layout: SESSION and HELLO
// both ways (HELLO multiplexed), per node its COMMAND, STATE (classic: one message per
// joint, TIP and TACTILE) and HEARTBEAT; CAN FD messages carry the VFrameFormat attribute
// StandardCAN_FD. Each joint's signals carry its kind's scales and units (JointScales:
// rad and N m for a revolute joint, m and N for a prismatic one).
// bridge/can/dexphase_fd.dbc and dexphase_classic.dbc are this output for
// the two-finger hand (a test keeps them equal).
//
// The reader understands what dbc_text writes: BO_ and SG_ lines, little-endian (@1)
// signals, signed and unsigned, factor and offset, and simple multiplexing (M / mN).
#pragma once

#include <linux/can.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "dexphase/bridge/can/protocol.hpp"

namespace dexphase::bridge::can {

std::string dbc_text(const BusLayout& layout);

struct DbcSignal {
  std::string name;
  int start = 0, length = 0;  // bits, little-endian bit numbering
  bool is_signed = false;
  double factor = 1.0, offset = 0.0;
  std::string unit;
  bool multiplexer = false;
  int mux_value = -1;  // >= 0: present only when the multiplexer has this value
};

struct DbcMessage {
  std::uint32_t id = 0;
  std::string name;
  int size = 0;  // payload bytes
  bool fd = false;
  std::vector<DbcSignal> signals;
};

struct DecodedFrame {
  std::string message;
  std::vector<std::pair<std::string, double>> signals;
  // the value of a signal; NaN when the frame has no such signal
  double signal(const std::string& name) const;
};

class Dbc {
 public:
  // Throws std::runtime_error "SOURCE:LINE: ..." on a line it cannot read.
  static Dbc parse(const std::string& text, const std::string& source);
  static Dbc parse_file(const std::string& path);

  const std::vector<DbcMessage>& messages() const { return messages_; }
  const DbcMessage* find(std::uint32_t id) const;
  // nullopt when the identifier is not described or the length differs from the message's
  std::optional<DecodedFrame> decode(const canfd_frame& f) const;

 private:
  std::vector<DbcMessage> messages_;
};

// One line of `candump -L` ("(1700000000.123456) vcan0 123#11223344" or, CAN FD,
// "... 123##1112233"); error frames too (their identifier carries CAN_ERR_FLAG). The frame
// gets CANFD_FDF in flags when it was a CAN FD frame. nullopt when the line is not one.
std::optional<canfd_frame> parse_candump_line(const std::string& line);

}  // namespace dexphase::bridge::can

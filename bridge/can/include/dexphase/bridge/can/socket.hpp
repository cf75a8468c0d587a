// A SocketCAN raw socket: thin, non-blocking, CAN FD frames enabled on FD buses, error
// frames delivered. Frames cross it as canfd_frame; a received CAN FD frame carries
// CANFD_FDF in `flags` (classic frames have flags = 0), which is how the codecs tell the
// two apart.
#pragma once

#include <linux/can.h>

#include <chrono>
#include <cstdint>
#include <string>

namespace dexphase::bridge::can {

struct SocketOptions {
  std::string iface = "vcan0";
  bool fd = true;           // enable CAN FD frames (CAN_RAW_FD_FRAMES)
  bool error_frames = true; // receive error frames (CAN_RAW_ERR_FILTER = CAN_ERR_MASK)
};

class CanSocket {
 public:
  // Opens and binds. Throws std::runtime_error naming the interface and the errno text
  // (e.g. when the kernel has no CAN: "Address family not supported by protocol").
  explicit CanSocket(const SocketOptions& options);
  ~CanSocket();
  CanSocket(const CanSocket&) = delete;
  CanSocket& operator=(const CanSocket&) = delete;

  // --- realtime (one syscall each, never blocking) ---
  // 1: a frame in `f`; 0: none waiting; -1: an error (errno in last_errno(), e.g. ENETDOWN).
  int read(canfd_frame& f);
  // Sends a CAN FD frame when f.flags has CANFD_FDF, else a classic one (len <= 8).
  // true when queued; false with last_errno() (EAGAIN/ENOBUFS: the queue is full; ENETDOWN).
  bool write(const canfd_frame& f);
  int last_errno() const { return errno_; }
  // Batches (one recvmmsg / sendmmsg each, up to kBatch frames): fewer system calls per
  // cycle, which matters where a system call is expensive (user-mode Linux).
  static constexpr int kBatch = 64;
  // Frames read into f[0..n) (n <= max, <= kBatch); 0 none waiting; -1 an error.
  int read_many(canfd_frame* f, int max);
  // Frames queued from f[0..n) (as write() each); returns how many went out, and sets
  // last_errno() when fewer than n did.
  int write_many(const canfd_frame* f, int n);

  // --- not realtime ---
  // Wait until a frame (or an error) can be read, at most `timeout`. False on timeout.
  bool wait_readable(std::chrono::nanoseconds timeout);
  // The interface's IFF_UP flag (an ioctl).
  bool interface_up() const;
  // The interface's MTU (72 for a CAN FD capable interface, 16 classic only); -1 on error.
  int mtu() const;
  const std::string& iface() const { return options_.iface; }
  int fd() const { return fd_; }

 private:
  SocketOptions options_;
  int fd_ = -1;
  struct Batch;
  Batch* batch_ = nullptr;
  int errno_ = 0;
};

// "CAN FD frames on vcan0 need an FD-capable interface (mtu 72); its mtu is 16", or empty
// when the interface can carry the frames asked for. Throws as CanSocket does.
std::string check_interface(const std::string& iface, bool fd);

}  // namespace dexphase::bridge::can

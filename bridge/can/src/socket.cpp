#include "dexphase/bridge/can/socket.hpp"

#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <sys/uio.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace dexphase::bridge::can {
namespace {

[[noreturn]] void fail(const std::string& what, const std::string& iface) {
  throw std::runtime_error("CAN " + iface + ": " + what + ": " + std::strerror(errno));
}

}  // namespace

struct CanSocket::Batch {
  mmsghdr msgs[kBatch];
  iovec iov[kBatch];
  canfd_frame tx[kBatch];
};

CanSocket::CanSocket(const SocketOptions& options) : options_(options) {
  if (options.iface.empty() || options.iface.size() >= IFNAMSIZ)
    throw std::runtime_error("CAN: bad interface name '" + options.iface + "'");
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) fail("socket(PF_CAN)", options.iface);
  try {
    if (options.fd) {
      const int on = 1;
      if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0) fail("CAN_RAW_FD_FRAMES", options.iface);
    }
    if (options.error_frames) {
      const can_err_mask_t mask = CAN_ERR_MASK;
      if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask) < 0)
        fail("CAN_RAW_ERR_FILTER", options.iface);
    }
    // room for a burst (a flood of forged frames, a stall of the reader): 1 MiB where
    // permitted (SO_RCVBUFFORCE needs CAP_NET_ADMIN), else as much as rmem_max allows
    const int rcvbuf = 1 << 20;
    if (::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &rcvbuf, sizeof rcvbuf) < 0)
      (void)::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    const unsigned index = ::if_nametoindex(options.iface.c_str());
    if (index == 0) fail("no such interface", options.iface);
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(index);
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) fail("bind", options.iface);
    batch_ = new Batch();
  } catch (...) {
    ::close(fd_);
    throw;
  }
}

CanSocket::~CanSocket() {
  if (fd_ >= 0) ::close(fd_);
  delete batch_;
}

int CanSocket::read_many(canfd_frame* f, int max) {
  const int n = max < kBatch ? max : kBatch;
  for (int i = 0; i < n; ++i) {
    batch_->iov[i] = {&f[i], sizeof(canfd_frame)};
    batch_->msgs[i] = {};
    batch_->msgs[i].msg_hdr.msg_iov = &batch_->iov[i];
    batch_->msgs[i].msg_hdr.msg_iovlen = 1;
  }
  const int got = ::recvmmsg(fd_, batch_->msgs, static_cast<unsigned>(n), MSG_DONTWAIT, nullptr);
  if (got < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return 0;
    errno_ = errno;
    return -1;
  }
  for (int i = 0; i < got; ++i) {
    if (batch_->msgs[i].msg_len == CANFD_MTU)
      f[i].flags = static_cast<std::uint8_t>(f[i].flags | CANFD_FDF);
    else
      f[i].flags = 0;
  }
  return got;
}

int CanSocket::write_many(const canfd_frame* f, int n) {
  int sent = 0;
  while (sent < n) {
    const int m = n - sent < kBatch ? n - sent : kBatch;
    for (int i = 0; i < m; ++i) {
      canfd_frame& out = batch_->tx[i];
      out = f[sent + i];
      const bool fd = (out.flags & CANFD_FDF) != 0;
      out.flags = fd ? static_cast<std::uint8_t>(out.flags & CANFD_BRS) : 0;
      if (!fd && out.len > CAN_MAX_DLEN) out.len = CAN_MAX_DLEN;
      batch_->iov[i] = {&out, fd ? CANFD_MTU : CAN_MTU};
      batch_->msgs[i] = {};
      batch_->msgs[i].msg_hdr.msg_iov = &batch_->iov[i];
      batch_->msgs[i].msg_hdr.msg_iovlen = 1;
    }
    const int r = ::sendmmsg(fd_, batch_->msgs, static_cast<unsigned>(m), MSG_DONTWAIT);
    if (r <= 0) {
      errno_ = r < 0 ? errno : EIO;
      return sent;
    }
    sent += r;
    if (r < m) {
      errno_ = EAGAIN;
      return sent;
    }
  }
  return sent;
}

int CanSocket::read(canfd_frame& f) {
  const ssize_t n = ::read(fd_, &f, sizeof f);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return 0;
    errno_ = errno;
    return -1;
  }
  if (n == static_cast<ssize_t>(CANFD_MTU)) {
    f.flags = static_cast<std::uint8_t>(f.flags | CANFD_FDF);
    return 1;
  }
  if (n == static_cast<ssize_t>(CAN_MTU)) {
    f.flags = 0;  // the classic struct's padding bytes
    return 1;
  }
  errno_ = EPROTO;
  return -1;
}

bool CanSocket::write(const canfd_frame& f) {
  ssize_t n;
  if (f.flags & CANFD_FDF) {
    canfd_frame out = f;
    out.flags = static_cast<std::uint8_t>(out.flags & CANFD_BRS);  // FDF is implied by the size
    n = ::write(fd_, &out, CANFD_MTU);
    if (n == static_cast<ssize_t>(CANFD_MTU)) return true;
  } else {
    can_frame out;
    std::memset(&out, 0, sizeof out);
    out.can_id = f.can_id;
    out.len = f.len > CAN_MAX_DLEN ? CAN_MAX_DLEN : f.len;
    std::memcpy(out.data, f.data, out.len);
    n = ::write(fd_, &out, CAN_MTU);
    if (n == static_cast<ssize_t>(CAN_MTU)) return true;
  }
  errno_ = n < 0 ? errno : EIO;
  return false;
}

bool CanSocket::wait_readable(std::chrono::nanoseconds timeout) {
  pollfd p{fd_, POLLIN, 0};
  const int ms = static_cast<int>(std::chrono::ceil<std::chrono::milliseconds>(timeout).count());
  return ::poll(&p, 1, ms < 0 ? 0 : ms) > 0;
}

bool CanSocket::interface_up() const {
  ifreq r{};
  std::strncpy(r.ifr_name, options_.iface.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd_, SIOCGIFFLAGS, &r) < 0) return false;
  return (r.ifr_flags & IFF_UP) != 0;
}

int CanSocket::mtu() const {
  ifreq r{};
  std::strncpy(r.ifr_name, options_.iface.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd_, SIOCGIFMTU, &r) < 0) return -1;
  return r.ifr_mtu;
}

std::string check_interface(const std::string& iface, bool fd) {
  SocketOptions o;
  o.iface = iface;
  o.fd = fd;
  o.error_frames = false;
  CanSocket s(o);
  if (!s.interface_up()) return "CAN interface " + iface + " is down";
  const int mtu = s.mtu();
  if (fd && mtu != static_cast<int>(CANFD_MTU))
    return "CAN FD frames on " + iface + " need an FD-capable interface (mtu 72); its mtu is " + std::to_string(mtu);
  return {};
}

}  // namespace dexphase::bridge::can

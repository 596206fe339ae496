// CanSocket: see the header and docs/socketcan.md. The set-up sequence follows can-utils'
// candump.c (socket, SIOCGIFINDEX, CAN_RAW_FILTER, CAN_RAW_ERR_FILTER, CAN_RAW_FD_FRAMES after
// SIOCGIFMTU, SO_TIMESTAMP, SO_RXQ_OVFL, SO_RCVBUF, bind) and the receive path its recvmsg loop.
#include "hal/socketcan/can_socket.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <utility>

namespace hddservo::hal::socketcan {

SocketCanError::SocketCanError(int err, std::string message)
    : std::system_error(err, std::generic_category()), message_(std::move(message)) {}

namespace {

std::string errno_text(int err) { return std::error_code(err, std::generic_category()).message(); }

// "<iface>: <call>: <strerror>[ - <hint>]"
[[noreturn]] void throw_call(const std::string& iface, const char* call, int err, std::string_view hint = {}) {
  std::string msg = iface + ": " + call + ": " + errno_text(err);
  if (!hint.empty()) {
    msg += " - ";
    msg += hint;
  }
  throw SocketCanError(err, std::move(msg));
}

struct FdGuard {
  int fd;
  ~FdGuard() {
    if (fd >= 0) ::close(fd);
  }
  int release() { return std::exchange(fd, -1); }
};

void set_opt(int fd, const std::string& iface, int level, int name, const void* value, socklen_t size,
             const char* call) {
  if (::setsockopt(fd, level, name, value, size) < 0) throw_call(iface, call, errno);
}

can_filter to_kernel(const CanFilter& f) {
  can_filter k{};
  if (f.extended) {
    k.can_id = (f.id & CAN_EFF_MASK) | CAN_EFF_FLAG;
    k.can_mask = (f.mask & CAN_EFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
  } else {
    k.can_id = f.id & CAN_SFF_MASK;
    k.can_mask = (f.mask & CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
  }
  return k;
}

std::int64_t monotonic_ns(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

}  // namespace

bool valid_frame(const CanFrame& frame) {
  if (frame.id > (frame.extended ? CAN_EFF_MASK : CAN_SFF_MASK)) return false;
  if (!frame.fd) return frame.length <= CAN_MAX_DLEN && !frame.bit_rate_switch;
  return frame.length <= CANFD_MAX_DLEN && fd_padded_length(frame.length) == frame.length;
}

void decode_error_frame(std::uint32_t can_id, std::span<const std::uint8_t, 8> data, ErrorDetails& d,
                        CanCounters& counters) {
  const std::uint32_t cls = can_id & CAN_ERR_MASK;
  ++counters.error_frames;
  d.last_error_class = cls;
  if (cls & CAN_ERR_TX_TIMEOUT) ++d.tx_timeouts;
  if (cls & CAN_ERR_LOSTARB) ++d.lost_arbitration;
  if (cls & (CAN_ERR_PROT | CAN_ERR_BUSERROR | CAN_ERR_ACK)) ++d.bus_errors;
  if (cls & CAN_ERR_PROT) {
    d.protocol_error_type = data[2];
    d.protocol_error_location = data[3];
  }
  if (cls & CAN_ERR_CRTL) {
    const std::uint8_t s = data[1];
    d.controller_status = s;
    if (s & CAN_ERR_CRTL_RX_OVERFLOW) {
      ++d.controller_rx_overflows;
      ++counters.rx_overruns;
    }
    if (s & CAN_ERR_CRTL_TX_OVERFLOW) {
      ++d.controller_tx_overflows;
      ++counters.tx_dropped;
    }
    // A state change frame names the state entered (can-dev's can_change_state); an overflow
    // report alone leaves the state as it was.
    if (s & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE))
      d.state = CanErrorState::passive;
    else if (s & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING))
      d.state = CanErrorState::warning;
    else if (s & CAN_ERR_CRTL_ACTIVE)
      d.state = CanErrorState::active;
  }
  d.error_counters_valid = (cls & CAN_ERR_CNT) != 0;
  if (d.error_counters_valid) {
    d.tx_error_counter = data[6];
    d.rx_error_counter = data[7];
  }
  if (cls & CAN_ERR_RESTARTED) {
    ++d.restarts;
    d.state = CanErrorState::active;
  }
  if (cls & CAN_ERR_BUSOFF) {  // after RESTARTED: a frame carrying both ends in bus-off
    ++d.bus_off_events;
    d.state = CanErrorState::bus_off;
  }
}

void leave_bus_off(ErrorDetails& d, BusOffExit) {
  if (d.state != CanErrorState::bus_off) return;
  d.state = CanErrorState::active;
  ++d.bus_off_recoveries;
}

bool bus_off_retry_due(const ErrorDetails& d, std::int64_t now_ns, std::int64_t retry_ns) {
  return d.state == CanErrorState::bus_off && now_ns - d.bus_off_since_ns >= retry_ns;
}

CanSocket::CanSocket(std::string_view interface, const CanSocketOptions& options) : interface_(interface) {
  if (interface_.empty() || interface_.size() >= IFNAMSIZ)
    throw_call(interface_, "interface name", ENAMETOOLONG, "a CAN interface name has 1 to 15 characters");
  if (options.bus_off_retry <= std::chrono::nanoseconds::zero())
    throw_call(interface_, "bus_off_retry", EINVAL, "the bus-off retry interval must be > 0");
  bus_off_retry_ns_ = options.bus_off_retry.count();

  FdGuard s{::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW)};
  if (s.fd < 0) {
    const int err = errno;
    throw_call(interface_, "socket(AF_CAN, SOCK_RAW, CAN_RAW)", err,
               err == EAFNOSUPPORT || err == EPROTONOSUPPORT
                   ? "this kernel has no CAN (modules can, can-raw); see scripts/vcan-vm (docs/vcan.md)"
                   : std::string_view{});
  }

  ifreq ifr{};
  std::memcpy(ifr.ifr_name, interface_.data(), interface_.size());
  if (::ioctl(s.fd, SIOCGIFINDEX, &ifr) < 0) {
    const int err = errno;
    throw_call(interface_, "SIOCGIFINDEX", err,
               err == ENODEV ? "no such interface; create it with scripts/vcan-up (or run in scripts/vcan-vm)"
                             : std::string_view{});
  }
  ifindex_ = ifr.ifr_ifindex;
  if (::ioctl(s.fd, SIOCGIFMTU, &ifr) < 0) throw_call(interface_, "SIOCGIFMTU", errno);
  mtu_ = ifr.ifr_mtu;

  // Filters before bind: no frame of an unwanted id is ever queued to this socket.
  if (!options.filters.empty()) {
    std::vector<can_filter> k(options.filters.size());
    std::transform(options.filters.begin(), options.filters.end(), k.begin(), to_kernel);
    set_opt(s.fd, interface_, SOL_CAN_RAW, CAN_RAW_FILTER, k.data(),
            static_cast<socklen_t>(k.size() * sizeof(can_filter)), "setsockopt(CAN_RAW_FILTER)");
  }
  const can_err_mask_t err_mask = options.error_frames ? CAN_ERR_MASK : 0;
  set_opt(s.fd, interface_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask),
          "setsockopt(CAN_RAW_ERR_FILTER)");
  const int loopback = options.loopback ? 1 : 0;
  set_opt(s.fd, interface_, SOL_CAN_RAW, CAN_RAW_LOOPBACK, &loopback, sizeof(loopback), "setsockopt(CAN_RAW_LOOPBACK)");
  if (options.tx_confirmation) {
    const int on = 1;
    set_opt(s.fd, interface_, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &on, sizeof(on), "setsockopt(CAN_RAW_RECV_OWN_MSGS)");
  }

  if (options.fd || options.require_fd) {
    if (mtu_ == static_cast<int>(CANFD_MTU)) {
      const int on = 1;
      set_opt(s.fd, interface_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof(on), "setsockopt(CAN_RAW_FD_FRAMES)");
      fd_frames_ = true;
    } else if (options.require_fd) {
      throw SocketCanError(EPROTONOSUPPORT,
                           interface_ + ": SIOCGIFMTU: MTU " + std::to_string(mtu_) +
                               " is not CANFD_MTU (72): the interface carries no CAN FD (ip link set " + interface_ +
                               " mtu 72, or scripts/vcan-up --fd)");
    }
  }

  if (options.timestamps != Timestamping::none) {
    const int on = 1;
    if (options.timestamps == Timestamping::nanoseconds)
      set_opt(s.fd, interface_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on), "setsockopt(SO_TIMESTAMPNS)");
    else
      set_opt(s.fd, interface_, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof(on), "setsockopt(SO_TIMESTAMP)");
    timestamps_ = options.timestamps;
  }
  if (options.rx_overflow_count) {
    const int on = 1;
    set_opt(s.fd, interface_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof(on), "setsockopt(SO_RXQ_OVFL)");
  }
  if (options.receive_buffer_bytes > 0)
    set_opt(s.fd, interface_, SOL_SOCKET, SO_RCVBUF, &options.receive_buffer_bytes, sizeof(int),
            "setsockopt(SO_RCVBUF)");
  if (options.send_buffer_bytes > 0)
    set_opt(s.fd, interface_, SOL_SOCKET, SO_SNDBUF, &options.send_buffer_bytes, sizeof(int), "setsockopt(SO_SNDBUF)");

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex_;
  if (::bind(s.fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) < 0) {
    const int err = errno;
    throw_call(interface_, "bind", err, err == ENODEV ? "not a CAN interface" : std::string_view{});
  }
  fd_ = s.release();
}

CanSocket::~CanSocket() {
  if (fd_ >= 0) ::close(fd_);
}

CanSocket::CanSocket(CanSocket&& o) noexcept
    : fd_(std::exchange(o.fd_, -1)),
      ifindex_(o.ifindex_),
      mtu_(o.mtu_),
      fd_frames_(o.fd_frames_),
      timestamps_(o.timestamps_),
      interface_(std::move(o.interface_)),
      counters_(o.counters_),
      errors_(o.errors_),
      stats_(o.stats_),
      controller_overruns_(o.controller_overruns_),
      bus_off_retry_ns_(o.bus_off_retry_ns_) {}

CanSocket& CanSocket::operator=(CanSocket&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(o.fd_, -1);
    ifindex_ = o.ifindex_;
    mtu_ = o.mtu_;
    fd_frames_ = o.fd_frames_;
    timestamps_ = o.timestamps_;
    interface_ = std::move(o.interface_);
    counters_ = o.counters_;
    errors_ = o.errors_;
    stats_ = o.stats_;
    controller_overruns_ = o.controller_overruns_;
    bus_off_retry_ns_ = o.bus_off_retry_ns_;
  }
  return *this;
}

void CanSocket::fail(int err) { stats_.last_errno = err; }

CanSendStatus CanSocket::send(const CanFrame& frame) {
  if (!valid_frame(frame) || (frame.fd && !fd_frames_)) {
    ++stats_.invalid_frames;
    return CanSendStatus::invalid_frame;
  }
  const bool retrying = errors_.state == CanErrorState::bus_off;
  if (retrying && !bus_off_retry_due(errors_, monotonic_ns(std::chrono::steady_clock::now()), bus_off_retry_ns_))
    return CanSendStatus::bus_off;

  canfd_frame k{};
  k.can_id = frame.id | (frame.extended ? CAN_EFF_FLAG : 0u);
  k.len = frame.length;
  if (frame.fd && frame.bit_rate_switch) k.flags = CANFD_BRS;
  std::memcpy(k.data, frame.data.data(), frame.length);
  const std::size_t size = frame.fd ? CANFD_MTU : CAN_MTU;  // struct can_frame is a prefix of canfd_frame

  for (;;) {
    const ssize_t n = ::send(fd_, &k, size, MSG_DONTWAIT);
    if (n == static_cast<ssize_t>(size)) {
      ++counters_.tx_frames;
      if (retrying) leave_bus_off(errors_, BusOffExit::send_accepted);
      return CanSendStatus::ok;
    }
    const int err = n < 0 ? errno : EIO;
    if (err == EINTR) continue;
    fail(err);
    // Still off (or the queue is stuck behind it): wait another interval before the next try.
    if (retrying) errors_.bus_off_since_ns = monotonic_ns(std::chrono::steady_clock::now());
    switch (err) {
      case ENOBUFS:
      case EAGAIN:
        ++counters_.tx_dropped;
        return CanSendStatus::queue_full;
      case ENETDOWN:
      case ENODEV:
      case ENXIO:
        ++counters_.tx_dropped;
        return CanSendStatus::bus_off;
      case EINVAL:
      case EMSGSIZE:
        ++stats_.invalid_frames;
        return CanSendStatus::invalid_frame;
      default:
        ++stats_.send_errors;
        ++counters_.tx_dropped;
        return CanSendStatus::queue_full;
    }
  }
}

CanSocket::Rx CanSocket::read_one(CanFrame& out, RxInfo& info) {
  for (;;) {
    canfd_frame k{};
    iovec iov{&k, sizeof(k)};
    // Room for a timestamp (timeval or timespec) and the drop counter.
    alignas(cmsghdr) std::array<char, CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t)) + 64> control;
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control.data();
    msg.msg_controllen = control.size();
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      if (err != EAGAIN && err != EWOULDBLOCK) {
        ++stats_.receive_errors;
        fail(err);
      }
      return Rx::none;
    }

    std::int64_t ts = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec t{};
        std::memcpy(&t, CMSG_DATA(c), sizeof(t));
        ts = static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
      } else if (c->cmsg_type == SCM_TIMESTAMP) {
        timeval t{};
        std::memcpy(&t, CMSG_DATA(c), sizeof(t));
        ts = static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + static_cast<std::int64_t>(t.tv_usec) * 1000;
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        // The socket's cumulative drop count (sk_drops) when this frame was queued.
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof(drops));
        stats_.kernel_drops = std::max<std::uint64_t>(stats_.kernel_drops, drops);
        counters_.rx_overruns = static_cast<std::uint32_t>(stats_.kernel_drops) + controller_overruns_;
      }
    }

    if (n != static_cast<ssize_t>(CAN_MTU) && n != static_cast<ssize_t>(CANFD_MTU)) {
      ++stats_.ignored_frames;
      continue;
    }
    if (k.can_id & CAN_ERR_FLAG) {
      std::array<std::uint8_t, 8> d{};
      std::memcpy(d.data(), k.data, 8);
      const std::uint32_t before = counters_.rx_overruns;
      decode_error_frame(k.can_id, d, errors_, counters_);
      if (k.can_id & CAN_ERR_BUSOFF) errors_.bus_off_since_ns = monotonic_ns(std::chrono::steady_clock::now());
      controller_overruns_ += counters_.rx_overruns - before;
      continue;
    }
    if (k.can_id & CAN_RTR_FLAG) {
      ++stats_.ignored_frames;
      continue;
    }
    const bool is_fd = n == static_cast<ssize_t>(CANFD_MTU);
    const std::uint8_t len = std::min<std::uint8_t>(k.len, is_fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN);
    out = CanFrame{};
    out.extended = (k.can_id & CAN_EFF_FLAG) != 0;
    out.id = k.can_id & (out.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    out.fd = is_fd;
    out.bit_rate_switch = is_fd && (k.flags & CANFD_BRS) != 0;
    out.length = len;
    std::memcpy(out.data.data(), k.data, len);

    info = RxInfo{};
    info.timestamp_ns = ts;
    info.local_origin = (msg.msg_flags & MSG_DONTROUTE) != 0;
    if (msg.msg_flags & MSG_CONFIRM) {
      info.tx_confirmation = true;
      ++stats_.tx_confirmed;
      leave_bus_off(errors_, BusOffExit::tx_confirmed);
      return Rx::confirmation;
    }
    // Another node's frame (ours, looped back by this host, prove nothing about the controller).
    if (!info.local_origin) leave_bus_off(errors_, BusOffExit::data_received);
    ++counters_.rx_frames;
    return Rx::frame;
  }
}

bool CanSocket::receive(CanFrame& out) {
  RxInfo info;
  for (;;) {
    switch (read_one(out, info)) {
      case Rx::frame:
        return true;
      case Rx::confirmation:
        continue;
      case Rx::none:
        return false;
    }
  }
}

bool CanSocket::receive(CanFrame& out, RxInfo& info) { return read_one(out, info) != Rx::none; }

bool CanSocket::wait_readable(std::chrono::steady_clock::time_point deadline, bool forever) {
  for (;;) {
    timespec rel{};
    timespec* prel = nullptr;
    if (!forever) {
      const std::int64_t left = monotonic_ns(deadline) - monotonic_ns(std::chrono::steady_clock::now());
      if (left <= 0) return false;
      rel.tv_sec = static_cast<time_t>(left / 1'000'000'000);
      rel.tv_nsec = static_cast<long>(left % 1'000'000'000);
      prel = &rel;
    }
    pollfd p{fd_, POLLIN, 0};
    const int r = ::ppoll(&p, 1, prel, nullptr);
    if (r > 0) return true;
    if (r == 0) return false;
    if (errno == EINTR) continue;
    ++stats_.receive_errors;
    fail(errno);
    return false;
  }
}

bool CanSocket::receive_wait(CanFrame& out, std::chrono::nanoseconds timeout) {
  const bool forever = timeout == std::chrono::nanoseconds::max();
  const auto deadline = forever
                            ? std::chrono::steady_clock::time_point{}
                            : std::chrono::steady_clock::now() + std::max(timeout, std::chrono::nanoseconds::zero());
  for (;;) {
    if (receive(out)) return true;
    if (!wait_readable(deadline, forever)) return receive(out);  // a last look: the deadline may race a frame
  }
}

bool CanSocket::receive_wait(CanFrame& out, RxInfo& info, std::chrono::nanoseconds timeout) {
  const bool forever = timeout == std::chrono::nanoseconds::max();
  const auto deadline = forever
                            ? std::chrono::steady_clock::time_point{}
                            : std::chrono::steady_clock::now() + std::max(timeout, std::chrono::nanoseconds::zero());
  for (;;) {
    if (receive(out, info)) return true;
    if (!wait_readable(deadline, forever)) return receive(out, info);
  }
}

bool CanSocket::set_filters(const CanFilter* filters, std::size_t count) {
  std::vector<can_filter> k(count);
  for (std::size_t i = 0; i < count; ++i) k[i] = to_kernel(filters[i]);
  // A zero-length CAN_RAW_FILTER drops every data frame (error frames still pass).
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, count ? k.data() : nullptr,
                   static_cast<socklen_t>(count * sizeof(can_filter))) < 0) {
    fail(errno);
    return false;
  }
  return true;
}

bool CanSocket::accept_all() {
  const CanFilter all[] = {{0, 0, false}, {0, 0, true}};
  return set_filters(all, 2);
}

int CanSocket::receive_buffer_bytes() const {
  int v = 0;
  socklen_t len = sizeof(v);
  if (::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &v, &len) < 0) return -1;
  return v;
}

}  // namespace hddservo::hal::socketcan

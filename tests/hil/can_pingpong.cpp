// can_pingpong: two-process lockstep ping-pong over a SocketCAN interface (vcan0), the ceiling
// of a lockstep HIL loop before any computation.
//
//   can_pingpong echo IFACE              answer every request frame until the stop frame
//   can_pingpong ping IFACE N [--fd]     N round trips, each checked (order, id, length, bytes)
//
// Frames: request 0x100 -> reply 0x101 (measured), hello 0x110 -> 0x111 (handshake, so ping
// never races the echo's bind), stop 0x120 (echo exits). Each side installs CAN_RAW_FILTER for
// exactly the ids it consumes; --fd (64-byte CAN FD frames) first checks with SIOCGIFMTU that
// the interface has CANFD_MTU, then enables CAN_RAW_FD_FRAMES, as can-utils' candump does.
// The echo follows the sender's frame type: it enables CAN_RAW_FD_FRAMES when the MTU allows, so
// it receives and answers classic and FD requests alike.
//
// Built -static so that it runs in the vcan VM without copying libraries (tests/hil/).
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string_view>
#include <vector>

namespace {

constexpr canid_t kReqId = 0x100;
constexpr canid_t kRspId = 0x101;
constexpr canid_t kHelloId = 0x110;
constexpr canid_t kHelloRspId = 0x111;
constexpr canid_t kStopId = 0x120;

constexpr int kIdleTimeoutMs = 10000;  // echo gives up when nothing arrives for this long
constexpr int kReplyTimeoutMs = 2000;  // ping gives up on a reply after this long

double now_s() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

void perr(const char* what) { std::fprintf(stderr, "can_pingpong: %s: %s\n", what, std::strerror(errno)); }

// The expected payload of round trip `seq`: sequence number little-endian, then a pattern that
// depends on every bit of it (catches corrupted, stale and reordered frames alike).
void fill_payload(uint32_t seq, uint8_t* data, size_t len) {
  for (size_t i = 0; i < 4 && i < len; ++i) data[i] = static_cast<uint8_t>(seq >> (8 * i));
  uint32_t x = seq * 2654435761u + 0x9e3779b9u;
  for (size_t i = 4; i < len; ++i) {
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    data[i] = static_cast<uint8_t>(x);
  }
}

struct Socket {
  int fd = -1;
  bool fd_frames = false;  // CAN_RAW_FD_FRAMES enabled
  ~Socket() {
    if (fd >= 0) close(fd);
  }
};

// Opens a raw CAN socket on `ifname`, installs `filters`, and enables CAN FD frames when `want_fd`
// and the interface MTU is CANFD_MTU. Returns false (with a message) on any failure.
bool open_can(Socket& s, const char* ifname, const std::vector<can_filter>& filters, bool want_fd, bool need_fd) {
  s.fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (s.fd < 0) {
    perr("socket(PF_CAN, SOCK_RAW, CAN_RAW)");
    return false;
  }
  ifreq ifr{};
  if (std::strlen(ifname) >= sizeof(ifr.ifr_name)) {
    std::fprintf(stderr, "can_pingpong: interface name too long: %s\n", ifname);
    return false;
  }
  std::strncpy(ifr.ifr_name, ifname, sizeof(ifr.ifr_name) - 1);
  if (ioctl(s.fd, SIOCGIFINDEX, &ifr) < 0) {
    perr("SIOCGIFINDEX");
    return false;
  }
  const int ifindex = ifr.ifr_ifindex;

  // Only the ids this side consumes reach the socket: no wakeups for the other direction.
  if (setsockopt(s.fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                 static_cast<socklen_t>(filters.size() * sizeof(can_filter))) < 0) {
    perr("setsockopt(CAN_RAW_FILTER)");
    return false;
  }
  // Error frames are of no use to a lockstep loop: none (the default, said explicitly).
  can_err_mask_t err_mask = 0;
  if (setsockopt(s.fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask)) < 0) {
    perr("setsockopt(CAN_RAW_ERR_FILTER)");
    return false;
  }

  if (want_fd) {
    // CAN FD frames only make sense on an interface that carries them: check the MTU first.
    if (ioctl(s.fd, SIOCGIFMTU, &ifr) < 0) {
      perr("SIOCGIFMTU");
      return false;
    }
    if (ifr.ifr_mtu == static_cast<int>(CANFD_MTU)) {
      const int on = 1;
      if (setsockopt(s.fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof(on)) < 0) {
        perr("setsockopt(CAN_RAW_FD_FRAMES)");
        return false;
      }
      s.fd_frames = true;
    } else if (need_fd) {
      std::fprintf(stderr, "can_pingpong: %s has MTU %d, not CANFD_MTU %zu: no CAN FD (ip link set %s mtu 72)\n",
                   ifname, ifr.ifr_mtu, CANFD_MTU, ifname);
      return false;
    }
  }

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex;
  if (bind(s.fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) < 0) {
    perr("bind");
    return false;
  }
  return true;
}

// Waits up to timeout_ms for a frame; returns bytes read (CAN_MTU or CANFD_MTU), 0 on timeout,
// -1 on error.
ssize_t recv_frame(int fd, canfd_frame& f, int timeout_ms) {
  pollfd p{fd, POLLIN, 0};
  const int r = poll(&p, 1, timeout_ms);
  if (r < 0) {
    if (errno == EINTR) return 0;
    perr("poll");
    return -1;
  }
  if (r == 0) return 0;
  const ssize_t n = read(fd, &f, sizeof(f));
  if (n < 0) {
    perr("read");
    return -1;
  }
  if (n != static_cast<ssize_t>(CAN_MTU) && n != static_cast<ssize_t>(CANFD_MTU)) {
    std::fprintf(stderr, "can_pingpong: short read of %zd bytes\n", n);
    return -1;
  }
  return n;
}

bool send_frame(int fd, const canfd_frame& f, size_t mtu) {
  const ssize_t n = write(fd, &f, mtu);
  if (n != static_cast<ssize_t>(mtu)) {
    perr("write");
    return false;
  }
  return true;
}

int run_echo(const char* ifname) {
  Socket s;
  const std::vector<can_filter> filters{{kReqId, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG},
                                        {kHelloId, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG},
                                        {kStopId, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG}};
  if (!open_can(s, ifname, filters, /*want_fd=*/true, /*need_fd=*/false)) return 2;
  std::printf("echo: ready on %s (CAN FD frames %s)\n", ifname, s.fd_frames ? "on" : "off");
  std::fflush(stdout);
  uint64_t echoed = 0;
  for (;;) {
    canfd_frame f{};
    const ssize_t n = recv_frame(s.fd, f, kIdleTimeoutMs);
    if (n < 0) return 2;
    if (n == 0) {
      std::fprintf(stderr, "echo: nothing for %d ms after %llu frames, giving up\n", kIdleTimeoutMs,
                   static_cast<unsigned long long>(echoed));
      return 1;
    }
    const canid_t id = f.can_id & CAN_SFF_MASK;
    if (id == kStopId) break;
    f.can_id = (id == kReqId) ? kRspId : kHelloRspId;
    if (!send_frame(s.fd, f, static_cast<size_t>(n))) return 2;
    if (id == kReqId) ++echoed;
  }
  std::printf("echo: %llu frames echoed\n", static_cast<unsigned long long>(echoed));
  return 0;
}

int run_ping(const char* ifname, uint32_t n_trips, bool fd) {
  Socket s;
  const std::vector<can_filter> filters{{kRspId, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG},
                                        {kHelloRspId, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG}};
  if (!open_can(s, ifname, filters, fd, /*need_fd=*/fd)) return 2;
  const size_t mtu = fd ? CANFD_MTU : CAN_MTU;
  const uint8_t len = fd ? 64 : 8;

  // Handshake: hello every 20 ms until the echo answers (it may still be starting up).
  bool hello_ok = false;
  for (int attempt = 0; attempt < 500 && !hello_ok; ++attempt) {
    canfd_frame h{};
    h.can_id = kHelloId;
    h.len = 1;
    h.data[0] = static_cast<uint8_t>(attempt);
    if (!send_frame(s.fd, h, CAN_MTU)) return 2;
    canfd_frame r{};
    const ssize_t got = recv_frame(s.fd, r, 20);
    if (got < 0) return 2;
    hello_ok = got > 0 && (r.can_id & CAN_SFF_MASK) == kHelloRspId;
  }
  if (!hello_ok) {
    std::fprintf(stderr, "ping: no answer from the echo on %s within 10 s\n", ifname);
    return 1;
  }
  // Drain late hello answers so they can't be mistaken for replies.
  for (;;) {
    canfd_frame r{};
    const ssize_t got = recv_frame(s.fd, r, 50);
    if (got < 0) return 2;
    if (got == 0) break;
  }

  std::vector<double> rtt_us;
  rtt_us.reserve(n_trips);
  uint32_t bad = 0;
  const double t0 = now_s();
  for (uint32_t seq = 0; seq < n_trips; ++seq) {
    canfd_frame q{};
    q.can_id = kReqId;
    q.len = len;
    if (fd) q.flags = CANFD_BRS;
    fill_payload(seq, q.data, len);
    const double ts = now_s();
    if (!send_frame(s.fd, q, mtu)) return 2;
    canfd_frame r{};
    const ssize_t got = recv_frame(s.fd, r, kReplyTimeoutMs);
    if (got < 0) return 2;
    if (got == 0) {
      std::fprintf(stderr, "ping: no reply to round trip %u within %d ms\n", seq, kReplyTimeoutMs);
      return 1;
    }
    rtt_us.push_back((now_s() - ts) * 1e6);
    const bool ok = static_cast<size_t>(got) == mtu && (r.can_id & CAN_SFF_MASK) == kRspId &&
                    !(r.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) && r.len == len &&
                    std::memcmp(r.data, q.data, len) == 0;
    if (!ok) {
      if (bad < 5) {
        uint32_t got_seq = 0;
        for (size_t i = 0; i < 4 && i < r.len; ++i) got_seq |= static_cast<uint32_t>(r.data[i]) << (8 * i);
        std::fprintf(stderr, "ping: round trip %u: bad reply id 0x%x len %u (seq field %u, %zd bytes)\n", seq, r.can_id,
                     r.len, got_seq, got);
      }
      ++bad;
    }
  }
  const double elapsed = now_s() - t0;

  canfd_frame stop{};
  stop.can_id = kStopId;
  stop.len = 0;
  if (!send_frame(s.fd, stop, CAN_MTU)) return 2;

  std::sort(rtt_us.begin(), rtt_us.end());
  auto pct = [&](double p) { return rtt_us[static_cast<size_t>(p * static_cast<double>(rtt_us.size() - 1))]; };
  std::printf("ping: %u round trips of %u-byte %s frames on %s in %.3f s: %.0f round trips/s\n", n_trips, len,
              fd ? "CAN FD" : "classic CAN", ifname, elapsed, static_cast<double>(n_trips) / elapsed);
  if (!rtt_us.empty()) {
    std::printf("ping: round-trip time us: min %.1f  median %.1f  p99 %.1f  max %.1f\n", rtt_us.front(), pct(0.5),
                pct(0.99), rtt_us.back());
  }
  if (bad != 0) {
    std::printf("ping: FAIL: %u of %u replies wrong\n", bad, n_trips);
    return 1;
  }
  std::printf("ping: all %u replies in order with the right payload\n", n_trips);
  return 0;
}

int usage() {
  std::fprintf(stderr,
               "usage: can_pingpong echo IFACE\n"
               "       can_pingpong ping IFACE N [--fd]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return usage();
  const std::string_view mode = argv[1];
  if (mode == "echo" && argc == 3) return run_echo(argv[2]);
  if (mode == "ping" && (argc == 4 || argc == 5)) {
    char* end = nullptr;
    const unsigned long n = std::strtoul(argv[3], &end, 10);
    if (*end != '\0' || n == 0 || n > 100000000ul) return usage();
    const bool fd = argc == 5 && std::string_view(argv[4]) == "--fd";
    if (argc == 5 && !fd) return usage();
    return run_ping(argv[2], static_cast<uint32_t>(n), fd);
  }
  return usage();
}

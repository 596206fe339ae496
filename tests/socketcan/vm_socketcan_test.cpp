// CanSocket against a real SocketCAN vcan0, run inside the vcan VM (scripts/vcan-vm; the guest
// script guest/socketcan_vm.sh sets vcan0 to MTU 72 and adds a classic-only vcan1 at MTU 16).
// Linked -static without sanitizers (tests/socketcan/CMakeLists.txt).
//
//   vm_socketcan_test [gtest flags]             the tests
//   vm_socketcan_test write-log FILE N          N mixed frames as a candump log (for canplayer)
//   vm_socketcan_test compare-logs A B          same frames (ids, flags, data; not timestamps)?
//   vm_socketcan_test measure                   print timer lateness and send->receive latency
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/epoll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "hal/socketcan/can_socket.hpp"
#include "hal/socketcan/candump_log.hpp"
#include "hal/socketcan/latency_histogram.hpp"
#include "hal/socketcan/periodic_timer.hpp"

namespace sc = hddservo::hal::socketcan;
using hddservo::hal::CanErrorState;
using hddservo::hal::CanFilter;
using hddservo::hal::CanFrame;
using hddservo::hal::CanSendStatus;
using namespace std::chrono_literals;

namespace {

constexpr const char* kIf = "vcan0";

CanFrame frame(std::uint32_t id, std::uint8_t len, bool ext = false, bool fd = false, bool brs = false,
               std::uint8_t seed = 0) {
  CanFrame f;
  f.id = id;
  f.extended = ext;
  f.fd = fd;
  f.bit_rate_switch = brs;
  f.length = len;
  for (std::uint8_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(seed + i * 7 + 1);
  return f;
}

sc::CanSocketOptions fd_options() {
  sc::CanSocketOptions o;
  o.fd = true;
  return o;
}

// Drains everything queued (so one test's frames never reach the next).
void drain(sc::CanSocket& s) {
  CanFrame f;
  sc::RxInfo i;
  while (s.receive_wait(f, i, 20ms)) {
  }
}

bool has_interface(const char* name) { return if_nametoindex(name) != 0; }

}  // namespace

TEST(VmCanSocket, ClassicSendReceive) {
  sc::CanSocket tx(kIf), rx(kIf);
  EXPECT_GT(tx.interface_index(), 0);
  EXPECT_EQ(tx.interface_name(), "vcan0");
  const CanFrame sent = frame(0x101, 8);
  ASSERT_EQ(tx.send(sent), CanSendStatus::ok);
  CanFrame got;
  sc::RxInfo info;
  ASSERT_TRUE(rx.receive_wait(got, info, 1s));
  EXPECT_EQ(got, sent);
  EXPECT_GT(info.timestamp_ns, 0);
  EXPECT_TRUE(info.local_origin);  // sent from this host
  EXPECT_FALSE(info.tx_confirmation);
  EXPECT_EQ(tx.counters().tx_frames, 1u);
  EXPECT_EQ(rx.counters().rx_frames, 1u);
  // Extended id and an empty frame.
  const CanFrame ext = frame(0x1ABCDEF0, 0, true);
  ASSERT_EQ(tx.send(ext), CanSendStatus::ok);
  ASSERT_TRUE(rx.receive_wait(got, 1s));
  EXPECT_EQ(got, ext);
  // The sender does not see its own frames (no tx_confirmation).
  EXPECT_FALSE(tx.receive(got));
  // Nothing more: receive() and receive_wait() time out.
  EXPECT_FALSE(rx.receive(got));
  EXPECT_FALSE(rx.receive_wait(got, 20ms));
}

TEST(VmCanSocket, FdSendReceive) {
  sc::CanSocket tx(kIf, fd_options()), rx(kIf, fd_options());
  ASSERT_EQ(tx.mtu(), 72) << "the guest script sets vcan0 to MTU 72";
  ASSERT_TRUE(tx.fd_enabled());
  sc::CanSocket classic_rx(kIf);  // no CAN_RAW_FD_FRAMES: the kernel does not deliver FD frames
  EXPECT_FALSE(classic_rx.fd_enabled());
  for (std::uint8_t len : {0, 1, 8, 12, 16, 20, 24, 32, 48, 64}) {
    const CanFrame sent = frame(0x180 + len, len, len % 2 == 1, true, len >= 32, len);
    ASSERT_EQ(tx.send(sent), CanSendStatus::ok) << int(len);
    CanFrame got;
    ASSERT_TRUE(rx.receive_wait(got, 1s)) << int(len);
    EXPECT_EQ(got, sent) << int(len);
  }
  // A classic frame through FD sockets stays classic.
  const CanFrame c = frame(0x77, 5);
  ASSERT_EQ(tx.send(c), CanSendStatus::ok);
  CanFrame got;
  ASSERT_TRUE(rx.receive_wait(got, 1s));
  EXPECT_EQ(got, c);
  ASSERT_TRUE(classic_rx.receive_wait(got, 1s));  // the classic socket gets only this one
  EXPECT_EQ(got, c);
  EXPECT_FALSE(classic_rx.receive_wait(got, 20ms));
  // require_fd is satisfied on MTU 72.
  sc::CanSocketOptions require;
  require.require_fd = true;
  EXPECT_NO_THROW(sc::CanSocket(kIf, require));
}

TEST(VmCanSocket, ClassicOnlyInterface) {
  if (!has_interface("vcan1")) GTEST_SKIP() << "no vcan1 (the guest script creates it at MTU 16)";
  sc::CanSocket s("vcan1", fd_options());
  EXPECT_EQ(s.mtu(), 16);
  EXPECT_FALSE(s.fd_enabled());  // MTU checked before CAN_RAW_FD_FRAMES
  EXPECT_EQ(s.send(frame(0x1, 12, false, true)), CanSendStatus::invalid_frame);
  EXPECT_EQ(s.send(frame(0x1, 8)), CanSendStatus::ok);
  try {
    sc::CanSocketOptions require;
    require.require_fd = true;
    sc::CanSocket fd_only("vcan1", require);
    FAIL() << "require_fd accepted MTU 16";
  } catch (const sc::SocketCanError& e) {
    EXPECT_NE(std::string(e.what()).find("vcan1: SIOCGIFMTU: MTU 16 is not CANFD_MTU"), std::string::npos) << e.what();
  }
}

TEST(VmCanSocket, FiltersPassOnlyWantedIds) {
  sc::CanSocketOptions o;
  o.filters = {CanFilter{0x101, 0x7FF, false}, CanFilter{0x1000000, 0x1FFFFF00, true}};
  sc::CanSocket tx(kIf), rx(kIf, o);
  const CanFrame frames[] = {
      frame(0x100, 1),           frame(0x101, 1),          frame(0x102, 1),
      frame(0x1000005, 1, true), frame(0x101, 1, true),  // extended 0x101 must not pass the 11-bit filter
      frame(0x2000005, 1, true), frame(0x10000FF, 2, true)};
  for (const auto& f : frames) ASSERT_EQ(tx.send(f), CanSendStatus::ok);
  std::vector<CanFrame> got;
  CanFrame f;
  while (rx.receive_wait(f, 50ms)) got.push_back(f);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0], frames[1]);
  EXPECT_EQ(got[1], frames[3]);
  EXPECT_EQ(got[2], frames[6]);

  // At run time: count 0 passes nothing, accept_all() everything.
  ASSERT_TRUE(rx.set_filters(nullptr, 0));
  ASSERT_EQ(tx.send(frame(0x101, 1)), CanSendStatus::ok);
  EXPECT_FALSE(rx.receive_wait(f, 50ms));
  ASSERT_TRUE(rx.accept_all());
  ASSERT_EQ(tx.send(frame(0x123, 1)), CanSendStatus::ok);
  ASSERT_EQ(tx.send(frame(0x1234567, 1, true)), CanSendStatus::ok);
  ASSERT_TRUE(rx.receive_wait(f, 1s));
  EXPECT_EQ(f.id, 0x123u);
  ASSERT_TRUE(rx.receive_wait(f, 1s));
  EXPECT_EQ(f.id, 0x1234567u);
  const CanFilter one{0x200, 0x700, false};  // 0x200..0x2FF
  ASSERT_TRUE(rx.set_filters(&one, 1));
  ASSERT_EQ(tx.send(frame(0x1FF, 1)), CanSendStatus::ok);
  ASSERT_EQ(tx.send(frame(0x2AB, 1)), CanSendStatus::ok);
  ASSERT_TRUE(rx.receive_wait(f, 1s));
  EXPECT_EQ(f.id, 0x2ABu);
  EXPECT_FALSE(rx.receive_wait(f, 20ms));
}

TEST(VmCanSocket, TxConfirmation) {
  sc::CanSocketOptions o = fd_options();
  o.tx_confirmation = true;
  sc::CanSocket tx(kIf, o), rx(kIf, fd_options());
  const CanFrame sent = frame(0x181, 64, false, true, true, 3);
  ASSERT_EQ(tx.send(sent), CanSendStatus::ok);
  CanFrame got;
  sc::RxInfo info;
  ASSERT_TRUE(tx.receive_wait(got, info, 1s));
  EXPECT_TRUE(info.tx_confirmation);  // MSG_CONFIRM: our own frame went out
  EXPECT_TRUE(info.local_origin);
  EXPECT_EQ(got, sent);
  EXPECT_EQ(tx.stats().tx_confirmed, 1u);
  EXPECT_EQ(tx.counters().rx_frames, 0u);  // a confirmation is not a received frame
  // Another socket gets it as a normal frame.
  ASSERT_TRUE(rx.receive_wait(got, info, 1s));
  EXPECT_FALSE(info.tx_confirmation);
  // The plain receive() counts confirmations and skips them.
  ASSERT_EQ(tx.send(sent), CanSendStatus::ok);
  EXPECT_FALSE(tx.receive_wait(got, 100ms));
  EXPECT_EQ(tx.stats().tx_confirmed, 2u);
  drain(rx);
}

TEST(VmCanSocket, InvalidFramesRefusedNotTruncated) {
  sc::CanSocket fd_tx(kIf, fd_options()), classic_tx(kIf), rx(kIf, fd_options());
  CanFrame too_long = frame(0x10, 8);
  too_long.length = 9;
  EXPECT_EQ(fd_tx.send(too_long), CanSendStatus::invalid_frame);  // classic 9 bytes
  CanFrame fd9 = frame(0x10, 8, false, true);
  fd9.length = 9;
  EXPECT_EQ(fd_tx.send(fd9), CanSendStatus::invalid_frame);  // not a DLC length
  fd9.length = 65;
  EXPECT_EQ(fd_tx.send(fd9), CanSendStatus::invalid_frame);
  EXPECT_EQ(fd_tx.send(frame(0x800, 1)), CanSendStatus::invalid_frame);  // 12-bit id as 11-bit
  EXPECT_EQ(fd_tx.send(frame(0x20000000, 1, true)), CanSendStatus::invalid_frame);
  EXPECT_EQ(fd_tx.send(frame(0x10, 8, false, false, true)), CanSendStatus::invalid_frame);  // BRS on classic
  EXPECT_EQ(classic_tx.send(frame(0x10, 12, false, true)), CanSendStatus::invalid_frame);   // FD, no FD socket
  EXPECT_EQ(fd_tx.stats().invalid_frames, 6u);
  EXPECT_EQ(classic_tx.stats().invalid_frames, 1u);
  EXPECT_EQ(fd_tx.counters().tx_frames, 0u);
  CanFrame got;
  EXPECT_FALSE(rx.receive_wait(got, 50ms));  // nothing went out
}

TEST(VmCanSocket, RxOverflowCounted) {
  sc::CanSocketOptions small;
  small.receive_buffer_bytes = 1;  // the kernel clamps to its minimum: a handful of frames
  sc::CanSocket tx(kIf), rx(kIf, small);
  std::printf("[ info     ] SO_RCVBUF of the flooded socket: %d bytes\n", rx.receive_buffer_bytes());
  int sent = 0, full = 0;
  for (int i = 0; i < 2000; ++i) {
    const auto st = tx.send(frame(0x300, 8, false, false, false, static_cast<std::uint8_t>(i)));
    if (st == CanSendStatus::ok) ++sent;
    if (st == CanSendStatus::queue_full) ++full;
  }
  std::printf("[ info     ] flood: %d sent, %d queue_full (tx_dropped %u)\n", sent, full, tx.counters().tx_dropped);
  EXPECT_EQ(static_cast<std::uint32_t>(full), tx.counters().tx_dropped);
  CanFrame f;
  int received = 0;
  while (rx.receive_wait(f, 50ms)) ++received;
  // SO_RXQ_OVFL reports the drop count on frames queued after a drop: one more frame carries it.
  ASSERT_EQ(tx.send(frame(0x300, 1)), CanSendStatus::ok);
  if (rx.receive_wait(f, 1s)) ++received;
  std::printf("[ info     ] received %d of %d, rx_overruns %u\n", received, sent + 1, rx.counters().rx_overruns);
  EXPECT_LT(received, sent + 1);
  EXPECT_GT(rx.counters().rx_overruns, 0u);
  EXPECT_EQ(rx.counters().rx_overruns, rx.stats().kernel_drops);
  // Drops elsewhere (the netdev backlog) are not the socket's: at most every frame is accounted for.
  EXPECT_LE(static_cast<int>(rx.counters().rx_overruns) + received, sent + 1);
}

TEST(VmCanSocket, ErrorStateNoErrors) {
  sc::CanSocket tx(kIf), rx(kIf);
  ASSERT_EQ(tx.send(frame(0x55, 2)), CanSendStatus::ok);
  CanFrame f;
  ASSERT_TRUE(rx.receive_wait(f, 1s));
  EXPECT_EQ(rx.error_state(), CanErrorState::active);
  EXPECT_EQ(rx.counters().error_frames, 0u);
  EXPECT_EQ(rx.counters().rx_overruns, 0u);
  EXPECT_EQ(tx.error_state(), CanErrorState::active);
}

TEST(VmCanSocket, InjectedErrorFramesAreDecoded) {
  // vcan never makes error frames; a raw socket can write one with CAN_ERR_FLAG, and af_can
  // delivers it to sockets whose CAN_RAW_ERR_FILTER matches its class.
  sc::CanSocketOptions slow_retry;
  slow_retry.bus_off_retry = std::chrono::seconds(30);  // the RESTARTED frame ends bus-off here
  sc::CanSocket rx(kIf, slow_retry);
  sc::CanSocketOptions no_err;
  no_err.error_frames = false;
  sc::CanSocket deaf(kIf, no_err);
  const int raw = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  ASSERT_GE(raw, 0);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(if_nametoindex(kIf));
  ASSERT_EQ(::bind(raw, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  auto inject = [&](std::uint32_t cls, std::uint8_t d1) {
    can_frame e{};
    e.can_id = CAN_ERR_FLAG | cls;
    e.len = CAN_ERR_DLC;
    e.data[1] = d1;
    return ::write(raw, &e, sizeof(e)) == static_cast<ssize_t>(sizeof(e));
  };
  if (!inject(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE)) {
    ::close(raw);
    GTEST_SKIP() << "the kernel refused to send an error frame: " << std::strerror(errno);
  }
  CanFrame f;
  EXPECT_FALSE(rx.receive_wait(f, 100ms));  // consumed, not returned
  if (rx.counters().error_frames == 0) {
    ::close(raw);
    GTEST_SKIP() << "error frame sent but not delivered on this kernel";
  }
  EXPECT_EQ(rx.error_state(), CanErrorState::passive);
  ASSERT_TRUE(inject(CAN_ERR_BUSOFF, 0));
  EXPECT_FALSE(rx.receive_wait(f, 100ms));
  EXPECT_EQ(rx.error_state(), CanErrorState::bus_off);
  EXPECT_EQ(rx.send(frame(0x1, 1)), CanSendStatus::bus_off);  // refused while bus-off
  ASSERT_TRUE(inject(CAN_ERR_RESTARTED, 0));
  EXPECT_FALSE(rx.receive_wait(f, 100ms));
  EXPECT_EQ(rx.error_state(), CanErrorState::active);
  EXPECT_EQ(rx.counters().error_frames, 3u);
  EXPECT_EQ(rx.error_details().bus_off_events, 1u);
  EXPECT_EQ(rx.send(frame(0x1, 1)), CanSendStatus::ok);
  EXPECT_EQ(deaf.counters().error_frames, 0u);  // CAN_RAW_ERR_FILTER 0: none
  drain(deaf);
  EXPECT_EQ(deaf.counters().error_frames, 0u);
  ::close(raw);
}

// No RESTARTED frame after a BUSOFF: send() retries after bus_off_retry, and the driver's
// acceptance ends bus-off (it used to latch until a RESTARTED frame that may never come).
TEST(VmCanSocket, BusOffEndsWithoutARestartedFrame) {
  sc::CanSocketOptions o;
  o.bus_off_retry = 50ms;
  sc::CanSocket rx(kIf, o);
  sc::CanSocket other(kIf);
  const int raw = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  ASSERT_GE(raw, 0);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(if_nametoindex(kIf));
  ASSERT_EQ(::bind(raw, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  can_frame e{};
  e.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  e.len = CAN_ERR_DLC;
  if (::write(raw, &e, sizeof(e)) != static_cast<ssize_t>(sizeof(e))) {
    ::close(raw);
    GTEST_SKIP() << "the kernel refused to send an error frame: " << std::strerror(errno);
  }
  CanFrame f;
  EXPECT_FALSE(rx.receive_wait(f, 100ms));  // waits >= 100 ms, twice the retry interval
  if (rx.counters().error_frames == 0) {
    ::close(raw);
    GTEST_SKIP() << "error frame sent but not delivered on this kernel";
  }
  ASSERT_EQ(rx.error_state(), CanErrorState::bus_off);
  EXPECT_EQ(rx.send(frame(0x2, 1)), CanSendStatus::ok);
  EXPECT_EQ(rx.error_state(), CanErrorState::active);
  EXPECT_EQ(rx.error_details().bus_off_recoveries, 1u);
  EXPECT_EQ(rx.error_details().restarts, 0u);
  drain(other);
  drain(rx);
  ::close(raw);
}

TEST(VmCanSocket, TimestampsMonotonic) {
  for (auto mode : {sc::Timestamping::nanoseconds, sc::Timestamping::microseconds}) {
    sc::CanSocketOptions o;
    o.timestamps = mode;
    sc::CanSocket tx(kIf), rx(kIf, o);
    std::int64_t last = 0;
    int n = 0;
    for (int i = 0; i < 300; ++i) {
      ASSERT_EQ(tx.send(frame(0x400, 4, false, false, false, static_cast<std::uint8_t>(i))), CanSendStatus::ok);
      if (i % 3 == 2) {  // read in bursts, so some frames wait in the queue
        CanFrame f;
        sc::RxInfo info;
        while (rx.receive(f, info)) {
          EXPECT_GT(info.timestamp_ns, 0);
          EXPECT_GE(info.timestamp_ns, last) << n;
          if (mode == sc::Timestamping::microseconds) {
            EXPECT_EQ(info.timestamp_ns % 1000, 0);
          }
          last = info.timestamp_ns;
          ++n;
        }
      }
    }
    EXPECT_EQ(n, 300);
  }
  sc::CanSocketOptions none;
  none.timestamps = sc::Timestamping::none;
  sc::CanSocket tx(kIf), rx(kIf, none);
  ASSERT_EQ(tx.send(frame(0x400, 1)), CanSendStatus::ok);
  CanFrame f;
  sc::RxInfo info;
  ASSERT_TRUE(rx.receive_wait(f, info, 1s));
  EXPECT_EQ(info.timestamp_ns, 0);
}

TEST(VmCanSocket, EpollOnFd) {
  sc::CanSocket tx(kIf), rx(kIf);
  const int ep = epoll_create1(EPOLL_CLOEXEC);
  ASSERT_GE(ep, 0);
  epoll_event ev{};
  ev.events = EPOLLIN;
  ASSERT_EQ(epoll_ctl(ep, EPOLL_CTL_ADD, rx.fd(), &ev), 0);
  epoll_event out{};
  EXPECT_EQ(epoll_wait(ep, &out, 1, 0), 0);
  ASSERT_EQ(tx.send(frame(0x42, 1)), CanSendStatus::ok);
  EXPECT_EQ(epoll_wait(ep, &out, 1, 1000), 1);
  CanFrame f;
  EXPECT_TRUE(rx.receive(f));
  EXPECT_EQ(epoll_wait(ep, &out, 1, 0), 0);
  ::close(ep);
}

TEST(VmCanSocket, MissingInterfaceClearError) {
  try {
    sc::CanSocket s("vcan9");
    FAIL() << "constructed on a missing interface";
  } catch (const sc::SocketCanError& e) {
    EXPECT_EQ(e.code().value(), ENODEV);
    EXPECT_NE(std::string(e.what()).find("vcan9: SIOCGIFINDEX: No such device - no such interface"), std::string::npos)
        << e.what();
    std::printf("[ info     ] %s\n", e.what());
  }
  try {
    sc::CanSocket s("lo");  // exists, but is not CAN
    FAIL() << "bound a CAN socket to lo";
  } catch (const sc::SocketCanError& e) {
    EXPECT_NE(std::string(e.what()).find("lo: bind"), std::string::npos) << e.what();
    std::printf("[ info     ] %s\n", e.what());
  }
}

TEST(VmCanSocket, MoveKeepsTheSocket) {
  sc::CanSocket a(kIf), rx(kIf);
  sc::CanSocket b(std::move(a));
  EXPECT_EQ(a.fd(), -1);
  ASSERT_EQ(b.send(frame(0x9, 1)), CanSendStatus::ok);
  CanFrame f;
  EXPECT_TRUE(rx.receive_wait(f, 1s));
}

namespace {

int write_log(const char* path, int n) {
  sc::CandumpLog log(path);
  for (int i = 0; i < n; ++i) {
    const std::uint8_t fd_len[] = {0, 3, 8, 12, 20, 48, 64};
    CanFrame f;
    switch (i % 4) {
      case 0:
        f = frame(static_cast<std::uint32_t>(0x100 + i % 0x700), static_cast<std::uint8_t>(i % 9));
        break;
      case 1:
        f = frame(static_cast<std::uint32_t>(0x1000000 + i), static_cast<std::uint8_t>(i % 9), true);
        break;
      case 2:
        f = frame(static_cast<std::uint32_t>(0x200 + i % 0x500), fd_len[i % 7], false, true, i % 8 == 2);
        break;
      default:
        f = frame(static_cast<std::uint32_t>(0x1F000000 + i), fd_len[i % 7], true, true, true);
        break;
    }
    for (std::uint8_t b = 0; b < f.length; ++b) f.data[b] = static_cast<std::uint8_t>(i + b * 31);
    if (!log.write(1'700'000'000'000'000'000 + static_cast<std::int64_t>(i) * 100'000, kIf, f)) {
      std::fprintf(stderr, "write_log: frame %d refused by the log\n", i);
      return 1;
    }
  }
  log.close();
  return 0;
}

int compare_logs(const char* a, const char* b) {
  const auto x = sc::read_candump_log(std::string(a));
  const auto y = sc::read_candump_log(std::string(b));
  if (x.size() != y.size()) {
    std::fprintf(stderr, "compare-logs: %zu vs %zu records\n", x.size(), y.size());
    return 1;
  }
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(x[i].frame == y[i].frame) || x[i].interface != y[i].interface) {
      std::fprintf(stderr, "compare-logs: record %zu differs:\n  %s  %s", i, sc::format_candump_line(x[i]).c_str(),
                   sc::format_candump_line(y[i]).c_str());
      return 1;
    }
  }
  std::printf("compare-logs: %zu records identical (ids, FD/BRS, data)\n", x.size());
  return 0;
}

// Figures for docs/socketcan.md: printed, never asserted.
int measure() {
  const auto rt = sc::try_realtime(80, true);
  std::printf("measure: realtime: %s\n", rt.summary().c_str());
  sc::LatencyHistogram late;
  sc::PeriodicTimer timer;
  timer.start();
  for (int i = 0; i < 5000; ++i) late.record(timer.wait_next());
  std::printf("measure: PeriodicTimer 100 us, %llu wake-ups: lateness %s\n",
              static_cast<unsigned long long>(timer.wakeups()), late.to_string().c_str());
  std::printf("measure: deadline misses %llu, periods skipped %llu of %llu\n",
              static_cast<unsigned long long>(timer.deadline_misses()),
              static_cast<unsigned long long>(timer.skipped_periods()), static_cast<unsigned long long>(timer.tick()));

  sc::CanSocket tx(kIf), rx(kIf);
  sc::LatencyHistogram one_way;
  for (int i = 0; i < 5000; ++i) {
    const auto t0 = sc::MonotonicClock::now_ns();
    if (tx.send(frame(0x101, 8)) != CanSendStatus::ok) return 1;
    CanFrame f;
    if (!rx.receive_wait(f, 1s)) return 1;
    one_way.record_ns(sc::MonotonicClock::now_ns() - t0);
  }
  std::printf("measure: send -> receive_wait on vcan0 (same process), 8-byte frames: %s\n",
              one_way.to_string().c_str());

  const auto path = "/tmp/measure.log";
  sc::CandumpLog log(path);
  const auto t0 = sc::MonotonicClock::now_ns();
  const CanFrame f = frame(0x101, 8);
  int refused = 0;
  for (int i = 0; i < 100000; ++i) refused += !log.write(1'700'000'000'000'000'000 + i * 100'000LL, kIf, f);
  const auto t1 = sc::MonotonicClock::now_ns();
  log.close();
  if (refused != 0) {
    std::fprintf(stderr, "measure: %d frames refused by the log\n", refused);
    return 1;
  }
  std::printf("measure: CandumpLog 100000 classic lines: %.0f ns/line, %llu write(2) calls\n",
              static_cast<double>(t1 - t0) / 1e5, static_cast<unsigned long long>(log.syscalls()));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::string(argv[1]) == "write-log" && argc == 4) return write_log(argv[2], std::atoi(argv[3]));
  if (argc >= 2 && std::string(argv[1]) == "compare-logs" && argc == 4) return compare_logs(argv[2], argv[3]);
  if (argc >= 2 && std::string(argv[1]) == "measure") return measure();
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}

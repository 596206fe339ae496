// CanSocket: a raw SocketCAN socket (PF_CAN, SOCK_RAW, CAN_RAW) bound to one interface, set up
// the way can-utils' candump/cansend do it, behind the HAL's CanController concept.
//
//   - CAN FD (CAN_RAW_FD_FRAMES) only after SIOCGIFMTU says the interface has CANFD_MTU;
//   - acceptance filters through CAN_RAW_FILTER (hal::CanFilter, RTR frames never pass);
//   - receive timestamps via recvmsg + SO_TIMESTAMPNS (or SO_TIMESTAMP);
//   - kernel-side RX drops via SO_RXQ_OVFL, counted into CanCounters::rx_overruns;
//   - error frames via CAN_RAW_ERR_FILTER, decoded into CanErrorState and ErrorDetails;
//   - optional TX confirmation with CAN_RAW_RECV_OWN_MSGS (the echo carries MSG_CONFIRM).
//
// send() and receive() never block (MSG_DONTWAIT); receive_wait() waits with ppoll; fd() is there
// for an epoll loop. The constructor throws SocketCanError naming the interface and the failing
// call; after construction nothing throws: failures are statuses and counters. One thread per
// socket (no internal locking); send() and receive() allocate nothing.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "hal/can_frame.hpp"
#include "hal/interfaces.hpp"

namespace hddservo::hal::socketcan {

// A failed system call while setting up a socket (or a log file). what() is the whole message,
// e.g. "vcan0: socket(AF_CAN, SOCK_RAW, CAN_RAW): Address family not supported by protocol -
// this kernel has no CAN; see scripts/vcan-vm"; code() is the errno.
class SocketCanError : public std::system_error {
 public:
  SocketCanError(int err, std::string message);
  const char* what() const noexcept override { return message_.c_str(); }

 private:
  std::string message_;
};

enum class Timestamping : std::uint8_t {
  none,          // no receive timestamps (RxInfo::timestamp_ns stays 0)
  microseconds,  // SO_TIMESTAMP (struct timeval), what candump uses
  nanoseconds,   // SO_TIMESTAMPNS (struct timespec)
};

struct CanSocketOptions {
  bool fd = false;                // enable CAN FD frames when the interface MTU is CANFD_MTU
  bool require_fd = false;        // ... and throw when it is not (implies fd)
  bool tx_confirmation = false;   // CAN_RAW_RECV_OWN_MSGS: our own frames come back flagged
  bool loopback = true;           // CAN_RAW_LOOPBACK: other sockets on this host see our frames
  bool error_frames = true;       // CAN_RAW_ERR_FILTER = CAN_ERR_MASK (decoded, never returned)
  bool rx_overflow_count = true;  // SO_RXQ_OVFL
  Timestamping timestamps = Timestamping::nanoseconds;
  int receive_buffer_bytes = 0;  // SO_RCVBUF request (the kernel doubles it); 0: system default
  int send_buffer_bytes = 0;     // SO_SNDBUF request; 0: system default
  // Bus-off normally ends with a CAN_ERR_RESTARTED error frame. Without one (a driver that sends
  // none, the frame lost in a full receive queue, error frames off) send() tries again after this
  // long in bus-off (see BusOffExit). Must be > 0.
  std::chrono::nanoseconds bus_off_retry = std::chrono::milliseconds(100);
  // Acceptance filters installed before bind(). Empty: accept every data frame.
  std::vector<hal::CanFilter> filters;
};

// What recvmsg said about a received frame besides its bytes.
struct RxInfo {
  std::int64_t timestamp_ns = 0;  // kernel receive time (CLOCK_REALTIME), 0 without timestamps
  bool tx_confirmation = false;   // our own frame, echoed after it went out (MSG_CONFIRM)
  bool local_origin = false;      // sent from this host, by this or another socket (MSG_DONTROUTE)
};

// The decoded content of the error frames seen so far (linux/can/error.h).
struct ErrorDetails {
  CanErrorState state = CanErrorState::active;
  std::uint32_t last_error_class = 0;         // CAN_ERR_* class bits of the last error frame
  std::uint8_t controller_status = 0;         // data[1] of the last CAN_ERR_CRTL frame
  std::uint8_t protocol_error_type = 0;       // data[2] of the last CAN_ERR_PROT frame
  std::uint8_t protocol_error_location = 0;   // data[3] of the last CAN_ERR_PROT frame
  bool error_counters_valid = false;          // the last frame carried CAN_ERR_CNT
  std::uint8_t tx_error_counter = 0;          // data[6]
  std::uint8_t rx_error_counter = 0;          // data[7]
  std::uint32_t bus_off_events = 0;           // CAN_ERR_BUSOFF frames
  std::uint32_t restarts = 0;                 // CAN_ERR_RESTARTED frames
  std::uint32_t bus_off_recoveries = 0;       // bus-off left without a RESTARTED frame (BusOffExit)
  std::int64_t bus_off_since_ns = 0;          // steady clock when the last BUSOFF frame was decoded
  std::uint32_t controller_rx_overflows = 0;  // CAN_ERR_CRTL_RX_OVERFLOW (also in rx_overruns)
  std::uint32_t controller_tx_overflows = 0;  // CAN_ERR_CRTL_TX_OVERFLOW (also in tx_dropped)
  std::uint32_t bus_errors = 0;               // CAN_ERR_PROT / CAN_ERR_BUSERROR / CAN_ERR_ACK frames
  std::uint32_t lost_arbitration = 0;         // CAN_ERR_LOSTARB frames
  std::uint32_t tx_timeouts = 0;              // CAN_ERR_TX_TIMEOUT frames
};

// Applies one error frame (can_id with CAN_ERR_FLAG and the class bits, 8 data bytes) to the
// decoded state and the counters. Pure; unit-tested on the host.
void decode_error_frame(std::uint32_t can_id, std::span<const std::uint8_t, 8> data, ErrorDetails& details,
                        CanCounters& counters);

// Evidence that the controller is on the bus again although no RESTARTED frame said so: a data
// frame from another node arrived, one of ours was confirmed sent, or a send() after
// CanSocketOptions::bus_off_retry in bus-off was accepted by the driver. Should the controller
// still be bus-off, its next BUSOFF error frame latches the state again.
enum class BusOffExit : std::uint8_t { data_received, tx_confirmed, send_accepted };
// Leaves bus-off for error-active (counted in bus_off_recoveries); any other state is kept.
void leave_bus_off(ErrorDetails& details, BusOffExit why);
// True when send() should try the bus although the state is bus-off: `retry_ns` has passed since
// the BUSOFF frame (clock as bus_off_since_ns).
bool bus_off_retry_due(const ErrorDetails& details, std::int64_t now_ns, std::int64_t retry_ns);

// What the socket saw beyond CanCounters.
struct SocketStats {
  std::uint64_t tx_confirmed = 0;    // own frames echoed back (tx_confirmation on)
  std::uint64_t invalid_frames = 0;  // refused by send() as CanSendStatus::invalid_frame
  std::uint64_t kernel_drops = 0;    // last SO_RXQ_OVFL value (frames the kernel dropped for us)
  std::uint64_t ignored_frames = 0;  // received but not representable (remote frames, bad sizes)
  std::uint64_t send_errors = 0;     // send() failures other than a full queue / invalid frame
  std::uint64_t receive_errors = 0;  // recvmsg/ppoll failures other than "nothing there"
  int last_errno = 0;                // errno of the last failed call
};

// True when `frame` can go on a bus: id within 11/29 bits; classic: length <= 8 and no BRS;
// FD: length one of 0..8, 12, 16, 20, 24, 32, 48, 64.
bool valid_frame(const CanFrame& frame);

class CanSocket {
 public:
  // Opens a raw CAN socket on `interface` (e.g. "vcan0"). Throws SocketCanError.
  explicit CanSocket(std::string_view interface, const CanSocketOptions& options = {});
  ~CanSocket();
  CanSocket(CanSocket&& other) noexcept;
  CanSocket& operator=(CanSocket&& other) noexcept;
  CanSocket(const CanSocket&) = delete;
  CanSocket& operator=(const CanSocket&) = delete;

  // --- hal::CanController ---
  // Non-blocking. invalid_frame: not a valid frame for its type, or an FD frame on a socket without
  // CAN FD (never truncated); queue_full: ENOBUFS/EAGAIN (counted in tx_dropped); bus_off: the
  // controller reported bus-off, or the interface is down (ENETDOWN).
  CanSendStatus send(const CanFrame& frame);
  // Non-blocking: the next data frame sent by another socket, false when none is queued. Error
  // frames are decoded on the way; own-frame confirmations are counted and skipped.
  [[nodiscard]] bool receive(CanFrame& out);
  // Replaces the acceptance filters (CAN_RAW_FILTER). count 0: no data frame passes (SocketCAN's
  // meaning); accept_all() undoes it. False when the kernel refused (errno in stats()).
  [[nodiscard]] bool set_filters(const CanFilter* filters, std::size_t count);
  CanErrorState error_state() const { return errors_.state; }
  CanCounters counters() const { return counters_; }

  // --- beyond the concept ---
  // As receive(), and also returns own-frame confirmations (info.tx_confirmation set).
  [[nodiscard]] bool receive(CanFrame& out, RxInfo& info);
  // Waits up to `timeout` (ppoll) for a frame; false on timeout. nanoseconds::max(): no limit.
  [[nodiscard]] bool receive_wait(CanFrame& out, std::chrono::nanoseconds timeout);
  [[nodiscard]] bool receive_wait(CanFrame& out, RxInfo& info, std::chrono::nanoseconds timeout);
  [[nodiscard]] bool accept_all();

  int fd() const { return fd_; }  // readable (POLLIN/EPOLLIN) when receive() may have something
  const std::string& interface_name() const { return interface_; }
  int interface_index() const { return ifindex_; }
  bool fd_enabled() const { return fd_frames_; }  // CAN_RAW_FD_FRAMES is on
  int mtu() const { return mtu_; }                // the interface MTU at construction
  int receive_buffer_bytes() const;               // SO_RCVBUF as the kernel set it
  const ErrorDetails& error_details() const { return errors_; }
  const SocketStats& stats() const { return stats_; }

 private:
  enum class Rx { frame, confirmation, none };
  Rx read_one(CanFrame& out, RxInfo& info);
  [[nodiscard]] bool wait_readable(std::chrono::steady_clock::time_point deadline, bool forever);
  void fail(int err);

  int fd_ = -1;
  int ifindex_ = 0;
  int mtu_ = 0;
  bool fd_frames_ = false;
  Timestamping timestamps_ = Timestamping::none;
  std::string interface_;
  CanCounters counters_{};
  ErrorDetails errors_{};
  SocketStats stats_{};
  std::uint32_t controller_overruns_ = 0;
  std::int64_t bus_off_retry_ns_ = 100'000'000;
};

static_assert(hal::CanController<CanSocket>);

}  // namespace hddservo::hal::socketcan

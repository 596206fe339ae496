// A CAN controller that logs every frame it sends and receives to a candump-format log
// (canplayer, log2asc and python-can read it), timestamped with CLOCK_REALTIME as candump does.
#pragma once

#include <ctime>
#include <optional>
#include <string>

#include "hal/interfaces.hpp"
#include "hal/socketcan/candump_log.hpp"

namespace hddservo::hil {

template <hal::CanController Can>
class LoggedCan {
 public:
  LoggedCan(Can& can, std::string interface, hal::socketcan::CandumpLog* log)
      : can_(can), interface_(std::move(interface)), log_(log) {}

  hal::CanSendStatus send(const hal::CanFrame& f) {
    const auto st = can_.send(f);
    if (log_ && st == hal::CanSendStatus::ok) log(f);
    return st;
  }
  bool receive(hal::CanFrame& out) {
    if (!can_.receive(out)) return false;
    if (log_) log(out);
    return true;
  }
  bool set_filters(const hal::CanFilter* filters, std::size_t count) { return can_.set_filters(filters, count); }
  hal::CanErrorState error_state() const { return can_.error_state(); }
  hal::CanCounters counters() const { return can_.counters(); }
  // Frames the log refused (format_candump_line: an invalid frame, which the bus does not carry).
  std::uint64_t unlogged_frames() const { return unlogged_; }

 private:
  void log(const hal::CanFrame& f) {
    if (!log_->write(now_ns(), interface_, f)) ++unlogged_;
  }
  static std::int64_t now_ns() {
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
  }
  Can& can_;
  std::string interface_;
  hal::socketcan::CandumpLog* log_;
  std::uint64_t unlogged_ = 0;
};

}  // namespace hddservo::hil

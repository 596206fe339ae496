// The Linux board: the HAL backend that drive::ServoApp runs on in servo-fw, the HIL tests and the
// fuzzer (hil::FirmwareNode). Its LDV ADC and VCM DAC are CAN frames: the caller latches a SAMPLE
// frame's counts into the ADC and runs the sample interrupt; the DAC write sends COMMAND k. Every
// other frame the caller receives is delivered into the board's CAN controller (HilCan), where
// ServoApp::service() receives it as the MCU's background loop does from its FDCAN RX FIFO; all
// frames go out on the bus the board wraps. Templated on that bus: an in-memory one in the tests,
// SocketCAN in servo-fw.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "app/capture.hpp"
#include "app/param_storage.hpp"
#include "app/servo_loop.hpp"
#include "hal/interfaces.hpp"
#include "protocol/frames.hpp"

namespace hddservo::linux_board {

// A hal::CanController over `Bus` whose receive side is an inbox the caller fills (deliver()):
// the caller owns the bus's receive (servo-fw waits on the socket with timestamps) and hands over
// what is not a SAMPLE. A full inbox refuses the frame and counts it as an RX overrun, as a
// controller's full RX FIFO does.
template <hal::CanController Bus>
class HilCan {
 public:
  static constexpr std::size_t kInboxFrames = 16;

  explicit HilCan(Bus& bus) : bus_(bus) {}
  hal::CanSendStatus send(const hal::CanFrame& f) { return bus_.send(f); }
  bool receive(hal::CanFrame& out) {
    if (count_ == 0) return false;
    out = inbox_[head_];
    head_ = (head_ + 1) % kInboxFrames;
    --count_;
    return true;
  }
  bool set_filters(const hal::CanFilter* filters, std::size_t count) { return bus_.set_filters(filters, count); }
  hal::CanErrorState error_state() const { return bus_.error_state(); }
  hal::CanCounters counters() const {
    hal::CanCounters c = bus_.counters();
    c.rx_overruns += overruns_;
    return c;
  }

  // A received frame for service(); false (counted) if the inbox is full.
  bool deliver(const hal::CanFrame& f) {
    if (count_ == kInboxFrames) {
      ++overruns_;
      return false;
    }
    inbox_[(head_ + count_) % kInboxFrames] = f;
    ++count_;
    return true;
  }
  bool pending() const { return count_ != 0; }
  std::uint32_t inbox_overruns() const { return overruns_; }

 private:
  Bus& bus_;
  std::array<hal::CanFrame, kInboxFrames> inbox_{};
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  std::uint32_t overruns_ = 0;
};

template <hal::CanController Bus>
struct HilBoard {
  using Can = HilCan<Bus>;
  struct Adc {
    hal::AdcSample latched{};
    hal::AdcSample read() { return latched; }
  };
  // Writing the DAC sends COMMAND `index`: the code, the mode and latched faults of the sample
  // just computed (read from the loop, which write() follows), the extra status bits the node
  // sets (gap, safe zero) and the commit generation.
  struct Dac {
    Bus* bus = nullptr;
    const app::ServoLoop* loop = nullptr;
    std::uint8_t node = 1;
    std::uint32_t index = 0;
    std::uint8_t extra_status = 0;
    std::int16_t last_code = 0;
    std::uint64_t send_failures = 0;
    void write(std::int16_t code) {
      last_code = code;
      const auto& rec = loop->last();
      std::uint8_t status = protocol::status_mode(static_cast<std::uint8_t>(rec.mode));
      if (rec.faults & app::kFaultAdcOverRange) status |= protocol::kStatusAdcOverRange;
      status |= extra_status;
      const protocol::CommandFrame command{index, code, status, static_cast<std::uint8_t>(loop->generation())};
      hal::CanFrame f{};
      f.id = protocol::frame_id(protocol::kCommandBase, node);
      f.length = protocol::kCommandLength;
      protocol::encode(command, f.data.data());
      if (bus->send(f) != hal::CanSendStatus::ok) ++send_failures;
    }
    void write_zero() {
      extra_status = static_cast<std::uint8_t>(extra_status | protocol::kStatusSafeZero);
      write(0);
    }
    std::int16_t last() const { return last_code; }
  };
  // The plant paces the loop: one SAMPLE per 100 us period of simulated time.
  struct Timer {
    static constexpr std::uint32_t kPeriod_ns = 100000;
    void start() {}
    void stop() {}
  };

  // What ServoApp fits on this board (drive/servo_app.hpp): the write lock (servo-fw attaches
  // one unless --no-write-lock), telemetry with servo-fw's 64 KiB capture, up to 16 telemetry
  // frames per pass (the socket's queue is deep), storage behind the run-time interface
  // (servo-fw --flash), the process's clock, and the SAMPLE index for FAULT frames.
  static constexpr bool kWriteLockFitted = true;
  static constexpr std::uint32_t kCaptureWords = app::kCaptureWords;
  static constexpr int kTelemetryFramesPerPass = 16;
  using Storage = app::ParamStorage;
  std::uint64_t now_ms() const { return clock_ms; }
  std::uint32_t last_sample_index() const { return sample_index; }

  HilBoard(Bus& bus, std::uint8_t node_id) : can(bus) {
    dac.bus = &bus;
    dac.node = node_id;
  }
  Adc adc;
  Dac dac;
  Can can;
  Timer timer;
  std::uint64_t clock_ms = 0;      // set by the caller before each call into ServoApp
  std::uint32_t sample_index = 0;  // the last SAMPLE served
};

}  // namespace hddservo::linux_board

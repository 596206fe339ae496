// The one FDCAN test fixture of the MCU driver tests: the real driver (stm32::Fdcan) over register
// fakes in host memory, plus the converters and timer of a board stubbed. With `bus` set, the fake
// hardware transmits each queued frame at once (records the TX element the driver wrote onto *bus,
// moves the put index on) unless `tx_room` is 0, when TXFQS says full; unset (the default), a
// test sets TXFQS itself.
#pragma once

#include <cstdint>
#include <vector>

#include "hal/interfaces.hpp"
#include "hal/can_frame.hpp"
#include "stm32_common/fdcan.hpp"

namespace hddservo::test {

struct BusFdcan : stm32::Fdcan {
  BusFdcan(const stm32::Fdcan::Config& c, stm32::FdcanRegs* r, const std::uint32_t* m)
      : stm32::Fdcan(c), regs(r), ram(m) {}
  hal::CanSendStatus send(const hal::CanFrame& fr) {
    namespace f = stm32::fdcan;
    const hal::CanSendStatus st = stm32::Fdcan::send(fr);
    if (bus != nullptr && st == hal::CanSendStatus::ok) {
      const std::uint32_t put = (regs->TXFQS >> f::kTxfqsPutPos) & 3u;
      const std::uint32_t* e = &ram[f::kTxBufferWord + put * f::kElementWords];
      hal::CanFrame out = f::rx_header(e[0], e[1]);
      for (std::uint8_t i = 0; i < out.length; ++i)
        out.data[i] = static_cast<std::uint8_t>(e[2 + i / 4] >> (8 * (i % 4)));
      bus->push_back(out);
      regs->TXFQS = ((put + 1) % 3) << f::kTxfqsPutPos;
    }
    if (bus != nullptr) set_room();
    return st;
  }
  void set_room() {
    namespace f = stm32::fdcan;
    const std::uint32_t put = (regs->TXFQS >> f::kTxfqsPutPos) & 3u;
    regs->TXFQS = (put << f::kTxfqsPutPos) | (tx_room == 0 ? f::kTxfqsFull : 0u);
  }
  stm32::FdcanRegs* regs;
  const std::uint32_t* ram;
  std::vector<hal::CanFrame>* bus = nullptr;
  int tx_room = 1;  // 0: TXFQS shows the FIFO full, else it has room
};

// The ADC as a board sees it: the sample the test put there (zero by default).
struct FixedAdc {
  hal::AdcSample next{};
  hal::AdcSample read() { return next; }
};

// The DAC as a board sees it: the last code written.
struct RecordingDac {
  std::int16_t code = 0;
  void write(std::int16_t c) { code = c; }
  void write_zero() { code = 0; }
  std::int16_t last() const { return code; }
};

// A sample timer that never fires: the tests call the sample interrupt themselves.
struct IdleTimer {
  static constexpr std::uint32_t kPeriod_ns = 100000;
  void start() {}
  void stop() {}
};

}  // namespace hddservo::test

// Register fakes for the STM32 driver tests. Plain register structs (stm32_common/regs.hpp) in RAM
// cover most drivers; these types add what RAM cannot do: an access log shared by several
// peripherals (to check the order of writes) and a scripted SPI data register (each frame written
// to DR clocks one scripted word back in, as the full-duplex bus does).
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "stm32_common/regs.hpp"

namespace fakes {

struct Access {
  std::string reg;
  std::uint32_t value;
  bool operator==(const Access&) const = default;
};
using Log = std::vector<Access>;

class LoggedReg {
 public:
  LoggedReg() = default;
  LoggedReg(std::string name, Log* log) : name_(std::move(name)), log_(log) {}
  LoggedReg& operator=(std::uint32_t v) {
    value_ = v;
    if (log_ != nullptr) log_->push_back({name_, v});
    return *this;
  }
  operator std::uint32_t() const { return value_; }
  void preset(std::uint32_t v) { value_ = v; }  // not logged

 private:
  std::string name_;
  Log* log_ = nullptr;
  std::uint32_t value_ = 0;
};

struct FakeGpio {
  FakeGpio(const std::string& port, Log* log)
      : MODER(port + ".MODER", log),
        OTYPER(port + ".OTYPER", log),
        OSPEEDR(port + ".OSPEEDR", log),
        PUPDR(port + ".PUPDR", log),
        BSRR(port + ".BSRR", log),
        AFR{{port + ".AFRL", log}, {port + ".AFRH", log}} {}
  LoggedReg MODER, OTYPER, OSPEEDR, PUPDR, IDR, ODR, BSRR, LCKR;
  LoggedReg AFR[2];
  LoggedReg BRR;
};

struct SpiBus {
  std::deque<std::uint16_t> responses;  // what the slave shifts out, one word per frame
  std::deque<std::uint16_t> rx_fifo;    // received, not yet read
  std::vector<std::uint16_t> sent;
  bool dead = false;  // no SCLK: frames never complete
  bool busy = false;  // BSY stuck
  Log* log = nullptr;
};

class FakeDr {
 public:
  explicit FakeDr(SpiBus* bus) : bus_(bus) {}
  FakeDr& operator=(std::uint16_t v) {
    bus_->sent.push_back(v);
    if (bus_->log != nullptr) bus_->log->push_back({"SPI.DR", v});
    if (!bus_->dead) {
      std::uint16_t r = 0;
      if (!bus_->responses.empty()) {
        r = bus_->responses.front();
        bus_->responses.pop_front();
      }
      bus_->rx_fifo.push_back(r);
    }
    return *this;
  }
  operator std::uint16_t() {
    if (bus_->rx_fifo.empty()) return 0;
    const std::uint16_t r = bus_->rx_fifo.front();
    bus_->rx_fifo.pop_front();
    return r;
  }

 private:
  SpiBus* bus_;
};

class FakeSr {
 public:
  explicit FakeSr(SpiBus* bus) : bus_(bus) {}
  operator std::uint32_t() const {
    return hddservo::stm32::spi::kSrTxe | (bus_->rx_fifo.empty() ? 0u : hddservo::stm32::spi::kSrRxne) |
           (bus_->busy ? hddservo::stm32::spi::kSrBsy : 0u);
  }

 private:
  SpiBus* bus_;
};

struct FakeSpi {
  explicit FakeSpi(SpiBus* bus) : CR1("SPI.CR1", bus->log), CR2("SPI.CR2", bus->log), SR(bus), DR(bus) {}
  LoggedReg CR1, CR2;
  FakeSr SR;
  FakeDr DR;
};

struct FakeTimer {
  std::uint32_t CNT = 0;
};

// A timer SR whose update flag sets every `reads_per_update` reads (0: never), as a running
// counter would; writes are rc_w0 like the hardware's.
class FakeTimerSr {
 public:
  std::uint32_t reads_per_update = 0;
  mutable std::uint32_t updates = 0;  // UIF set so far
  operator std::uint32_t() const {
    if (reads_per_update != 0 && (value_ & 1u) == 0u && ++reads_ % reads_per_update == 0) {
      value_ |= 1u;
      ++updates;
    }
    return value_;
  }
  FakeTimerSr& operator=(std::uint32_t v) {
    value_ &= v;
    return *this;
  }

 private:
  mutable std::uint32_t value_ = 0;
  mutable std::uint32_t reads_ = 0;
};

struct FakeTimerRegs {
  std::uint32_t CR1 = 0, CR2 = 0, SMCR = 0, DIER = 0;
  FakeTimerSr SR;
  std::uint32_t EGR = 0, CCMR[2] = {0, 0}, CCER = 0, CNT = 0, PSC = 0, ARR = 0, RCR = 0, CCR[4] = {0, 0, 0, 0};
};

}  // namespace fakes

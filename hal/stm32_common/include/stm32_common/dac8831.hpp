// VCM current DAC: TI DAC8831, 16-bit voltage-output DAC with on-chip matched resistors for a
// bipolar +-VREF output (external op-amp), into the VCM transconductance amplifier. 3-wire SPI,
// 16-bit word latched on SCLK rising edges (SPI mode 0, <= 50 MHz), the output updated on the CS
// rising edge (LDAC tied low). Bipolar coding is offset binary: 0x0000 = -VREF, 0x8000 = 0 V (no
// current), 0xFFFF = +VREF (1 - 2^-15).
//
// write() clamps to the symmetric code range -32767..+32767 (the -32768 code has no positive twin;
// a symmetric range keeps the current limit the same in both directions). write_zero() sends the
// mid-scale code: the VCM current goes to zero and the amplifier stays enabled (the loop can
// resume). The fault path (safe_state.hpp) also disables the amplifier.
#pragma once

#include <cstdint>

#include "stm32_common/gpio.hpp"
#include "stm32_common/spi.hpp"

namespace hddservo::stm32 {

struct Dac8831Traits {
  static constexpr std::int16_t kCodeMin = -32767;
  static constexpr std::int16_t kCodeMax = 32767;
  static constexpr std::uint16_t kZeroWord = 0x8000;
  static constexpr std::uint32_t kMaxSclk_Hz = 50000000;
  static constexpr SpiMode kSpiMode = SpiMode::mode0;

  static constexpr std::int16_t clamp(std::int16_t code) {
    return code < kCodeMin ? kCodeMin : (code > kCodeMax ? kCodeMax : code);
  }
  static constexpr std::uint16_t to_word(std::int16_t code) {
    return static_cast<std::uint16_t>(static_cast<std::uint16_t>(code) ^ 0x8000u);
  }
};
static_assert(Dac8831Traits::to_word(0) == Dac8831Traits::kZeroWord);

// One DAC word: CS low, 16 bits, wait until they are out, CS high (the DAC updates).
template <class Spi, class Gpio>
inline bool dac8831_send(Spi* spi, Gpio* cs_port, std::uint32_t cs_pin, std::uint16_t word) {
  gpio_reset(cs_port, cs_pin);
  std::uint16_t discard = 0;
  const bool sent = spi_transfer16(spi, word, discard) && spi_wait_idle(spi);
  gpio_set(cs_port, cs_pin);
  return sent;
}

template <class Spi, class Gpio>
class Dac8831 {
 public:
  struct Config {
    Spi* spi;
    Gpio* cs_port;
    std::uint32_t cs_pin;
    Gpio* amp_port;  // VCM amplifier enable (active high, external pull-down)
    std::uint32_t amp_pin;
  };

  explicit Dac8831(const Config& c) : c_(c) {}

  // Amplifier disabled, CS idle high, SPI configured, zero code written.
  void init(std::uint32_t spi_cr1) {
    gpio_reset(c_.amp_port, c_.amp_pin);
    gpio_set(c_.cs_port, c_.cs_pin);
    spi_configure(c_.spi, spi_cr1, kSpiCr2Frame16);
    write_zero();
  }

  void write(std::int16_t code) {
    const std::int16_t c = Dac8831Traits::clamp(code);
    if (!dac8831_send(c_.spi, c_.cs_port, c_.cs_pin, Dac8831Traits::to_word(c))) ++faults_;
    last_ = c;
  }
  void write_zero() { write(0); }
  std::int16_t last() const { return last_; }

  void enable_amplifier(bool on) {
    if (on) {
      gpio_set(c_.amp_port, c_.amp_pin);
    } else {
      gpio_reset(c_.amp_port, c_.amp_pin);
    }
  }
  std::uint32_t faults() const { return faults_; }

 private:
  Config c_;
  std::int16_t last_ = 0;
  std::uint32_t faults_ = 0;
};

}  // namespace hddservo::stm32

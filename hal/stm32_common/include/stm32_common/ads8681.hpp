// LDV position ADC: TI ADS8681, 16-bit 1 MSPS SAR with an integrated +-10.24 V input range (the LDV
// output is +-10 V), single CONVST/CS pin, SPI.
//
//   CONVST/CS rising edge  -> the input is sampled and the conversion starts (t_conv <= 665 ns)
//   CONVST/CS low          -> data transfer frame: SDO shifts the result out, MSB first
//
// Both edges are produced by hardware: the sample timer's output-compare channel drives the pin
// (sample_timer.hpp), high from the update event (the sample instant) to CNT = CCR = t_conv + a
// margin, low after. The sample interrupt (same update event) then calls read(): it waits until
// the timer counter shows the pin has fallen, and clocks one 16-bit frame (SDI held low: NOP; a
// frame shorter than 32 SCLKs is no command). The pin stays low until the
// next update event. SPI mode 0 (the part's default SPI-00 protocol): the ADC launches SDO on the
// SCLK falling edge and the STM32 master captures MISO on the next rising edge, half a period
// later, so SCLK is chosen by max_sclk_hz() (docs/hal.md: the arithmetic), not by the part's
// 66.67 MHz limit alone.
//
// Range: init() selects +-2.5 x VREF = +-10.24 V (internal 4.096 V reference; RANGE_SEL_REG 0x14
// <- 0x0001 with one WRITE_HWORD command frame) - the power-up default is +-12.288 V - and reads
// the register back (READ_HWORD; the contents come out in the next frame): anything else is
// BringUp::adc_range, the board never servos on a wrong scale. The board waits the part's
// power-up time (kPowerUp_us, counted in sample-timer periods) before init().
// Output code: straight binary, 0x0000 = -10.24 V, 0x8000 = 0 V, 0xFFFF = +10.24 V - 1 LSB
// (312.5 uV). The servo core's counts are those of a 16-bit converter over +-10 V (docs/scaling.md:
// 1 count = 305 uV = 2.44 nm): decode() rescales by 10.24 / 10 = 128 / 125 (rounded to nearest),
// so +-10 V maps to +-32768 exactly and the LDV's +-10 V limit is the servo's rail. Over-range:
// the rescaled count sits at a rail (|V| >= 10 V: the LDV left its range; the part's own rails
// are beyond that), or the frame did not complete (a dead SPI must not look like a position).
#pragma once

#include <cstdint>

#include "hal/interfaces.hpp"
#include "stm32_common/bringup.hpp"
#include "stm32_common/gpio.hpp"
#include "stm32_common/spi.hpp"

namespace hddservo::stm32 {

struct Ads8681Traits {
  static constexpr std::uint32_t kConversionTime_ns = 665;  // t_conv max
  // Both CONVST edges come from the same timer output: only their pad delays may differ.
  static constexpr std::uint32_t kConvstEdgeMargin_ns = 10;
  static constexpr std::uint32_t kMaxSclk_Hz = 50000000;  // kept below the part's 66.67 MHz
  // SBAS633E 6.8: tD_CKDO, SCLK launch edge to (next) data valid on SDO, max.
  static constexpr std::uint32_t kSdoValidDelay_ns = 12;
  // SCLK out + SDO back over the board's wiring (<= 20 cm of jumper each way at ~5 ns/m).
  static constexpr std::uint32_t kBoardDelay_ns = 2;
  // Half an SCLK period must cover tD_CKDO + the wiring + the master's MISO setup time tsu(MI).
  static constexpr std::uint32_t required_half_period_ns(std::uint32_t miso_setup_ns) {
    return kSdoValidDelay_ns + kBoardDelay_ns + miso_setup_ns;
  }
  static constexpr std::uint32_t max_sclk_hz(std::uint32_t miso_setup_ns) {
    const std::uint32_t timing_hz = 500000000u / required_half_period_ns(miso_setup_ns);
    return timing_hz < kMaxSclk_Hz ? timing_hz : kMaxSclk_Hz;
  }
  static constexpr SpiMode kSpiMode = SpiMode::mode0;
  static constexpr std::uint16_t kRailLow = 0x0000;
  static constexpr std::uint16_t kRailHigh = 0xFFFF;

  // Power-up to the first command (SBAS633E 6.7: the power-on reset delay, 20 ms).
  static constexpr std::uint32_t kPowerUp_us = 20000;

  // Command frames: 7-bit opcode, 9-bit address, 16-bit data (SBAS633E 7.5, input commands).
  // WRITE_HWORD (1101_000) RANGE_SEL_REG (0x14) <- 0x0001: RANGE_SEL = 0001 (+-2.5 x VREF),
  // INTREF_DIS = 0 (internal reference).
  static constexpr std::uint16_t kWriteRangeSelHigh = 0xD014;
  static constexpr std::uint16_t kWriteRangeSelLow = 0x0001;
  // READ_HWORD (1100_100) RANGE_SEL_REG: the register's 16 bits lead the next frame's SDO.
  static constexpr std::uint16_t kReadRangeSelHigh = 0xC814;
  // RANGE_SEL[3:0] and INTREF_DIS (bit 6): the defined bits of RANGE_SEL_REG's low half-word.
  static constexpr std::uint16_t kRangeSelMask = 0x004F;

  static constexpr hal::AdcSample decode(std::uint16_t code) {
    const std::int32_t raw = static_cast<std::int32_t>(code) - 32768;    // +-10.24 V full scale
    const std::int32_t mag = ((raw < 0 ? -raw : raw) * 128 + 62) / 125;  // round half away from 0
    std::int32_t counts = raw < 0 ? -mag : mag;                          // +-10 V full scale
    const bool rail = counts >= 32767 || counts <= -32768;
    if (counts > 32767) counts = 32767;
    if (counts < -32768) counts = -32768;
    return {counts, rail};
  }
};
static_assert(Ads8681Traits::decode(0x8000).counts == 0);
static_assert(Ads8681Traits::decode(0x8000 + 32000).counts == 32767 &&
              Ads8681Traits::decode(0x8000 + 32000).over_range);
static_assert(Ads8681Traits::decode(0x8000 - 32000).counts == -32768 &&
              Ads8681Traits::decode(0x8000 - 32000).over_range);

template <class Spi, class Gpio, class Timer>
class Ads8681 {
 public:
  struct Config {
    Spi* spi;
    Gpio* convst_port;
    std::uint32_t convst_pin;
    Timer* timer;                    // the sample timer's registers (CNT counts since the update)
    std::uint32_t conversion_ticks;  // counter ticks after the update at which CONVST/CS falls
  };
  static constexpr std::uint32_t kConversionPolls = 1024;  // bound on the wait for t_conv

  explicit Ads8681(const Config& c) : c_(c) {}

  // SPI configured, input range set to +-10.24 V and read back, CONVST/CS left low (idle between
  // conversions). CONVST/CS is a GPIO output here; the board hands the pin to the timer
  // afterwards. Before the sample timer runs, after the part's power-up time.
  [[nodiscard]] BringUp init(std::uint32_t spi_cr1) {
    gpio_reset(c_.convst_port, c_.convst_pin);
    spi_configure(c_.spi, spi_cr1, kSpiCr2Frame16);
    // Each command frame follows a conversion and executes on the CS rising edge after it (which
    // also starts a conversion, discarded).
    convert();
    spi_drain(c_.spi);
    if (!command(Ads8681Traits::kWriteRangeSelHigh, Ads8681Traits::kWriteRangeSelLow)) return fail(BringUp::adc_spi);
    convert();
    if (!command(Ads8681Traits::kReadRangeSelHigh, 0u)) return fail(BringUp::adc_spi);
    convert();
    std::uint16_t range = 0;
    const bool read = spi_transfer16(c_.spi, std::uint16_t{0}, range) && spi_wait_idle(c_.spi);
    convert();
    if (!read) return fail(BringUp::adc_spi);
    range_readback_ = range;
    if ((range & Ads8681Traits::kRangeSelMask) != Ads8681Traits::kWriteRangeSelLow) return fail(BringUp::adc_range);
    return BringUp::ok;
  }

  // RANGE_SEL_REG as read back by init() (0x0001 when the part took the range).
  std::uint16_t range_readback() const { return range_readback_; }

  // In the sample interrupt. CONVST/CS is a timer output by now: the timer lowered it at
  // conversion_ticks (the start of the data frame), this only reads.
  hal::AdcSample read() {
    const bool converted = wait_conversion();
    spi_drain(c_.spi);
    std::uint16_t code = 0;
    if (!converted || !spi_transfer16(c_.spi, std::uint16_t{0}, code)) {
      ++faults_;
      return {0, true};
    }
    return Ads8681Traits::decode(code);
  }

  // Frames that timed out (or whose conversion time never elapsed), since init.
  std::uint32_t faults() const { return faults_; }

 private:
  [[nodiscard]] bool wait_conversion() const {
    for (std::uint32_t i = 0; i < kConversionPolls; ++i) {
      if (static_cast<std::uint32_t>(c_.timer->CNT) >= c_.conversion_ticks) return true;
    }
    return false;
  }

  // CONVST/CS high (the previous frame's command executes, a conversion starts), > t_conv, low.
  void convert() const {
    gpio_set(c_.convst_port, c_.convst_pin);
    settle();
    gpio_reset(c_.convst_port, c_.convst_pin);
  }
  // One 32-SCLK command frame.
  [[nodiscard]] bool command(std::uint16_t high, std::uint16_t low) const {
    std::uint16_t discard = 0;
    return spi_transfer16(c_.spi, high, discard) && spi_transfer16(c_.spi, low, discard) && spi_wait_idle(c_.spi);
  }
  BringUp fail(BringUp why) {
    ++faults_;
    return why;
  }

  // > t_conv at any clock used here: SR reads are bus accesses (>= 2 cycles each at <= 170 MHz).
  void settle() const {
    for (std::uint32_t i = 0; i < kSettleReads; ++i) (void)static_cast<std::uint32_t>(c_.spi->SR);
  }
  static constexpr std::uint32_t kSettleReads = 256;

  Config c_;
  std::uint32_t faults_ = 0;
  std::uint16_t range_readback_ = 0;
};

}  // namespace hddservo::stm32

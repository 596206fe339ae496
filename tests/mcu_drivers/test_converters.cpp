// ADS8681 position ADC and DAC8831 VCM DAC drivers over a scripted SPI fake.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>

#include "fakes.hpp"
#include "stm32_common/ads8681.hpp"
#include "stm32_common/dac8831.hpp"
#include "stm32_common/spi.hpp"
#include "stm32g0/board.hpp"
#include "stm32g4/board.hpp"

namespace s = hddservo::stm32;
using fakes::Access;

TEST(Spi, BaudFieldAndControlWords) {
  EXPECT_EQ(s::spi_baud_field(170000000u, 50000000u), 1u);  // 42.5 MHz
  EXPECT_EQ(s::spi_sclk_hz(170000000u, 1u), 42500000u);
  EXPECT_EQ(s::spi_baud_field(64000000u, 50000000u), 0u);  // 32 MHz
  EXPECT_EQ(s::spi_baud_field(170000000u, 100000u), 8u) << "no divider slow enough";
  // Master, software NSS, BR 1, mode 0 (CPOL 0, CPHA 0); 16-bit frames.
  EXPECT_EQ(s::spi_cr1(1u, s::SpiMode::mode0), 0x30Cu);
  EXPECT_EQ(s::kSpiCr2Frame16, 0xF00u);
  EXPECT_EQ(hddservo::stm32g4::Board::Checks::kAdcCr1, 0x314u) << "ADC: BR 2, f_PCLK / 8";
  EXPECT_EQ(hddservo::stm32g4::Board::Checks::kDacCr1, 0x30Cu) << "DAC (write only): BR 1, 42.5 MHz";
}

// Regression: 42.5 MHz in mode 0 gives the ADS8681 11.76 ns from its SDO launch (SCLK falling) to
// the master's capture (SCLK rising), less than its 12 ns tD_CKDO alone.
TEST(Spi, AdcSclkLeavesTheSdoDelayAndTheMisoSetup) {
  using T = s::Ads8681Traits;
  EXPECT_EQ(T::kSdoValidDelay_ns, 12u);
  EXPECT_EQ(T::required_half_period_ns(5u), 19u) << "12 ns tD_CKDO + 2 ns wiring + 5 ns tsu(MI)";
  EXPECT_EQ(T::max_sclk_hz(5u), 26315789u);
  using G4 = hddservo::stm32g4::Board::Checks;
  using G0 = hddservo::stm32g0::Board::Checks;
  EXPECT_EQ(G4::kAdcSclk_Hz, 21250000u) << "170 MHz / 8";
  EXPECT_EQ(G4::kAdcHalfPeriod_ps, 23529u) << "4.5 ns margin over 19 ns";
  EXPECT_EQ(G0::kAdcSclk_Hz, 16000000u) << "64 MHz / 4 (32 MHz: 15.6 ns < 19 ns)";
  EXPECT_EQ(G0::kAdcHalfPeriod_ps, 31250u);
  EXPECT_EQ(G0::kAdcCr1, 0x30Cu) << "BR 1";
  EXPECT_EQ(G0::kDacCr1, 0x304u) << "DAC: BR 0, 32 MHz";
  for (const std::uint32_t pclk : {170000000u, 64000000u}) {
    const std::uint32_t br = s::spi_baud_field(pclk, T::max_sclk_hz(5u));
    const std::uint64_t half_ps = 500000000000ull / s::spi_sclk_hz(pclk, br);
    EXPECT_GE(half_ps, 19000u) << pclk;
    EXPECT_LT(500000000000ull / s::spi_sclk_hz(pclk, br - 1u), 19000u) << "the next faster divider would not hold";
  }
}

namespace {
struct AdcFixture : ::testing::Test {
  fakes::Log log;
  fakes::SpiBus bus{{}, {}, {}, false, false, &log};
  fakes::FakeSpi spi{&bus};
  fakes::FakeGpio porta{"PA", &log};
  fakes::FakeTimer timer{};
  using Adc = s::Ads8681<fakes::FakeSpi, fakes::FakeGpio, fakes::FakeTimer>;
  Adc adc{{&spi, &porta, 4, &timer, 115}};
};
}  // namespace

TEST(Ads8681, DecodeStraightBinaryRescaledToTenVoltFullScale) {
  using T = s::Ads8681Traits;
  EXPECT_EQ(T::decode(0x8000).counts, 0);
  EXPECT_FALSE(T::decode(0x8000).over_range);
  // 1000 LSB of 312.5 uV = 312.5 mV = 1024 counts of the +-10 V scale.
  EXPECT_EQ(T::decode(0x8000 + 1000).counts, 1024);
  EXPECT_EQ(T::decode(0x8000 - 1000).counts, -1024);
  EXPECT_EQ(T::decode(0x8001).counts, 1);
  EXPECT_EQ(T::decode(0x8002).counts, 2);
  EXPECT_EQ(T::decode(0x8000 - 3).counts, -3);
  EXPECT_EQ(T::decode(0x8000 + 31000).counts, 31744);
  EXPECT_FALSE(T::decode(0x8000 + 31000).over_range);
  EXPECT_EQ(T::decode(0x8000 - 31000).counts, -31744);
  EXPECT_FALSE(T::decode(0x8000 - 31000).over_range);
  // The LDV's +-10 V limit (32000 LSB) is the rail; the part's own rails are beyond it.
  EXPECT_EQ(T::decode(0x8000 + 32000).counts, 32767);
  EXPECT_TRUE(T::decode(0x8000 + 32000).over_range);
  EXPECT_EQ(T::decode(0x8000 - 32000).counts, -32768);
  EXPECT_TRUE(T::decode(0x8000 - 32000).over_range);
  EXPECT_EQ(T::decode(0x0000).counts, -32768);
  EXPECT_TRUE(T::decode(0x0000).over_range);
  EXPECT_EQ(T::decode(0xFFFF).counts, 32767);
  EXPECT_TRUE(T::decode(0xFFFF).over_range);
  // Every code in between is in range and monotonic.
  std::int32_t previous = -32768;
  for (std::uint32_t code = 0x8000 - 31990; code <= 0x8000 + 31990; ++code) {
    const auto a = T::decode(static_cast<std::uint16_t>(code));
    ASSERT_FALSE(a.over_range) << code;
    ASSERT_GT(a.counts, previous) << code;
    previous = a.counts;
  }
}

TEST_F(AdcFixture, InitSelectsTheTenVoltRangeAndReadsItBack) {
  // What SDO carries in each 16-bit half: two conversions (discarded), then RANGE_SEL_REG.
  bus.responses = {0x1111, 0x2222, 0x3333, 0x4444, 0x0001};
  EXPECT_EQ(adc.init(0x30Cu), s::BringUp::ok);
  EXPECT_EQ(bus.sent, (std::vector<std::uint16_t>{0xD014u, 0x0001u, 0xC814u, 0x0000u, 0x0000u}))
      << "WRITE_HWORD RANGE_SEL_REG <- 0x0001, READ_HWORD RANGE_SEL_REG, then one NOP frame for the data";
  EXPECT_EQ(adc.range_readback(), 0x0001u);
  std::vector<Access> pins;
  for (const Access& a : log)
    if (a.reg == "PA.BSRR") pins.push_back(a);
  const Access low{"PA.BSRR", 1u << (4 + 16)}, high{"PA.BSRR", 1u << 4};
  EXPECT_EQ(pins, (std::vector<Access>{low, high, low, high, low, high, low, high, low}))
      << "each frame between a low and a high edge (the command executes on the rising one), idle low";
  EXPECT_EQ(adc.faults(), 0u);
}

// Regression (issue 15): the range command was never read back; a part that did not take it (not
// powered up yet, SDI open) would servo on the +-12.288 V default scale, 20% off.
TEST_F(AdcFixture, RangeNotTakenIsAClearFault) {
  bus.responses = {0, 0, 0, 0, 0x0000};  // RANGE_SEL = 0000: the power-up default +-3 x VREF
  EXPECT_EQ(adc.init(0x30Cu), s::BringUp::adc_range);
  EXPECT_EQ(adc.range_readback(), 0x0000u);
  EXPECT_EQ(adc.faults(), 1u);
  bus.responses = {0, 0, 0, 0, 0x0041};  // range right but INTREF_DIS set: no internal reference
  EXPECT_EQ(adc.init(0x30Cu), s::BringUp::adc_range);
  bus.responses = {0, 0, 0, 0, 0xFF01};  // the reserved high byte is not compared
  EXPECT_EQ(adc.init(0x30Cu), s::BringUp::ok);
}

TEST_F(AdcFixture, DeadSpiAtInitIsAFault) {
  bus.dead = true;
  EXPECT_EQ(adc.init(0x30Cu), s::BringUp::adc_spi);
  const auto last_pin = std::find_if(log.rbegin(), log.rend(), [](const Access& a) { return a.reg == "PA.BSRR"; });
  ASSERT_NE(last_pin, log.rend());
  EXPECT_EQ(last_pin->value, 1u << (4 + 16)) << "CONVST/CS left low";
  EXPECT_EQ(adc.faults(), 1u);
}

TEST(Ads8681Board, PowerUpWaitIsCountedInSamplePeriods) {
  EXPECT_EQ(s::Ads8681Traits::kPowerUp_us, 20000u);
  EXPECT_EQ(hddservo::stm32g4::Board::Checks::kAdcPowerUpPeriods, 200u) << "20 ms / 100 us";
  EXPECT_EQ(hddservo::stm32g0::Board::Checks::kAdcPowerUpPeriods, 200u);
}

// CONVST/CS is the timer's output: read() never touches the pin, it clocks the frame once CNT
// shows the timer has lowered it.
TEST_F(AdcFixture, ReadClocksOneNopFrameAfterTheTimerLoweredConvst) {
  bus.responses = {0, 0, 0, 0, 0x0001};
  ASSERT_EQ(adc.init(0x30Cu), s::BringUp::ok);
  EXPECT_EQ(static_cast<std::uint32_t>(spi.CR1), 0x30Cu | s::spi::kCr1Spe);
  EXPECT_EQ(static_cast<std::uint32_t>(spi.CR2), 0xF00u);
  log.clear();
  timer.CNT = 115;                // the timer lowered CONVST/CS: the conversion time since the update has elapsed
  bus.rx_fifo.push_back(0x1234);  // a stale word must not be taken for the sample
  bus.responses.push_back(0x8000 + 0x1000);
  const hddservo::hal::AdcSample a = adc.read();
  EXPECT_EQ(a.counts, 0x1000 * 128 / 125);
  EXPECT_FALSE(a.over_range);
  ASSERT_EQ(log.size(), 1u) << "no GPIO write on the sample path";
  EXPECT_EQ(log[0], (Access{"SPI.DR", 0u})) << "SDI low: NOP";
  EXPECT_EQ(adc.faults(), 0u);
}

TEST_F(AdcFixture, RailCodesAreOverRange) {
  timer.CNT = 500;
  bus.responses = {0xFFFF, 0x0000, 0x8000 - 125};
  hddservo::hal::AdcSample a = adc.read();
  EXPECT_TRUE(a.over_range);
  EXPECT_EQ(a.counts, 32767);
  a = adc.read();
  EXPECT_TRUE(a.over_range);
  EXPECT_EQ(a.counts, -32768);
  a = adc.read();
  EXPECT_FALSE(a.over_range);
  EXPECT_EQ(a.counts, -128);
}

TEST_F(AdcFixture, DeadSpiOrStalledTimerIsOverRangeNotAPosition) {
  timer.CNT = 500;
  bus.dead = true;
  hddservo::hal::AdcSample a = adc.read();
  EXPECT_TRUE(a.over_range);
  EXPECT_EQ(adc.faults(), 1u);
  bus.dead = false;
  timer.CNT = 10;  // the counter never reaches the end of the conversion
  bus.responses.push_back(0x8000);
  a = adc.read();
  EXPECT_TRUE(a.over_range);
  EXPECT_EQ(adc.faults(), 2u);
}

namespace {
struct DacFixture : ::testing::Test {
  fakes::Log log;
  fakes::SpiBus bus{{}, {}, {}, false, false, &log};
  fakes::FakeSpi spi{&bus};
  fakes::FakeGpio portb{"PB", &log};
  using Dac = s::Dac8831<fakes::FakeSpi, fakes::FakeGpio>;
  Dac dac{{&spi, &portb, 12, &portb, 1}};
};
}  // namespace

TEST(Dac8831, ClampAndOffsetBinary) {
  using T = s::Dac8831Traits;
  EXPECT_EQ(T::clamp(-32768), -32767);
  EXPECT_EQ(T::clamp(32767), 32767);
  EXPECT_EQ(T::clamp(-5), -5);
  EXPECT_EQ(T::to_word(0), 0x8000u);
  EXPECT_EQ(T::to_word(-32767), 0x0001u);
  EXPECT_EQ(T::to_word(32767), 0xFFFFu);
  EXPECT_EQ(T::to_word(-1), 0x7FFFu);
}

TEST_F(DacFixture, InitLeavesAmplifierOffAndZeroCode) {
  dac.init(0x30Cu);
  EXPECT_EQ(log.front(), (Access{"PB.BSRR", 1u << (1 + 16)})) << "amplifier disabled first";
  ASSERT_FALSE(bus.sent.empty());
  EXPECT_EQ(bus.sent.back(), 0x8000u);
  EXPECT_EQ(dac.last(), 0);
  log.clear();
  dac.enable_amplifier(true);
  EXPECT_EQ(log.back(), (Access{"PB.BSRR", 1u << 1}));
}

TEST_F(DacFixture, WriteClampsFramesWithChipSelectAndRecordsLast) {
  dac.write(-32768);
  EXPECT_EQ(dac.last(), -32767);
  ASSERT_EQ(log.size(), 3u);
  EXPECT_EQ(log[0], (Access{"PB.BSRR", 1u << (12 + 16)})) << "CS low";
  EXPECT_EQ(log[1], (Access{"SPI.DR", 0x0001u}));
  EXPECT_EQ(log[2], (Access{"PB.BSRR", 1u << 12})) << "CS high: the DAC output updates";
  dac.write(32767);
  EXPECT_EQ(bus.sent.back(), 0xFFFFu);
  EXPECT_EQ(dac.last(), 32767);
  dac.write(1234);
  EXPECT_EQ(bus.sent.back(), 0x8000u + 1234u);
  dac.write_zero();
  EXPECT_EQ(bus.sent.back(), 0x8000u);
  EXPECT_EQ(dac.last(), 0);
  EXPECT_EQ(dac.faults(), 0u);
}

TEST_F(DacFixture, DeadSpiIsCountedAndChipSelectStillReleased) {
  bus.dead = true;
  dac.write(100);
  EXPECT_EQ(dac.faults(), 1u);
  EXPECT_EQ(log.back(), (Access{"PB.BSRR", 1u << 12}));
}

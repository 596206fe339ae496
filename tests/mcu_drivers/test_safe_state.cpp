// board_safe_state's register sequence: amplifier off first, then the zero code, from constants.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>

#include "fakes.hpp"
#include "stm32_common/safe_state.hpp"
#include "stm32g0/board.hpp"
#include "stm32g4/board.hpp"

namespace s = hddservo::stm32;
using fakes::Access;

namespace {
struct SafeStateFixture : ::testing::Test {
  fakes::Log log;
  fakes::SpiBus bus{{}, {}, {}, false, false, &log};
  fakes::FakeSpi spi{&bus};
  fakes::FakeGpio portb{"PB", &log};
  const s::SafeStateConfig config = hddservo::stm32g4::Board::Checks::kSafeState;

  std::size_t index_of(const Access& a) const {
    return static_cast<std::size_t>(std::find(log.begin(), log.end(), a) - log.begin());
  }
};
}  // namespace

TEST_F(SafeStateFixture, BoardConstants) {
  EXPECT_EQ(config.amp_pin, 1u);
  EXPECT_EQ(config.cs_pin, 12u);
  EXPECT_EQ(config.spi_cr1, 0x30Cu);
  EXPECT_EQ(config.spi_cr2, 0xF00u);
  EXPECT_EQ(hddservo::stm32g0::Board::Checks::kSafeState.spi_cr1, 0x304u) << "G0: 32 MHz SCLK, BR 0";
}

TEST_F(SafeStateFixture, AmplifierOffFirstThenZeroCodeWithFreshSpiConfiguration) {
  portb.MODER.preset(0xFFFFFFFFu);  // pin 1 clobbered to analog mode
  bus.rx_fifo = {0xAAAA, 0xBBBB};   // stale frames of the interrupted code
  s::vcm_safe_state(&portb, &portb, &spi, config);

  ASSERT_GE(log.size(), 7u);
  EXPECT_EQ(log[0], (Access{"PB.BSRR", 1u << (1 + 16)})) << "the first store disables the amplifier";
  EXPECT_EQ(log[1].reg, "PB.MODER");
  EXPECT_EQ((log[1].value >> 2) & 3u, 1u) << "the enable pin forced to output";
  const std::size_t cs_high_0 = index_of({"PB.BSRR", 1u << 12});
  const std::size_t cr1 = index_of({"SPI.CR1", 0x30Cu});
  const std::size_t cr2 = index_of({"SPI.CR2", 0xF00u});
  const std::size_t spe = index_of({"SPI.CR1", 0x30Cu | s::spi::kCr1Spe});
  const std::size_t cs_low = index_of({"PB.BSRR", 1u << (12 + 16)});
  const std::size_t zero = index_of({"SPI.DR", 0x8000u});
  EXPECT_LT(cs_high_0, cr1) << "an interrupted frame is ended before the SPI is reconfigured";
  EXPECT_LT(cr1, cr2);
  EXPECT_LT(cr2, spe);
  EXPECT_LT(spe, cs_low);
  EXPECT_LT(cs_low, zero);
  EXPECT_EQ(log.back(), (Access{"PB.BSRR", 1u << 12})) << "CS high last: the DAC takes the zero code";
  EXPECT_EQ(bus.sent, (std::vector<std::uint16_t>{0x8000u})) << "exactly one DAC word";
}

TEST_F(SafeStateFixture, BoundedEvenWithStuckSpi) {
  bus.busy = true;
  bus.dead = true;
  s::vcm_safe_state(&portb, &portb, &spi, config);
  EXPECT_EQ(log.front(), (Access{"PB.BSRR", 1u << (1 + 16)}));
  EXPECT_EQ(log.back(), (Access{"PB.BSRR", 1u << 12}));
}

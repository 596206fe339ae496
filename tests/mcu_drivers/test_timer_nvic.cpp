// The sample timer (PSC/ARR for 10 kHz, CONVST/CS as its PWM output, the power-up wait) and NVIC
// priority encoding.
#include <gtest/gtest.h>

#include <cstdint>

#include "control/signals.hpp"
#include "drive/servo_app.hpp"
#include "fakes.hpp"
#include "stm32_common/sample_timer.hpp"
#include "stm32_common/nvic.hpp"
#include "stm32g0/board.hpp"
#include "stm32g4/board.hpp"

namespace s = hddservo::stm32;

// The boards model hal::Board and ServoApp accepts them (its static_assert checks the period).
static_assert(hddservo::hal::Board<hddservo::stm32g4::Board>);
static_assert(hddservo::hal::Board<hddservo::stm32g0::Board>);
static_assert(sizeof(hddservo::drive::ServoApp<hddservo::stm32g4::Board>) > 0);
static_assert(sizeof(hddservo::drive::ServoApp<hddservo::stm32g0::Board>) > 0);

TEST(SampleTimer, G474Tim3At170MHzIs10kHzExactly) {
  using T = hddservo::stm32g4::Board::Timer;
  EXPECT_EQ(hddservo::stm32g4::G474::kTimerClock_Hz, 170000000u);
  EXPECT_EQ(T::kPsc, 0u);
  EXPECT_EQ(T::kArr, 16999u);
  EXPECT_EQ(T::kPeriod_ns, 100000u);
  EXPECT_EQ(T::kPeriod_ns, 1000000000u / static_cast<std::uint32_t>(hddservo::control::kSampleRate_Hz));
  // ADS8681 t_conv 665 ns + 10 ns edge margin at 170 MHz: 114.75 -> 115 ticks (676 ns).
  EXPECT_EQ(hddservo::stm32g4::Board::Checks::kConversionTicks, 115u);
}

TEST(SampleTimer, G0B1Tim14At64MHzIs10kHzExactly) {
  using T = hddservo::stm32g0::Board::Timer;
  EXPECT_EQ(T::kPsc, 0u);
  EXPECT_EQ(T::kArr, 6399u);
  EXPECT_EQ(T::kPeriod_ns, 100000u);
  EXPECT_EQ(hddservo::stm32g0::Board::Checks::kConversionTicks, 44u);  // 675 ns * 64 MHz = 43.2
}

TEST(SampleTimer, DividerNeedsPrescalerOnlyWhenArrOverflows) {
  const s::TimerDivider d = s::timer_divider(170000000u, 1000u);  // 170000 ticks > 65536
  EXPECT_TRUE(d.exact);
  EXPECT_EQ(std::uint64_t{d.psc + 1} * (d.arr + 1), 170000u);
  EXPECT_LE(d.arr, 65535u);
  EXPECT_EQ(d.psc, 3u);                                      // the smallest prescaler that fits: 4 x 42500
  EXPECT_FALSE(s::timer_divider(170000000u, 30000u).exact);  // 5666.67 ticks: not exact
  EXPECT_FALSE(s::timer_divider(170000000u, 0u).exact);
}

TEST(SampleTimer, InitStartAcknowledgeOnRegisterBlock) {
  s::TimerRegs regs{};
  regs.SR = 0x1u;
  regs.CCMR[0] = 0x00FFu;  // channel 1's bits: must stay
  s::SampleTimer<170000000u, 10000u, 2u> timer(&regs);
  timer.init(115u);
  EXPECT_EQ(regs.PSC, 0u);
  EXPECT_EQ(regs.ARR, 16999u);
  EXPECT_EQ(regs.EGR, s::tim::kEgrUg);
  EXPECT_EQ(regs.DIER, s::tim::kDierUie) << "update interrupt only: no DMA request";
  EXPECT_EQ(regs.CR1 & s::tim::kCr1Cen, 0u) << "init leaves the timer stopped";
  EXPECT_NE(regs.CR1 & s::tim::kCr1Urs, 0u) << "UG must not raise a sample interrupt";
  EXPECT_EQ(regs.SR, 0u);
  timer.start();
  EXPECT_NE(regs.CR1 & s::tim::kCr1Cen, 0u);
  EXPECT_FALSE(timer.acknowledge());
  regs.SR = s::tim::kSrUif;
  EXPECT_TRUE(timer.acknowledge());
  EXPECT_EQ(regs.SR & s::tim::kSrUif, 0u) << "UIF is rc_w0: cleared by writing 0 to it";
  timer.stop();
  EXPECT_EQ(regs.CR1 & s::tim::kCr1Cen, 0u);
  EXPECT_EQ(regs.CCMR[0] & 0xFFu, 0xFFu) << "the other channel of CCMR1 untouched";
}

// Regression (issue 15): the G0B1's DMA cannot write GPIO (IOPORT is core-only), so CONVST/CS
// is a timer output on both chips: high from the update event to CCR = the conversion time.
TEST(SampleTimer, ConvstIsThePwmOutputOfTheSampleTimer) {
  using G4 = hddservo::stm32g4::G474;
  using G0 = hddservo::stm32g0::G0B1;
  EXPECT_EQ(G4::kSampleTimer, 0x40000400u) << "TIM3 (RM0440 / CMSIS TIM3_BASE)";
  EXPECT_EQ(G4::kIrqSampleTimer, 29u) << "TIM3_IRQn";
  EXPECT_EQ(G4::kConvstChannel, 2u);
  EXPECT_EQ(G4::kAdcConvst.port_index, 0u);
  EXPECT_EQ(G4::kAdcConvst.pin, 4u);
  EXPECT_EQ(G4::kAdcConvst.af, 2u) << "PA4 AF2 = TIM3_CH2";
  EXPECT_EQ(G0::kSampleTimer, 0x40002000u) << "TIM14 (RM0444 / CMSIS TIM14_BASE)";
  EXPECT_EQ(G0::kIrqSampleTimer, 19u) << "TIM14_IRQn";
  EXPECT_EQ(G0::kConvstChannel, 1u);
  EXPECT_EQ(G0::kAdcConvst.pin, 4u);
  EXPECT_EQ(G0::kAdcConvst.af, 4u) << "PA4 AF4 = TIM14_CH1";

  // G474, channel 2: OC2M in CCMR1[14:12] (+ bit 24), OC2PE bit 11, CC2E bit 4.
  s::TimerRegs g4{};
  hddservo::stm32g4::Board::Timer t4(&g4);
  t4.init(hddservo::stm32g4::Board::Checks::kConversionTicks);
  EXPECT_EQ(g4.CCR[1], 115u) << "CONVST falls 676 ns after the update";
  EXPECT_EQ(g4.CCMR[0], 0x4800u) << "forced inactive (pin low) + preload until start()";
  EXPECT_EQ(g4.CCER, 0x10u) << "CC2E, active high";
  t4.start();
  EXPECT_EQ(g4.CCMR[0], 0x6800u) << "PWM mode 1: high while CNT < CCR";
  t4.stop();
  EXPECT_EQ(g4.CCMR[0], 0x4800u) << "stopped: CONVST forced low";

  // G0B1, channel 1: OC1M in CCMR1[6:4] (+ bit 16), OC1PE bit 3, CC1E bit 0.
  s::TimerRegs g0{};
  hddservo::stm32g0::Board::Timer t0(&g0);
  t0.init(hddservo::stm32g0::Board::Checks::kConversionTicks);
  EXPECT_EQ(g0.CCR[0], 44u);
  EXPECT_EQ(g0.CCMR[0], 0x48u);
  EXPECT_EQ(g0.CCER, 0x1u);
  t0.start();
  EXPECT_EQ(g0.CCMR[0], 0x68u);
  EXPECT_EQ(g0.ARR, 6399u);
  EXPECT_LT(g0.CCR[0], g0.ARR) << "the data frame opens inside the period";
}

TEST(SampleTimer, WaitPeriodsCountsUpdateEventsAndStopsAfter) {
  fakes::FakeTimerRegs regs;
  regs.SR.reads_per_update = 3;
  s::SampleTimer<64000000u, 10000u, 1u, fakes::FakeTimerRegs> timer(&regs);
  ASSERT_TRUE(timer.wait_periods(200u));
  EXPECT_EQ(regs.SR.updates, 200u) << "20 ms = 200 periods of 100 us";
  EXPECT_EQ(static_cast<std::uint32_t>(regs.CR1) & s::tim::kCr1Cen, 0u) << "left stopped";
  EXPECT_EQ(static_cast<std::uint32_t>(regs.CNT), 0u);
  EXPECT_EQ(static_cast<std::uint32_t>(regs.SR) & s::tim::kSrUif, 0u) << "no sample interrupt pending";
  regs.SR.reads_per_update = 0;  // the counter never overflows
  EXPECT_FALSE(timer.wait_periods(1u));
  EXPECT_EQ(static_cast<std::uint32_t>(regs.CR1) & s::tim::kCr1Cen, 0u);
}

TEST(Nvic, PriorityBytesG4FourBitsG0TwoBits) {
  EXPECT_EQ(s::Nvic<4>::encode(0), 0x00u);
  EXPECT_EQ(s::Nvic<4>::encode(8), 0x80u);
  EXPECT_EQ(s::Nvic<4>::encode(15), 0xF0u);
  EXPECT_EQ(s::Nvic<4>::encode(99), 0xF0u) << "clamped to the lowest priority";
  EXPECT_EQ(s::Nvic<2>::encode(2), 0x80u);
  EXPECT_EQ(s::Nvic<2>::encode(3), 0xC0u);
}

TEST(Nvic, SamplePriorityHighestAndWordAccess) {
  s::NvicRegs nvic{};
  nvic.IPR[7] = 0xFFFFFFFFu;
  using G4 = hddservo::stm32g4::G474;
  s::Nvic<G4::kNvicPrioBits>::set_priority(&nvic, G4::kIrqSampleTimer, G4::kPrioSample);  // IRQ 29: IPR[7], byte 1
  EXPECT_EQ(nvic.IPR[7], 0xFFFF00FFu);
  s::Nvic<G4::kNvicPrioBits>::set_priority(&nvic, G4::kIrqFdcan, G4::kPrioCan);  // IRQ 21: IPR[5], byte 1
  EXPECT_EQ(nvic.IPR[5], 0x00008000u);
  s::Nvic<G4::kNvicPrioBits>::enable(&nvic, G4::kIrqSampleTimer);
  EXPECT_EQ(nvic.ISER[0], 1u << 29);

  s::NvicRegs nvic0{};
  using G0 = hddservo::stm32g0::G0B1;
  s::Nvic<G0::kNvicPrioBits>::set_priority(&nvic0, G0::kIrqFdcan, G0::kPrioCan);
  s::Nvic<G0::kNvicPrioBits>::set_priority(&nvic0, G0::kIrqSampleTimer, G0::kPrioSample);
  EXPECT_EQ(nvic0.IPR[5], 0x00008000u);  // IRQ 21, priority 2 of 0..3
  EXPECT_EQ(nvic0.IPR[4], 0u);           // IRQ 19, priority 0
  s::Nvic<G0::kNvicPrioBits>::enable(&nvic0, G0::kIrqSampleTimer);
  EXPECT_EQ(nvic0.ISER[0], 1u << 19);
  // The sample interrupt outranks everything the boards enable.
  EXPECT_LT(G4::kPrioSample, G4::kPrioCan);
  EXPECT_LT(G0::kPrioSample, G0::kPrioCan);
}

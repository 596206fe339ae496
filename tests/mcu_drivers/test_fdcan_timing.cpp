// FDCAN bit timing computed at compile time: NBTP/DBTP/TDCR for 1 Mbit/s / 5 Mbit/s.
#include <gtest/gtest.h>

#include "stm32_common/fdcan_bit_timing.hpp"
#include "stm32g0/chip.hpp"
#include "stm32g4/chip.hpp"

namespace s = hddservo::stm32;

TEST(FdcanBitTiming, G474At85MHz) {
  constexpr s::FdcanTiming t = hddservo::stm32g4::G474::kCanTiming;
  static_assert(t.nominal.valid && t.data.valid);
  // Nominal: BRP 1, 85 tq = 1 + 67 + 17, sample point 68/85 = 80.0 %, SJW 17.
  EXPECT_EQ(t.nominal.brp, 1u);
  EXPECT_EQ(t.nominal.tseg1, 67u);
  EXPECT_EQ(t.nominal.tseg2, 17u);
  EXPECT_EQ(t.nominal.sjw, 17u);
  EXPECT_EQ(t.nominal.sample_point_permille(), 800u);
  EXPECT_EQ(t.nominal.bit_rate(85000000u), 1000000u);
  EXPECT_EQ(t.nbtp, (16u << 25) | (0u << 16) | (66u << 8) | 16u);
  EXPECT_EQ(t.nbtp, 0x20004210u);
  // Data: BRP 1, 17 tq = 1 + 13 + 3, sample point 14/17 = 82.4 %, SJW 3, TDC on, TDCO 14.
  EXPECT_EQ(t.data.brp, 1u);
  EXPECT_EQ(t.data.tseg1, 13u);
  EXPECT_EQ(t.data.tseg2, 3u);
  EXPECT_EQ(t.data.sjw, 3u);
  EXPECT_EQ(t.data.sample_point_permille(), 824u);
  EXPECT_EQ(t.data.bit_rate(85000000u), 5000000u);
  EXPECT_EQ(t.dbtp, (1u << 23) | (0u << 16) | (12u << 8) | (2u << 4) | 2u);
  EXPECT_EQ(t.dbtp, 0x00800C22u);
  EXPECT_EQ(t.tdcr, 14u << 8);
}

TEST(FdcanBitTiming, G0B1At80MHz) {
  constexpr s::FdcanTiming t = hddservo::stm32g0::G0B1::kCanTiming;
  EXPECT_EQ(t.nominal.quanta(), 80u);
  EXPECT_EQ(t.nominal.sample_point_permille(), 800u);
  EXPECT_EQ(t.nbtp, 0x1E003E0Fu);  // SJW 16, BRP 1, TSEG1 63, TSEG2 16
  EXPECT_EQ(t.data.quanta(), 16u);
  EXPECT_EQ(t.data.sample_point_permille(), 813u);  // 13/16
  EXPECT_EQ(t.dbtp, 0x00800B22u);                   // TDC, BRP 1, TSEG1 12, TSEG2 3, SJW 3
  EXPECT_EQ(t.tdcr, 13u << 8);
}

TEST(FdcanBitTiming, SolverRejectsInexactRatesAndRespectsFieldLimits) {
  // 5 Mbit/s is not reachable from 24 MHz (4.8 clocks per bit).
  EXPECT_FALSE(s::solve_bit_timing(24000000u, 5000000u, 800u, s::kDataLimits).valid);
  // 500 kbit/s from 170 MHz: 340 clocks per bit; 1 + 271 + 68 fits the nominal fields only with BRP >= 2.
  const s::BitTiming n = s::solve_bit_timing(170000000u, 500000u, 800u, s::kNominalLimits);
  ASSERT_TRUE(n.valid);
  EXPECT_EQ(n.brp * n.quanta(), 340u);
  EXPECT_LE(n.tseg1, 256u);
  EXPECT_LE(n.tseg2, 128u);
  EXPECT_EQ(n.sample_point_permille(), 800u);
  // Data fields: at most 1 + 32 + 16 quanta, so 1 Mbit/s data from 80 MHz needs BRP >= 2.
  const s::BitTiming d = s::solve_bit_timing(80000000u, 1000000u, 800u, s::kDataLimits);
  ASSERT_TRUE(d.valid);
  EXPECT_GE(d.brp, 2u);
  EXPECT_LE(d.quanta(), 49u);
  EXPECT_EQ(d.sample_point_permille(), 800u);
  // No TDC below 2 Mbit/s data.
  EXPECT_EQ(s::fdcan_timing(80000000u, 1000000u, 1000000u, 800u).dbtp & s::kDbtpTdc, 0u);
}

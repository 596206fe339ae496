// The compile-time decimal constants and function tables against double precision.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "fixed/decimal.hpp"
#include "fixed/exp.hpp"
#include "fixed/trig.hpp"

namespace {
using namespace hddservo::fixed;

TEST(Decimal, LiteralsConvertExactly) {
  EXPECT_EQ(decimal_to_raw(595_dec, 16), 595 << 16);
  EXPECT_EQ(decimal_to_raw(0.5_dec, 24), 1 << 23);
  EXPECT_EQ(decimal_to_raw(-2.5_dec, 4), -40);
  EXPECT_EQ(decimal_to_raw(4.99e13_dec, -16), std::llround(4.99e13 / 65536.0));
  EXPECT_EQ(decimal_to_raw(2e-14_dec, 70), std::llround(std::ldexp(2e-14L, 70)));
  EXPECT_EQ(decimal_to_raw(4.4e-5_dec, 38), std::llround(std::ldexp(4.4e-5L, 38)));
  EXPECT_EQ(decimal_to_raw(1e-4_dec, 62), std::llround(std::ldexp(1e-4L, 62)));
  // 19 significant digits are kept: 1.5e-19 relative.
  EXPECT_NEAR(static_cast<double>(decimal_to_raw(3.14159265358979323846_dec, 60) -
                                  std::llround(std::ldexp(std::numbers::pi_v<long double>, 60))),
              0.0, 2.0);
  EXPECT_EQ(q32_raw(0_dec, 30), 0);
}

TEST(ExpTable, MatchesStdExpWithin1e6) {
  double worst = 0;
  for (int i = 0; i <= 25 * 4096; ++i) {
    const double q = i / 4096.0;
    const auto got = exp_neg(Arg24::from_raw(static_cast<std::int32_t>(std::lround(q * (1 << 24)))));
    worst = std::max(worst, std::abs(std::ldexp(got.raw, -30) - std::exp(-q)));
  }
  EXPECT_LT(worst, 1.0e-6);
  EXPECT_EQ(exp_neg(Arg24::from_raw(0)).raw, 1 << 30);
  EXPECT_EQ(exp_neg(Arg24::from_raw(-5)).raw, 1 << 30);
  EXPECT_EQ(exp_neg(Arg24::max()).raw, 0);
  RecordProperty("exp_neg_max_abs_error", std::to_string(worst));
}

TEST(SinTable, MatchesStdSinCosWithin4e7) {
  double worst = 0;
  for (std::uint64_t p = 0; p < (std::uint64_t{1} << 32); p += 104729) {  // a prime stride
    const auto phase = static_cast<std::uint32_t>(p);
    const double angle = 2 * std::numbers::pi * std::ldexp(static_cast<double>(phase), -32);
    worst = std::max(worst, std::abs(std::ldexp(sin_turns(phase).raw, -30) - std::sin(angle)));
    worst = std::max(worst, std::abs(std::ldexp(cos_turns(phase).raw, -30) - std::cos(angle)));
  }
  EXPECT_LT(worst, 4.0e-7);
  EXPECT_EQ(sin_turns(0).raw, 0);
  EXPECT_EQ(sin_turns(0x40000000u).raw, 1 << 30);
  EXPECT_EQ(sin_turns(0xC0000000u).raw, -(1 << 30));
}

}  // namespace

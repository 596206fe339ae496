// Q-format arithmetic against exact integer arithmetic (__int128 on the host).
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <type_traits>

#include "control/velocity_estimator.hpp"
#include "fixed/exp.hpp"
#include "fixed/mul.hpp"
#include "fixed/q.hpp"
#include "fixed/trig.hpp"
#include "fixed/typed.hpp"

namespace {
using namespace hddservo::fixed;
__extension__ typedef __int128 i128;  // exact reference arithmetic, host only

// Exact round-half-away-from-zero of n / 2^s.
i128 exact_round_shift(i128 n, int s) {
  if (s <= 0) return n * (i128{1} << -s);
  const i128 d = i128{1} << s;
  const i128 mag = n < 0 ? -n : n;
  const i128 q = (mag + d / 2) / d;
  return n < 0 ? -q : q;
}
i128 clamp64(i128 v) {
  if (v > INT64_MAX) return INT64_MAX;
  if (v < INT64_MIN) return INT64_MIN;
  return v;
}
i128 clamp32(i128 v) {
  if (v > INT32_MAX) return INT32_MAX;
  if (v < INT32_MIN) return INT32_MIN;
  return v;
}

TEST(FixedPoint, ShiftRightRoundExhaustiveOn16BitValues) {
  for (int s = 0; s <= 20; ++s)
    for (std::int64_t v = -32768; v <= 32767; ++v)
      ASSERT_EQ(shift_right_round(v, s), static_cast<std::int64_t>(exact_round_shift(v, s))) << v << " >> " << s;
}

TEST(FixedPoint, ShiftRightRoundAtInt64Extremes) {
  for (int s = 0; s <= 62; ++s)
    for (std::int64_t d = 0; d < 300; ++d) {
      const std::int64_t lo = INT64_MIN + d, hi = INT64_MAX - d;
      ASSERT_EQ(shift_right_round(lo, s), static_cast<std::int64_t>(clamp64(exact_round_shift(lo, s)))) << s;
      ASSERT_EQ(shift_right_round(hi, s), static_cast<std::int64_t>(clamp64(exact_round_shift(hi, s)))) << s;
    }
}

// Every pair of 8-bit raw values through every Q product of small formats: exhaustive.
TEST(FixedPoint, MulExhaustiveOnSmallFormats) {
  for (int a = -128; a <= 127; ++a)
    for (int b = -128; b <= 127; ++b) {
      const Q32<7> qa = Q32<7>::from_raw(a);
      const Q32<5> qb = Q32<5>::from_raw(b);
      ASSERT_EQ(mul<3>(qa, qb).raw, static_cast<std::int32_t>(exact_round_shift(a * b, 9)));
      ASSERT_EQ(mul<12>(qa, qb).raw, a * b);
      ASSERT_EQ(mul<15>(qa, qb).raw, a * b * 8);
      ASSERT_EQ((Q32<7>::from_raw(a) + Q32<7>::from_raw(b)).raw, a + b);
    }
}

TEST(FixedPoint, ConversionsSaturateNeverWrap) {
  EXPECT_EQ(to_q32<10>(Q32<0>::from_raw(1 << 22)).raw, INT32_MAX);
  EXPECT_EQ(to_q32<10>(Q32<0>::from_raw(-(1 << 22))).raw, INT32_MIN);
  EXPECT_EQ((Q32<3>::max() + Q32<3>::from_raw(1)).raw, INT32_MAX);
  EXPECT_EQ((Q32<3>::min() - Q32<3>::from_raw(1)).raw, INT32_MIN);
  EXPECT_EQ((-Q32<3>::min()).raw, INT32_MAX);
  EXPECT_EQ((Q64<3>::max() + Q64<3>::from_raw(5)).raw, INT64_MAX);
  EXPECT_EQ((Q64<3>::min() - Q64<3>::from_raw(5)).raw, INT64_MIN);
  EXPECT_EQ((-Q64<3>::min()).raw, INT64_MAX);
  EXPECT_EQ(mul<30>(Q32<30>::min(), Q32<30>::min()).raw, INT32_MAX);  // (-2) * (-2) = 4 > 2
  EXPECT_EQ(saturate_to_int16(40000), 32767);
  EXPECT_EQ(saturate_to_int16(-40000), -32768);
}

TEST(FixedPoint, RandomizedMul32AgainstExact) {
  std::mt19937_64 rng(12345);
  for (int n = 0; n < 1'000'000; ++n) {
    const auto a = static_cast<std::int32_t>(rng());
    const auto b = static_cast<std::int32_t>(rng());
    const i128 p = i128{a} * b;
    ASSERT_EQ(mul<30>(Q32<30>::from_raw(a), Q32<30>::from_raw(b)).raw, clamp32(exact_round_shift(p, 30)));
    ASSERT_EQ(mul<24>(Q32<24>::from_raw(a), Q32<14>::from_raw(b)).raw, clamp32(exact_round_shift(p, 14)));
    ASSERT_EQ(mul_wide<40>(Q32<30>::from_raw(a), Q32<20>::from_raw(b)).raw, clamp64(exact_round_shift(p, 10)));
  }
}

TEST(FixedPoint, RandomizedMulShiftRoundAgainstExact) {
  std::mt19937_64 rng(777);
  for (int n = 0; n < 1'000'000; ++n) {
    // Mix full-range and small magnitudes so every branch and the rounding are exercised.
    std::int64_t a = static_cast<std::int64_t>(rng());
    if (n % 3 == 1) a >>= (rng() % 63);
    const auto b = static_cast<std::int32_t>(n % 5 == 0 ? static_cast<std::int32_t>(rng() % 2048) - 1024
                                                        : static_cast<std::int32_t>(rng()));
    const int shift = static_cast<int>(rng() % 95);
    // Ties round toward +inf: floor((a b + 2^(shift-1)) / 2^shift).
    const i128 p = i128{a} * b;
    const i128 half = shift == 0 ? 0 : (i128{1} << (shift - 1));
    const i128 sum = p + half;
    const i128 d = i128{1} << shift;
    const i128 floor_div = sum >= 0 ? sum / d : -((-sum + d - 1) / d);
    ASSERT_EQ(i128{mul_shift_round(a, b, shift)}, clamp64(floor_div)) << a << " * " << b << " >> " << shift;
    // The 32-bit-friendly path the MCUs run must agree bit for bit.
    ASSERT_EQ(i128{mul_shift_round_portable(a, b, shift)}, clamp64(floor_div)) << a << " * " << b << " >> " << shift;
  }
}

TEST(FixedPoint, ScaledGainHitsTheValue) {
  ScaledGain g;
  ASSERT_TRUE(make_scaled_gain(3, 2, g));  // 0.75
  EXPECT_EQ(g.apply(1000), 750);
  EXPECT_EQ(g.apply(-1000), -750);
  ASSERT_TRUE(make_scaled_gain(std::uint64_t{5} << 40, 0, g));  // 5 * 2^40: a left shift
  EXPECT_EQ(g.apply(3), std::int64_t{15} << 40);
  EXPECT_EQ(g.apply(INT64_MAX / 4), INT64_MAX);  // saturates
  EXPECT_FALSE(make_scaled_gain(1, 200, g));     // far too small to represent
  ScaledGain p;
  ScaledGain a, b;
  ASSERT_TRUE(make_scaled_gain(3, 0, a));
  ASSERT_TRUE(make_scaled_gain(5, 3, b));
  ASSERT_TRUE(multiply_gains(a, b, p));  // 15/8
  EXPECT_EQ(p.apply(8000), 15000);
}

// --- the step's arithmetic (fixed/mul.hpp) against exact arithmetic -------------------------------

// The ARMv6-M product forms (16-bit halves) are the exact products: checked here on the host,
// where they are compiled as plain C (the target runs the same sequences as MULS assembly).
TEST(StepArithmetic, ProductsByHalvesAreExact) {
  std::mt19937_64 rng(4242);
  const std::int32_t edges[] = {0, 1, -1, 0xFFFF, 0x10000, -0x10000, INT32_MAX, INT32_MIN, INT32_MIN + 1, 0x7FFF8000};
  for (std::int32_t a : edges)
    for (std::int32_t b : edges) {
      ASSERT_EQ(smul_by_halves(a, b), std::int64_t{a} * b) << a << " * " << b;
      ASSERT_EQ(umul_by_halves(static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b)),
                std::uint64_t{static_cast<std::uint32_t>(a)} * static_cast<std::uint32_t>(b));
    }
  for (int n = 0; n < 2'000'000; ++n) {
    const auto a = static_cast<std::int32_t>(rng());
    const auto b = static_cast<std::int32_t>(rng());
    ASSERT_EQ(smul_by_halves(a, b), std::int64_t{a} * b) << a << " * " << b;
    ASSERT_EQ(smul(a, b), std::int64_t{a} * b);
    const auto ua = static_cast<std::uint32_t>(a), ub = static_cast<std::uint32_t>(b);
    ASSERT_EQ(umul_by_halves(ua, ub), std::uint64_t{ua} * ub);
    ASSERT_EQ(umulhi_by_halves(ua, ub), static_cast<std::uint32_t>((std::uint64_t{ua} * ub) >> 32));
  }
}

TEST(StepArithmetic, WideProductsAndSmallShiftsAgainstExact) {
  std::mt19937_64 rng(99);
  for (int n = 0; n < 1'000'000; ++n) {
    std::int64_t v = static_cast<std::int64_t>(rng());
    if (n % 3 == 1) v >>= (rng() % 63);
    const auto b = static_cast<std::int32_t>(rng());
    const auto m = static_cast<std::int32_t>(rng() & 0x7FFFFFFF);
    const i128 floor_vb = (i128{v} * b) >> 32;  // arithmetic shift of i128: floor
    ASSERT_EQ(i128{mulhi_64x32_signed(v, b)}, floor_vb) << v << " * " << b;
    ASSERT_EQ(i128{mulhi_64x32(v, m)}, (i128{v} * m) >> 32) << v << " * " << m;
    const int s = 1 + static_cast<int>(rng() % 31);
    ASSERT_EQ(shr_small(v, s), v >> s) << v << " >> " << s;
    // round_mulhi_64x32 is mul_shift_round at shift 32 + s (ties toward +inf), exactly.
    ASSERT_EQ(round_mulhi_64x32(v, m, s), mul_shift_round(v, m, 32 + s)) << v << " * " << m << " >> " << 32 + s;
    if (v < INT64_MAX - (std::int64_t{1} << 30)) {
      ASSERT_EQ(round_shr_small(v, s), mul_shift_round(v, 1, s));
    }
    const std::int64_t w = static_cast<std::int64_t>(rng() >> 2);
    ASSERT_EQ(add_sat_up(w, w), i128{w} + w > INT64_MAX ? INT64_MAX : w + w);
    ASSERT_EQ(add_sat_up(INT64_MAX - 5, w), w > 5 ? INT64_MAX : INT64_MAX - 5 + w);
  }
}

// The commit-time coefficient forms give exactly ScaledGain::apply's results, on every path
// (right shifts across the word boundary, no shift, left shifts with saturation, the general
// path of WideGain), for mantissas from make_scaled_gain and shifts over the whole range.
TEST(StepArithmetic, PreparedGainsMatchScaledGainApply) {
  std::mt19937_64 rng(2024);
  for (int n = 0; n < 1'000'000; ++n) {
    ScaledGain g;
    const int exp2 = static_cast<int>(rng() % 140) - 40;
    if (!make_scaled_gain((rng() >> 33) | 1u, exp2, g)) continue;
    const auto v32 =
        static_cast<std::int32_t>(n % 4 == 0 ? static_cast<std::int64_t>(rng() % 65536) - 32768
                                             : static_cast<std::int64_t>(static_cast<std::int32_t>(rng())));
    ASSERT_EQ(apply32(g, v32), g.apply(v32)) << g.mantissa << " 2^-" << g.shift << " * " << v32;
    ASSERT_EQ(apply32_sat16(g, v32), saturate_to_int16(g.apply(v32)))
        << g.mantissa << " 2^-" << g.shift << " * " << v32;
    const auto c16 = static_cast<std::int32_t>(rng() % 65536) - 32768;  // an ADC code
    ASSERT_EQ(apply_to_product(g, smul_16x32(c16, g.mantissa)), g.apply(c16))
        << g.mantissa << " 2^-" << g.shift << " * " << c16;
    const auto u32 = static_cast<std::uint32_t>(rng() % ((std::uint64_t{1} << 31) + 1));  // |r| <= 2^31
    ASSERT_EQ(apply_u32(g, u32), g.apply(u32)) << g.mantissa << " 2^-" << g.shift << " * " << u32;
    std::int64_t v64 = static_cast<std::int64_t>(rng());
    if (n % 2) v64 >>= (rng() % 63);
    const WideGain w = WideGain::from(g);
    ASSERT_EQ(apply_wide(w, v64), g.apply(v64)) << g.mantissa << " 2^-" << g.shift << " * " << v64;
  }
  const WideGain zero = WideGain::from(ScaledGain{0, 0});
  EXPECT_EQ(apply_wide(zero, INT64_MIN), 0);
}

// The step's 32-bit saturation helpers against the exact value clamped (ARMv6-M and ARMv7E-M
// have assembly forms of add_sat32/sub_sat32: the golden vectors compare those with this build).
TEST(StepArithmetic, SaturatingHelpersAgainstExact) {
  std::mt19937_64 rng(77);
  const std::int64_t edges[] = {
      0,     1,      -1,     INT32_MAX, INT32_MIN, std::int64_t{INT32_MAX} + 1, std::int64_t{INT32_MIN} - 1, 32767,
      32768, -32768, -32769, INT64_MAX, INT64_MIN, std::int64_t{1} << 32,       -(std::int64_t{1} << 32)};
  auto check = [](std::int64_t v) {
    ASSERT_EQ(i128{saturate_to_int32(v)}, clamp32(v)) << v;
    const i128 c16 = v > 32767 ? 32767 : (v < -32768 ? -32768 : v);
    ASSERT_EQ(i128{saturate_to_int16(v)}, c16) << v;
    if (v >= INT32_MIN && v <= INT32_MAX) {
      ASSERT_EQ(i128{saturate32_to_int16(static_cast<std::int32_t>(v))}, c16) << v;
    }
  };
  for (std::int64_t v : edges) check(v);
  for (int n = 0; n < 1'000'000; ++n) {
    std::int64_t v = static_cast<std::int64_t>(rng());
    v >>= (rng() % 64);
    check(v);
    const auto a = static_cast<std::int32_t>(rng() >> (32 + rng() % 32));
    const auto b = static_cast<std::int32_t>(rng() >> (32 + rng() % 32));
    ASSERT_EQ(i128{add_sat32(a, b)}, clamp32(i128{a} + b)) << a << " + " << b;
    ASSERT_EQ(i128{sub_sat32(a, b)}, clamp32(i128{a} - b)) << a << " - " << b;
    ASSERT_EQ((Q32<5>::from_raw(a) - Q32<5>::from_raw(b)).raw, clamp32(i128{a} - b));
    ASSERT_EQ((-Q32<5>::from_raw(a)).raw, clamp32(-i128{a}));
  }
  for (std::int32_t a : {INT32_MAX, INT32_MIN, 0, -1, 1})
    for (std::int32_t b : {INT32_MAX, INT32_MIN, 0, -1, 1}) {
      ASSERT_EQ(i128{add_sat32(a, b)}, clamp32(i128{a} + b)) << a << " + " << b;
      ASSERT_EQ(i128{sub_sat32(a, b)}, clamp32(i128{a} - b)) << a << " - " << b;
    }
}

// The velocity estimator's difference in 32-bit arithmetic is the former 64-bit
// sat32(round((x - x_prev) 625 / 2^6)), across the saturation limits and beyond int32.
TEST(StepArithmetic, VelocityDifferenceMatchesWideForm) {
  using hddservo::control::VelocityEstimator;
  auto wide = [](std::int32_t x, std::int32_t prev) {
    const std::int32_t d = sat32(std::int64_t{x} - prev);
    return sat32(round_shift<6>(std::int64_t{d} * 625));
  };
  std::mt19937_64 rng(3);
  const std::int32_t lim = VelocityEstimator::kDiffLimit;
  const std::int32_t edges[] = {0, 1, -1, lim, lim + 1, -lim, -lim - 1, INT32_MAX, INT32_MIN, 63, 64, -64, -65};
  for (std::int32_t x : edges)
    for (std::int32_t p : edges) ASSERT_EQ(VelocityEstimator::difference_q14(x, p), wide(x, p)) << x << " - " << p;
  for (std::int32_t d = -lim - 5000; d <= -lim + 5000; ++d)
    ASSERT_EQ(VelocityEstimator::difference_q14(d, 0), wide(d, 0));
  for (std::int32_t d = lim - 5000; d <= lim + 5000; ++d)
    ASSERT_EQ(VelocityEstimator::difference_q14(d, 0), wide(d, 0));
  for (int n = 0; n < 2'000'000; ++n) {
    const auto x = static_cast<std::int32_t>(rng() >> (32 + rng() % 32));
    const auto p = static_cast<std::int32_t>(rng() >> (32 + rng() % 32));
    ASSERT_EQ(VelocityEstimator::difference_q14(x, p), wide(x, p)) << x << " - " << p;
  }
}

// sincos_turns is sin_turns and cos_turns, bit for bit: every 2^10-th phase (4 M points, every
// table interval and quadrant boundary) and the phases next to the quadrant boundaries.
TEST(StepArithmetic, SinCosTogetherMatchesSeparate) {
  auto check = [](std::uint32_t phase) {
    const SinCos sc = sincos_turns(phase);
    ASSERT_EQ(sc.sin.raw, sin_turns(phase).raw) << phase;
    ASSERT_EQ(sc.cos.raw, cos_turns(phase).raw) << phase;
  };
  for (std::uint64_t p = 0; p < (std::uint64_t{1} << 32); p += 1024)
    check(static_cast<std::uint32_t>(p + (p >> 12) % 1024));
  for (std::uint32_t q = 0; q < 4; ++q)
    for (std::int32_t d = -2000; d <= 2000; ++d) check((q << 30) + static_cast<std::uint32_t>(d));
}

}  // namespace

namespace {
// The ARMv6-M bit length (a binary search, no CLZ) against the CLZ form: 0, every power of two and
// its neighbours, and a stride through all of uint32.
TEST(FixedPoint, BitLengthBySearchMatchesClz) {
  using hddservo::fixed::bit_length_by_search;
  auto by_clz = [](std::uint32_t x) { return x == 0 ? 0 : 32 - __builtin_clz(x); };
  EXPECT_EQ(bit_length_by_search(0), 0);
  for (int b = 0; b < 32; ++b) {
    const std::uint32_t p = 1u << b;
    for (const std::uint32_t x : {p - 1, p, p + 1}) EXPECT_EQ(bit_length_by_search(x), by_clz(x)) << x;
  }
  for (std::uint64_t x = 0; x <= UINT32_MAX; x += 65521)
    EXPECT_EQ(bit_length_by_search(static_cast<std::uint32_t>(x)), by_clz(static_cast<std::uint32_t>(x)));
  EXPECT_EQ(bit_length_by_search(UINT32_MAX), 32);
}
}  // namespace

// --- fixed/typed.hpp: the step's typed products -----------------------------------------------

namespace {
using namespace hddservo::fixed;

using Um = Dim<1, 0, 0, 0>;
using UmS = Dim<1, -1, 0, 0>;
using PerS = Dim<0, -1, 0, 0>;
using V = Dim<0, 0, 1, 0>;
using VsUm = Dim<-1, 1, 1, 0>;
using Pos = Q32<24, Um>;
using Vel = Q32<14, UmS>;
using Rate = Q32<16, PerS>;
using Volt = Q32<27, V>;
using Kgain = Q32<38, VsUm>;
using Sigma = Q64<70, VsUm>;

// The format and the unit of a product are derived; the narrowing names its target.
static_assert(std::is_same_v<Product<Rate, Pos>, Acc64<40, UmS>>, "1/s (Q16) x um (Q24) = um/s in Q40");
static_assert(std::is_same_v<Product<Kgain, Vel>, Acc64<52, V>>, "V s/um (Q38) x um/s (Q14) = V in Q52");
static_assert(std::is_same_v<decltype(mul_hi(Sigma{}, Vel{})), Acc64<70 + 14 - 32, V>>, "the top 64 bits: Q52");
static_assert(std::is_same_v<decltype(round_to<Volt>(Product<Kgain, Vel>{})), Acc64<27, V>>);
static_assert(std::is_same_v<decltype(round_sat<Vel>(Product<Rate, Pos>{})), Vel>);
static_assert(std::is_same_v<decltype(floor_to<Volt>(Q64<59, V>{})), Acc64<27, V>>);
static_assert(sizeof(Pos) == 4 && sizeof(Acc64<40, UmS>) == 8 && sizeof(Gain<Pos, Volt>) == sizeof(ScaledGain));
// Distinct units are distinct types, in the same format too.
static_assert(!std::is_same_v<Q32<24, Um>, Q32<24>>);
static_assert(!std::is_same_v<Q32<16, PerS>, Q32<16, Dim<0, -1, 0, 1>>>);
// What does not compile: a wrong unit, a target not coarser, a shift beyond the primitive's
// range, a narrowing before the rounding, adding different units.
template <class To, class V>
concept Rounds = requires(V v) {
  round_to<To>(v);
};
static_assert(Rounds<Vel, Product<Rate, Pos>>);
static_assert(!Rounds<Volt, Product<Rate, Pos>>, "um/s does not round into V");
static_assert(!Rounds<Q32<40, UmS>, Product<Rate, Pos>>, "no shift: not a rounding");
static_assert(!Rounds<Q32<-30, UmS>, Product<Rate, Pos>>, "a shift of 70: beyond round_shift");
template <class To, class V>
concept NarrowsSat = requires(V v) {
  narrow_sat<To>(v);
};
static_assert(NarrowsSat<Volt, Acc64<27, V>>);
static_assert(!NarrowsSat<Volt, Acc64<52, V>>, "round to Q27 first");
template <class A, class B>
concept Adds = requires(A a, B b) {
  a + b;
};
static_assert(Adds<Acc64<27, V>, Acc64<27, V>>);
static_assert(!Adds<Acc64<27, V>, Acc64<27, Um>>);
static_assert(!Adds<Acc64<27, V>, Acc64<28, V>>);
static_assert(!Adds<Pos, Q32<24>>);
template <class Q>
concept HasOne = requires {
  one<Q>();
};
static_assert(HasOne<Q32<30>> && !HasOne<Q32<31>>);

// The loop's quantities (control/signals.hpp): the same format is not the same type.
namespace ctl = hddservo::control;
static_assert(!std::is_same_v<ctl::Rate_per_s, ctl::Frequency_Hz> &&
              ctl::Rate_per_s::kFracBits == ctl::Frequency_Hz::kFracBits);
static_assert(!std::is_same_v<ctl::Position_um, Arg24> && ctl::Position_um::kFracBits == Arg24::kFracBits);
static_assert(std::is_same_v<Product<ctl::Gain_V_s_per_um, ctl::Velocity_um_s>, WideOf<Q64<52, ctl::units::V>>>);
static_assert(std::is_same_v<decltype(mul_hi(ctl::MassHat{}, ctl::Accel_um_s2{})), Acc64<83 + 2 - 32, ctl::units::V>>);
static_assert(!Rounds<ctl::Volts, Product<ctl::Gain_V_per_um, ctl::Velocity_um_s>>, "kp takes e, not de");
static_assert(sizeof(ctl::Position_um) == 4 && sizeof(ctl::SigmaHat) == 8);

// Exact round(n / 2^s), ties toward +inf (round_shift's rounding), floor(n / 2^s).
i128 round_up_ties(i128 n, int s) {
  const i128 d = i128{1} << s;
  const i128 m = n + d / 2;
  return m >= 0 ? m / d : -((-m + d - 1) / d);
}
i128 floor_div(i128 n, int s) {
  const i128 d = i128{1} << s;
  return n >= 0 ? n / d : -((-n + d - 1) / d);
}
// Any int32, small magnitudes as often as large ones.
std::int32_t random32(std::mt19937_64& rng) {
  return static_cast<std::int32_t>(static_cast<std::int64_t>(rng()) >> (32 + rng() % 32));
}

TEST(TypedProducts, ProductsAndRoundingAgainstExact) {
  std::mt19937_64 rng(14);
  for (int n = 0; n < 1'000'000; ++n) {
    const std::int32_t a = n < 16 ? (n & 1 ? INT32_MIN : INT32_MAX) : random32(rng);
    const std::int32_t b = n < 16 ? (n & 2 ? INT32_MIN : INT32_MAX) : random32(rng);
    const auto p = Rate::from_raw(a) * Pos::from_raw(b);
    ASSERT_EQ(i128{p.raw}, i128{a} * b);
    const i128 exact = round_up_ties(i128{a} * b, 40 - 14);
    ASSERT_EQ(i128{round_to<Vel>(p).raw}, exact) << a << " * " << b;
    ASSERT_EQ(i128{round_sat<Vel>(p).raw}, clamp32(exact)) << a << " * " << b;
    ASSERT_EQ(round_sat<Vel>(p).raw, sat32(mul_round<16 + 24 - 14>(a, b)));  // the expression it replaces
    // A 64-bit state times a 32-bit value: floor of the exact 96-bit product, then one rounding.
    const auto s = static_cast<std::int64_t>(rng()) >> (rng() % 40);
    const auto hi = mul_hi(Sigma::from_raw(s), Vel::from_raw(a));
    ASSERT_EQ(i128{hi.raw}, floor_div(i128{s} * a, 32)) << s << " * " << a;
    ASSERT_EQ(i128{round_to<Volt>(hi).raw}, round_up_ties(i128{s} * a, 70 + 14 - 27)) << s << " * " << a;
    const std::int32_t m = a < 0 ? (a == INT32_MIN ? INT32_MAX : -a) : a;
    ASSERT_EQ(i128{mul_hi_nonnegative(Acc64<40, V>::from_raw(s), Q32<31>::from_raw(m)).raw},
              floor_div(i128{s} * m, 32));
    ASSERT_EQ(i128{floor_to<Volt>(Q64<59, V>::from_raw(s)).raw}, floor_div(s, 32));
    const Acc64<27, V> w = Acc64<27, V>::from_raw(s);
    ASSERT_EQ(i128{narrow_sat<Volt>(w).raw}, clamp32(s));
    ASSERT_EQ(narrow_in_range<Volt>(Acc64<27, V>::from_raw(b)).raw, b);
    ASSERT_EQ((narrow_in_range<Q64<27, V>>(w).raw), s);
    const std::int32_t g = static_cast<std::int32_t>(rng() % ((1u << 30) + 1));  // a Gaussian in Q30
    ASSERT_EQ(i128{round_narrow32<Q32<14>>(Q32<30>::from_raw(g)).raw}, round_up_ties(g, 16)) << g;
    ASSERT_EQ(magnitude(Vel::from_raw(a)).raw, static_cast<std::uint32_t>(a < 0 ? -i128{a} : i128{a}));
    ASSERT_EQ(add_in_range(Pos::from_raw(a >> 1), Pos::from_raw(b >> 1)).raw, (a >> 1) + (b >> 1));
    const auto t = static_cast<std::int64_t>(rng());
    ASSERT_EQ(i128{add_sat_fast(Sigma::from_raw(t), Acc64<70, VsUm>::from_raw(s)).raw}, clamp64(i128{t} + s));
    ASSERT_EQ(i128{sub_sat_fast(Sigma::from_raw(t), Acc64<70, VsUm>::from_raw(s)).raw}, clamp64(i128{t} - s));
  }
  EXPECT_EQ(magnitude(Vel::min()).raw, 1u << 31);
  EXPECT_EQ(add_sat_fast(Sigma::max(), Acc64<70, VsUm>::from_raw(1)).raw, INT64_MAX);
  EXPECT_EQ(sub_sat_fast(Sigma::min(), Acc64<70, VsUm>::from_raw(1)).raw, INT64_MIN);
  EXPECT_EQ(sub_sat_fast(Acc64<70, VsUm>::from_raw(INT64_MIN), Acc64<70, VsUm>::from_raw(1)).raw, INT64_MIN);
  EXPECT_EQ(one<Q32<30>>().raw, 1 << 30);
}

// The typed gains are the ScaledGain / WideGain primitives on the raw values, against the general
// (exact, saturating) ScaledGain::apply.
TEST(TypedProducts, TypedGainsAreTheirPrimitives) {
  std::mt19937_64 rng(1414);
  for (int n = 0; n < 300'000; ++n) {
    ScaledGain sg;
    if (!make_scaled_gain((rng() >> 33) | 1u, static_cast<int>(rng() % 140) - 40, sg)) continue;
    Gain<Pos, Q64<59, V>> g;
    g = sg;
    WideGainOf<Sigma, Sigma> w;
    w = WideGain::from(sg);
    const std::int32_t v = random32(rng);
    ASSERT_EQ(apply(g, Pos::from_raw(v)).raw, sg.apply(v));
    ASSERT_EQ(apply(g, magnitude(Pos::from_raw(v))).raw, sg.apply(magnitude(Pos::from_raw(v)).raw));
    const auto s = static_cast<std::int64_t>(rng()) >> (rng() % 63);
    ASSERT_EQ(apply(w, Sigma::from_raw(s)).raw, sg.apply(s));
    Gain<Code16, Pos> adc;
    adc = sg;
    const std::int32_t code = static_cast<std::int32_t>(rng() % 65536) - 32768;
    ASSERT_EQ(apply_sat(adc, code).raw, saturate_to_int32(sg.apply(code)));
    Gain<Volt, Code16> dac;
    dac = sg;
    ASSERT_EQ(apply_sat(dac, Volt::from_raw(v)), saturate_to_int16(sg.apply(v)));
  }
}
}  // namespace

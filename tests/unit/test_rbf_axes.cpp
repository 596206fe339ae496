// The per-axis Gaussians (control/rbf_network.hpp) against a straightforward statement of their
// arithmetic, and the two identities the ARMv6-M assembly (control/rbf_axes_armv6m.S) relies on,
// exhaustively where the range allows. The assembly itself is compared with the C++ on the
// emulated cores (tests/target/rbf_axes_check.cpp).
#include <gtest/gtest.h>

#include <cstdint>
#include <random>

#include "control/rbf_network.hpp"
#include "fixed/exp.hpp"

namespace {
using namespace hddservo;
using control::detail::kFlushQ24;
__extension__ typedef __int128 i128;  // exact reference arithmetic, host only

// The Gaussian of d' as first written: |d'| >= 8 (2^27 in Q24) flushed, then y = round(d'^2 /
// 2^24) in 64 bits and exp2_neg_q24 with its own flush (y >= 31 in Q24).
std::int32_t gaussian_as_specified(std::int64_t d) {
  if (d >= (1 << 27) || d <= -(1 << 27)) return 0;
  const auto a = static_cast<std::uint64_t>(d < 0 ? -d : d);
  return fixed::exp2_neg_q24(static_cast<std::int32_t>((a * a + (1u << 23)) >> 24));
}

// d'_i = floor((x m + K_i) / 2^s) exactly (128 bits), then the Gaussian as specified.
std::int32_t axis_gaussian_as_specified(std::int32_t x, std::int32_t m, std::int32_t s, std::int64_t k) {
  const i128 t = static_cast<i128>(x) * m + k;
  const i128 d = t >> s;  // arithmetic shift: floor
  if (d >= (1 << 27) || d <= -(1 << 27)) return 0;
  return gaussian_as_specified(static_cast<std::int64_t>(d));
}

TEST(RbfAxes, GaussianOfDistanceMatchesSpecificationForEveryDistance) {
  // Every |d'| up to the flush threshold + a margin (every table index, weight and power of two
  // that occurs), then every 61st up to 8 + a margin (flushed by both).
  constexpr std::uint32_t kEnd = (1u << 27) + (1u << 20);
  std::uint32_t mismatches = 0, nonzero = 0, first_bad = 0;
  for (std::uint32_t a = 0; a < kEnd; a += a < kFlushQ24 + (1u << 16) ? 1 : 61) {
    const std::int32_t got = control::detail::gaussian_of_distance(a);
    if (got != gaussian_as_specified(a)) {
      if (mismatches++ == 0) first_bad = a;
    }
    nonzero += got != 0;
  }
  EXPECT_EQ(mismatches, 0u) << "first at a = " << first_bad;
  EXPECT_GT(nonzero, 1u << 25);   // up to |d'| ~ 2.9 the Gaussian is at least 2^-12: not rounded to 0
  EXPECT_LE(nonzero, kFlushQ24);  // nothing from the flush threshold on
  // The flush threshold is exact: kFlushQ24 - 1 still squares to y < 31 in Q24, kFlushQ24 does not.
  EXPECT_LT((std::uint64_t{kFlushQ24 - 1} * (kFlushQ24 - 1) + (1u << 23)) >> 24, std::uint64_t{31} << 24);
  EXPECT_GE((std::uint64_t{kFlushQ24} * kFlushQ24 + (1u << 23)) >> 24, std::uint64_t{31} << 24);
  EXPECT_EQ(control::detail::gaussian_of_distance(0), 1 << 30);
  EXPECT_EQ(control::detail::gaussian_of_distance(0xFFFFFFFFu), 0);
  EXPECT_EQ(control::detail::gaussian_of_distance(0x80000000u), 0);
}

// ARMv6-M: y = round(a^2 / 2^24) for a < kFlushQ24 from three 32-bit products,
// a = ah 2^16 + al: y = (ah^2 << 8) + ((ah al + (al^2 >> 17) + 64) >> 7).
TEST(RbfAxes, SquareFromHalvesIsExactBelowTheFlush) {
  std::uint32_t mismatches = 0, first_bad = 0;
  for (std::uint32_t a = 0; a < kFlushQ24; ++a) {
    const std::uint32_t ah = a >> 16, al = a & 0xFFFFu;
    const std::uint32_t y = ((ah * ah) << 8) + ((ah * al + ((al * al) >> 17) + 64) >> 7);
    const auto exact = static_cast<std::uint32_t>((std::uint64_t{a} * a + (1u << 23)) >> 24);
    if (y != exact && mismatches++ == 0) first_bad = a;
  }
  EXPECT_EQ(mismatches, 0u) << "first at a = " << first_bad;
}

// ARMv6-M: round(v / 2^n) = floor((v + 2^(n-1)) / 2^n) as (((2 v) >> n) + 1) >> 1 in uint32, for
// the interpolated table values v in (0, 2^30] and n in [0, 30].
TEST(RbfAxes, RoundingShiftByDoublingIsExact) {
  const auto check = [](std::uint32_t v, int n) {
    const std::uint32_t doubled = (((2 * v) >> n) + 1) >> 1;
    const auto direct = static_cast<std::uint32_t>((static_cast<std::int32_t>(v) + ((1 << n) >> 1)) >> n);
    return doubled == direct;
  };
  std::uint32_t mismatches = 0;
  for (int n = 0; n <= 30; ++n) {
    for (std::uint32_t v = 1; v <= (1u << 16); ++v) mismatches += !check(v, n);
    for (std::uint32_t v = (1u << 30) - (1u << 16); v <= (1u << 30); ++v) mismatches += !check(v, n);
  }
  std::mt19937_64 rng(7);
  for (int i = 0; i < 1000000; ++i) {
    const auto v = static_cast<std::uint32_t>(1 + rng() % (1u << 30));
    mismatches += !check(v, static_cast<int>(rng() % 31));
  }
  EXPECT_EQ(mismatches, 0u);
}

// The whole axis: random coefficients (every shift 1..60), coordinates and offsets placed so that
// d' lands near 0, near the flush threshold, near 2^27 and 2^31 or anywhere; the offsets obey the
// bound derive_loop_config checks (|K| < 2^62).
TEST(RbfAxes, EvaluateMatchesSpecification) {
  std::mt19937_64 rng(20261213);
  const auto pick_d = [&]() -> std::int64_t {
    const std::int64_t sign = (rng() & 1) ? -1 : 1;
    switch (rng() % 6) {
      case 0:
        return sign * static_cast<std::int64_t>(rng() % (1u << 24));  // |d'| < 1
      case 1:
        return sign * (std::int64_t{kFlushQ24} - 2 + static_cast<std::int64_t>(rng() % 4));
      case 2:
        return sign * ((std::int64_t{1} << 27) - 2 + static_cast<std::int64_t>(rng() % 4));
      case 3:
        return sign * ((std::int64_t{1} << 31) - 2 + static_cast<std::int64_t>(rng() % 4));
      case 4:
        return sign * static_cast<std::int64_t>(rng() % kFlushQ24);
      default:
        return static_cast<std::int64_t>(rng()) >> (rng() % 64);
    }
  };
  std::uint64_t cases = 0, nonzero = 0, mismatches = 0;
  for (int round = 0; round < 20000; ++round) {
    control::RbfConfig c;
    c.nx = static_cast<std::int32_t>(1 + rng() % control::kMaxNodesPerAxis);
    c.nv = static_cast<std::int32_t>(1 + rng() % control::kMaxNodesPerAxis);
    for (control::RbfAxis* axis : {&c.axis_x, &c.axis_v}) {
      axis->shift = 1 + round % 60;
      axis->mantissa = rng() % 8 == 0 ? 0 : static_cast<std::int32_t>((1u << 30) + rng() % (1u << 30));
    }
    const std::int32_t x = rng() % 8 == 0 ? (rng() & 1 ? INT32_MAX : INT32_MIN) : static_cast<std::int32_t>(rng());
    const std::int32_t v = rng() % 8 == 0 ? (rng() & 1 ? INT32_MAX : INT32_MIN) : static_cast<std::int32_t>(rng());
    for (auto [axis, value] : {std::pair{&c.axis_x, x}, std::pair{&c.axis_v, v}}) {
      for (auto& k : axis->offset) {
        // K = d 2^s - value m + r, r in [0, 2^s): d' = d exactly, if |K| stays below 2^62.
        const i128 p = static_cast<i128>(value) * axis->mantissa;
        const i128 r = static_cast<i128>(rng() & ((std::uint64_t{1} << axis->shift) - 1));
        const i128 want = static_cast<i128>(pick_d()) * (static_cast<i128>(1) << axis->shift) - p + r;
        const i128 limit = static_cast<i128>(1) << 62;
        k = (want < limit && want > -limit) ? static_cast<std::int64_t>(want) : static_cast<std::int64_t>(rng()) >> 2;
      }
    }
    control::RbfAxisOutputs gx{}, gv{};
    control::evaluate_rbf_axes(c, control::Position_um::from_raw(x), control::Velocity_um_s::from_raw(v), gx, gv);
    for (auto [axis, value, n, g] : {std::tuple{&c.axis_x, x, c.nx, &gx}, std::tuple{&c.axis_v, v, c.nv, &gv}}) {
      for (std::int32_t i = 0; i < n; ++i) {
        const auto ui = static_cast<std::size_t>(i);
        const std::int32_t want = axis_gaussian_as_specified(value, axis->mantissa, axis->shift, axis->offset[ui]);
        mismatches += (*g)[ui].raw != want;
        nonzero += want != 0;
        ++cases;
      }
    }
  }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_GT(nonzero, cases / 4);      // the comparison saw many evaluated Gaussians
  EXPECT_LT(nonzero, cases * 3 / 4);  // and many flushed ones
}

}  // namespace

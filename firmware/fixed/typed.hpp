// Typed arithmetic of the 10 kHz step: the format and the unit of every product are derived from
// the operand types, and every narrowing names its target and is checked at compile time.
//
//   const Velocity_um_s r = de + fixed::round_sat<Velocity_um_s>(c.lambda * e);
//
// c.lambda * e is an Acc64<16 + 24, 1/s um>; round_sat<Velocity_um_s> requires that the unit is
// the target's (um/s) and that the target format is 1..62 bits coarser (round_shift's range),
// then rounds and saturates. Change a format in control/signals.hpp and the shifts follow (or the build fails).
//
// Each helper is exactly one primitive of fixed/mul.hpp (smul, mulhi_64x32_signed, round_shift,
// apply32, apply_wide, ...) applied to the raw values, forced inline: the rounding, the saturation
// and the generated code are those of the raw expression it replaces.
#pragma once

#include <cstdint>
#include <type_traits>
#include <utility>

#include "fixed/mul.hpp"
#include "fixed/q.hpp"

namespace hddservo::fixed {

// A 64-bit intermediate in format F and unit D: an exact product of two Q32 values (|raw| <= 2^62),
// such a product rounded to a target format, or a sum of those. + and - do not saturate, like a
// MAC accumulator: the call site bounds its terms (and says how); UBSan checks them in the tests.
template <int F, class D = Dimensionless>
struct Acc64 {
  static constexpr int kFracBits = F;
  using Dimension = D;
  std::int64_t raw = 0;

  HDDSERVO_INLINE static constexpr Acc64 from_raw(std::int64_t r) { return Acc64{r}; }
  HDDSERVO_INLINE constexpr bool operator==(const Acc64&) const = default;
  HDDSERVO_INLINE constexpr auto operator<=>(const Acc64&) const = default;
};

// The 64-bit intermediate in the format and unit of Q (a Q32 or Q64 type).
template <class Q>
using WideOf = Acc64<Q::kFracBits, typename Q::Dimension>;

template <int F, class D>
HDDSERVO_INLINE constexpr Acc64<F, D> operator+(Acc64<F, D> a, Acc64<F, D> b) {
  return Acc64<F, D>{a.raw + b.raw};
}
template <int F, class D>
HDDSERVO_INLINE constexpr Acc64<F, D> operator-(Acc64<F, D> a, Acc64<F, D> b) {
  return Acc64<F, D>{a.raw - b.raw};
}
template <int F, class D>
HDDSERVO_INLINE constexpr Acc64<F, D> operator-(Acc64<F, D> a) {
  return Acc64<F, D>{-a.raw};
}
template <int F, class D>
HDDSERVO_INLINE constexpr Acc64<F, D>& operator+=(Acc64<F, D>& a, Acc64<F, D> b) {
  a.raw += b.raw;
  return a;
}
template <int F, class D>
HDDSERVO_INLINE constexpr Acc64<F, D>& operator-=(Acc64<F, D>& a, Acc64<F, D> b) {
  a.raw -= b.raw;
  return a;
}

// --- products --------------------------------------------------------------------------------

// The exact product (smul): format A + B, unit DA DB.
template <int A, class DA, int B, class DB>
HDDSERVO_INLINE constexpr Acc64<A + B, DimProduct<DA, DB>> operator*(Q32<A, DA> a, Q32<B, DB> b) {
  return Acc64<A + B, DimProduct<DA, DB>>{smul(a.raw, b.raw)};
}
template <class QA, class QB>
using Product = decltype(std::declval<QA>() * std::declval<QB>());

// floor(a b / 2^32) of a 64-bit state and a 32-bit value (mulhi_64x32_signed): the top of the
// exact 96-bit product, format A + B - 32, |raw| <= 2^62.
template <int A, class DA, int B, class DB>
HDDSERVO_INLINE constexpr Acc64<A + B - 32, DimProduct<DA, DB>> mul_hi(Q64<A, DA> a, Q32<B, DB> b) {
  return Acc64<A + B - 32, DimProduct<DA, DB>>{mulhi_64x32_signed(a.raw, b.raw)};
}
// The same for b >= 0 (mulhi_64x32, shorter): a 64-bit intermediate times a non-negative factor.
template <int A, class DA, int B, class DB>
HDDSERVO_INLINE constexpr Acc64<A + B - 32, DimProduct<DA, DB>> mul_hi_nonnegative(Acc64<A, DA> a, Q32<B, DB> b) {
  return Acc64<A + B - 32, DimProduct<DA, DB>>{mulhi_64x32(a.raw, b.raw)};
}

// --- explicit narrowing to a named target ----------------------------------------------------
//
// The checks are constraints rather than static_asserts in the bodies, so that the tests can
// show what does not compile (a wrong unit, a shift out of the primitive's range) with
// static_assert(!requires { ... }); the compiler's message names the concept that failed.

// To and V (Q32, Q64 or Acc64 types) have the same unit.
template <class To, class V>
concept SameUnit = std::is_same_v<typename To::Dimension, typename V::Dimension>;
// V is Lo to Hi bits finer than To (the right shift from V's format into To's).
template <class To, class V, int Lo, int Hi>
concept CoarserBy = V::kFracBits - To::kFracBits >= Lo&& V::kFracBits - To::kFracBits <= Hi;
// V is already in To's format and unit.
template <class To, class V>
concept SameFormat = std::is_same_v<V, WideOf<To>>;
template <class Q>
concept IsQ32 = std::is_same_v<decltype(Q::raw), std::int32_t>;

// round(v / 2^(F - To's format)), ties toward +inf (round_shift): into To's format, still 64-bit.
template <class To, int F, class D>
requires SameUnit<To, Acc64<F, D>> && CoarserBy < To, Acc64<F, D>,
1, 62 > HDDSERVO_INLINE constexpr WideOf<To> round_to(Acc64<F, D> v) {
  return WideOf<To>{round_shift<F - To::kFracBits>(v.raw)};
}

// floor(v / 2^(F - To's format)) of a 64-bit state (an arithmetic shift): into To's format.
template <class To, int F, class D>
requires SameUnit<To, Q64<F, D>> && CoarserBy < To, Q64<F, D>,
1, 63 > HDDSERVO_INLINE constexpr WideOf<To> floor_to(Q64<F, D> v) { return WideOf<To>{v.raw >> (F - To::kFracBits)}; }

// v saturated to the 32-bit To (saturate_to_int32); v must be in To's format and unit already.
template <class To, int F, class D>
requires IsQ32<To> && SameFormat<To, Acc64<F, D>> HDDSERVO_INLINE constexpr To narrow_sat(Acc64<F, D> v) {
  return To::from_raw(saturate_to_int32(v.raw));
}

// round_to, then narrow_sat: sat32(round_shift<F - To's format>(v)).
template <class To, int F, class D>
requires IsQ32<To> && SameUnit<To, Acc64<F, D>> && CoarserBy < To, Acc64<F, D>,
1, 62 > HDDSERVO_INLINE constexpr To round_sat(Acc64<F, D> v) { return narrow_sat<To>(round_to<To>(v)); }

// v as To without a range check (a truncating cast for a Q32 To): for values the call site has
// shown to fit (it says why). A Q64 To takes the value unchanged.
template <class To, int F, class D>
requires SameFormat<To, Acc64<F, D>> HDDSERVO_INLINE constexpr To narrow_in_range(Acc64<F, D> v) {
  if constexpr (IsQ32<To>) {
    return To::from_raw(static_cast<std::int32_t>(v.raw));
  } else {
    return To::from_raw(v.raw);
  }
}

// round(v / 2^(F - To's format)) within 32 bits, (raw + half) >> shift: raw + half must not
// overflow (v.raw <= INT32_MAX - half; the call site bounds it).
template <class To, int F, class D>
requires IsQ32<To> && SameUnit<To, Q32<F, D>> && CoarserBy < To, Q32<F, D>,
1, 30 > HDDSERVO_INLINE constexpr To round_narrow32(Q32<F, D> v) {
  constexpr int kShift = F - To::kFracBits;
  return To::from_raw((v.raw + (1 << (kShift - 1))) >> kShift);
}

// a + b without saturation, for sums the call site has shown to fit (a convex combination, a
// bounded offset): the saturating operator+ costs a test the range does not need.
template <int F, class D>
HDDSERVO_INLINE constexpr Q32<F, D> add_in_range(Q32<F, D> a, Q32<F, D> b) {
  return Q32<F, D>::from_raw(a.raw + b.raw);
}

// A Q32 value as a 64-bit intermediate of the same format and unit (exact), to add to products.
template <int F, class D>
HDDSERVO_INLINE constexpr Acc64<F, D> widen(Q32<F, D> v) {
  return Acc64<F, D>{v.raw};
}

// The mean (a + b) / 2, truncated toward zero: exact within 32 bits.
template <int F, class D>
HDDSERVO_INLINE constexpr Q32<F, D> mean_of(Q32<F, D> a, Q32<F, D> b) {
  return Q32<F, D>::from_raw(static_cast<std::int32_t>((std::int64_t{a.raw} + b.raw) / 2));
}

// min(v, hi), and v clamped to [-limit, limit] for limit >= 0 (so -limit cannot overflow), for
// Q32, Q64 and Acc64 values. Selected on the raw values: with a select between the structs (or
// their operator<=>) GCC -Os keeps the operands in memory and tests equality first.
template <class T>
HDDSERVO_INLINE constexpr T at_most(T v, T hi) {
  return T::from_raw(v.raw > hi.raw ? hi.raw : v.raw);
}
template <class T>
HDDSERVO_INLINE constexpr T clamp_symmetric(T v, T limit) {
  return T::from_raw(v.raw > limit.raw ? limit.raw : (v.raw < -limit.raw ? -limit.raw : v.raw));
}

// 1 in the format of Q.
template <class Q>
requires IsQ32<Q> &&(Q::kFracBits >= 0 && Q::kFracBits <= 30) HDDSERVO_INLINE constexpr Q one() {
  return Q::from_raw(std::int32_t{1} << Q::kFracBits);
}

// |v| as an unsigned 32-bit value (|INT32_MIN| = 2^31 fits), in v's format and unit.
template <class Q>
struct Magnitude {
  std::uint32_t raw = 0;
};
template <int F, class D>
HDDSERVO_INLINE constexpr Magnitude<Q32<F, D>> magnitude(Q32<F, D> v) {
  return Magnitude<Q32<F, D>>{static_cast<std::uint32_t>(v.raw < 0 ? -std::int64_t{v.raw} : std::int64_t{v.raw})};
}

// --- saturating 64-bit updates (add_sat_fast, sub_sat_fast) ----------------------------------

template <int F, class D>
HDDSERVO_INLINE constexpr Q64<F, D> add_sat_fast(Q64<F, D> a, Acc64<F, D> b) {
  return Q64<F, D>{add_sat_fast(a.raw, b.raw)};
}
template <int F, class D>
HDDSERVO_INLINE constexpr Q64<F, D> sub_sat_fast(Q64<F, D> a, Acc64<F, D> b) {
  return Q64<F, D>{sub_sat_fast(a.raw, b.raw)};
}
template <int F, class D>
HDDSERVO_INLINE constexpr Acc64<F, D> add_sat_fast(Acc64<F, D> a, Acc64<F, D> b) {
  return Acc64<F, D>{add_sat_fast(a.raw, b.raw)};
}
template <int F, class D>
HDDSERVO_INLINE constexpr Acc64<F, D> sub_sat_fast(Acc64<F, D> a, Acc64<F, D> b) {
  return Acc64<F, D>{sub_sat_fast(a.raw, b.raw)};
}

// --- commit-time coefficients with their input and output in the type ------------------------

// A 16-bit converter code (ADC in, DAC out): an integer, no format.
struct Code16 {};

// A ScaledGain that maps In into Out (formats and units in the types; the mantissa and shift that
// do it are formed at commit). Derived, not wrapped: the layout is ScaledGain's, and the commit
// code that fills a ScaledGain& fills it unchanged.
template <class In, class Out>
struct Gain : ScaledGain {
  using Input = In;
  using Output = Out;
  constexpr Gain& operator=(const ScaledGain& g) {
    ScaledGain::operator=(g);
    return *this;
  }
};

// The same for a WideGain (a coefficient on 64-bit values).
template <class In, class Out>
struct WideGainOf : WideGain {
  using Input = In;
  using Output = Out;
  constexpr WideGainOf& operator=(const WideGain& g) {
    WideGain::operator=(g);
    return *this;
  }
};

// round(v c) in Out's format, not saturated (apply32).
template <class In, class Out>
HDDSERVO_INLINE constexpr WideOf<Out> apply(const Gain<In, Out>& g, std::type_identity_t<In> v) {
  return WideOf<Out>{apply32(g, v.raw)};
}
// round(|v| c) (apply_u32).
template <class In, class Out>
HDDSERVO_INLINE constexpr WideOf<Out> apply(const Gain<In, Out>& g, Magnitude<In> v) {
  return WideOf<Out>{apply_u32(g, v.raw)};
}
// round(v c) for a 64-bit v (apply_wide), saturated to int64.
template <class In, class Out>
HDDSERVO_INLINE constexpr WideOf<Out> apply(const WideGainOf<In, Out>& g, std::type_identity_t<In> v) {
  return WideOf<Out>{apply_wide(g, v.raw)};
}
// A converter code in: sat(round(code c)) for |code| <= 2^15 (smul_16x32, apply_to_product).
template <class Out>
HDDSERVO_INLINE constexpr Out apply_sat(const Gain<Code16, Out>& g, std::int32_t code) {
  return Out::from_raw_sat(apply_to_product(g, smul_16x32(code, g.mantissa)));
}
// A converter code out: the int16 code of round(v c), saturated (apply32_sat16).
template <class In>
HDDSERVO_INLINE constexpr std::int16_t apply_sat(const Gain<In, Code16>& g, std::type_identity_t<In> v) {
  return apply32_sat16(g, v.raw);
}

}  // namespace hddservo::fixed

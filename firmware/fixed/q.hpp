// Q-format fixed-point arithmetic for the servo core.
//
// Q32<F> holds value = raw * 2^-F in an int32_t; Q64<F> the same in an int64_t. F may be negative
// (coarse, huge values such as sigma_m ~ 5e13) or larger than the word (tiny values such as
// m ~ 2.4e-8 V s^2/um). Every format is a distinct type, and so is every unit (the second
// parameter, a Dim: Q32<24, Dim<1, 0, 0, 0>> is a position in um, Q32<24> a dimensionless number);
// conversions are explicit; products use 64-bit intermediates; every narrowing rounds to nearest
// (ties away from zero) and saturates. The 10 kHz step's products (exact, formats and units
// derived by the type system) are in fixed/typed.hpp.
// Nothing here can overflow a signed integer (that would be undefined behaviour): each operation
// either proves its range statically or clamps before narrowing. UBSan checks this in the tests.
#pragma once

#include <compare>
#include <cstdint>
#include <limits>

// Helpers of the 10 kHz step are forced inline: GCC -Os otherwise outlines small templates such
// as Q32's operators (isra clones, a call and a return each, per use).
#if defined(__GNUC__)
#define HDDSERVO_INLINE [[gnu::always_inline]] inline
#else
#define HDDSERVO_INLINE inline
#endif

namespace hddservo::fixed {

inline constexpr std::int32_t kInt32Max = std::numeric_limits<std::int32_t>::max();
inline constexpr std::int32_t kInt32Min = std::numeric_limits<std::int32_t>::min();
inline constexpr std::int64_t kInt64Max = std::numeric_limits<std::int64_t>::max();
inline constexpr std::int64_t kInt64Min = std::numeric_limits<std::int64_t>::min();

// --- raw integer helpers -------------------------------------------------------------------------

// v fits int32 iff its high word is the sign extension of its low word; otherwise the sign of
// the high word picks the rail (kInt32Max ^ -1 = kInt32Min): one 32-bit compare instead of two
// 64-bit comparisons on 32-bit cores.
HDDSERVO_INLINE constexpr std::int32_t saturate_to_int32(std::int64_t v) {
  const auto lo = static_cast<std::int32_t>(v);
  const auto hi = static_cast<std::int32_t>(v >> 32);
  return hi == (lo >> 31) ? lo : (kInt32Max ^ (hi >> 31));
}

// The same for a 32-bit value into int16 (the DAC code).
HDDSERVO_INLINE constexpr std::int16_t saturate32_to_int16(std::int32_t v) {
  if (static_cast<std::int16_t>(v) == v) return static_cast<std::int16_t>(v);
  return static_cast<std::int16_t>(32767 ^ (v >> 31));
}

HDDSERVO_INLINE constexpr std::int16_t saturate_to_int16(std::int64_t v) {
  return saturate32_to_int16(saturate_to_int32(v));
}

// Saturating 64-bit add and subtract.
constexpr std::int64_t add_sat(std::int64_t a, std::int64_t b) {
  if (b > 0 && a > kInt64Max - b) return kInt64Max;
  if (b < 0 && a < kInt64Min - b) return kInt64Min;
  return a + b;
}
constexpr std::int64_t sub_sat(std::int64_t a, std::int64_t b) {
  if (b < 0 && a > kInt64Max + b) return kInt64Max;
  if (b > 0 && a < kInt64Min + b) return kInt64Min;
  return a - b;
}

// round(v / 2^shift), ties away from zero, for 0 <= shift <= 62. Never overflows.
constexpr std::int64_t shift_right_round(std::int64_t v, int shift) {
  if (shift <= 0) return v;
  const std::int64_t half = std::int64_t{1} << (shift - 1);
  // floor((v + half - [v < 0]) / 2^s): half up for v >= 0, half down (away from zero) for v < 0.
  if (v <= kInt64Max - half) return (v + half - (v < 0 ? 1 : 0)) >> shift;
  return (v >> shift) + 1;  // v within half an LSB of INT64_MAX: the sum would overflow
}

// v * 2^shift saturated to int64, for 0 <= shift <= 62.
constexpr std::int64_t shift_left_sat(std::int64_t v, int shift) {
  if (shift <= 0) return v;
  const std::int64_t limit = kInt64Max >> shift;
  if (v > limit) return kInt64Max;
  if (v < -limit - 1) return kInt64Min;
  return static_cast<std::int64_t>(static_cast<std::uint64_t>(v) << shift);
}

// round(v * 2^-shift) for any shift in [-62, 126]; saturates on the left, flushes to 0 on the right.
constexpr std::int64_t scale_pow2(std::int64_t v, int shift) {
  if (shift < 0) return shift_left_sat(v, -shift);
  if (shift > 62) {
    // |v| / 2^63 < 1: result is 0 except for the exact tie rounding of |v| >= 2^62 at shift 63.
    if (shift == 63) return (v >= (std::int64_t{1} << 62)) ? 1 : ((v <= -(std::int64_t{1} << 62)) ? -1 : 0);
    return 0;
  }
  return shift_right_round(v, shift);
}

// round(a * b / 2^shift) exactly (96-bit product), saturated to int64; shift in [0, 94].
// Ties (exactly half an LSB) round up, toward +inf: cheaper than away from zero on a 96-bit value.
// The workhorse of the adaptive laws: a is a wide state or product, b a 32-bit coefficient.
constexpr std::int64_t mul_shift_round_portable(std::int64_t a, std::int32_t b, int shift);

constexpr std::int64_t mul_shift_round(std::int64_t a, std::int32_t b, int shift) {
#if defined(__SIZEOF_INT128__)
  // Hosts with a 128-bit type: the same floor((a b + 2^(shift-1)) / 2^shift), in one multiply.
  // MCUs take the portable path; tests check both against exact arithmetic.
  __extension__ typedef __int128 wide;
  const wide p = static_cast<wide>(a) * b + (shift > 0 ? (static_cast<wide>(1) << (shift - 1)) : 0);
  const wide q = p >> shift;
  if (q > kInt64Max) return kInt64Max;
  if (q < kInt64Min) return kInt64Min;
  return static_cast<std::int64_t>(q);
#else
  return mul_shift_round_portable(a, b, shift);
#endif
}

constexpr std::int64_t mul_shift_round_portable(std::int64_t a, std::int32_t b, int shift) {
  // a = a_hi * 2^32 + a_lo with a_lo unsigned 32-bit.
  const std::int64_t a_hi = a >> 32;  // arithmetic shift: floor
  const std::int64_t a_lo = static_cast<std::int64_t>(static_cast<std::uint64_t>(a) & 0xFFFFFFFFu);
  const std::int64_t p_hi = a_hi * b;  // |.| <= 2^62
  const std::int64_t p_lo = a_lo * b;  // |.| <  2^63
  // a * b = p_hi * 2^32 + p_lo = H * 2^32 + L with 0 <= L < 2^32.
  const std::int64_t H = p_hi + (p_lo >> 32);
  const std::int64_t L = p_lo & 0xFFFFFFFF;
  if (shift >= 32) {
    // floor((H * 2^32 + L + 2^(shift-1)) / 2^shift); L only matters when shift == 32.
    const int s = shift - 32;
    if (s == 0) return add_sat(H, (L >= (std::int64_t{1} << 31)) ? 1 : 0);
    return add_sat(H, std::int64_t{1} << (s - 1)) >> s;
  }
  // shift < 32: H * 2^(32-shift) + round(L / 2^shift), saturated.
  const int up = 32 - shift;
  const std::int64_t limit = kInt64Max >> up;
  if (H > limit) return kInt64Max;
  if (H < -limit - 1) return kInt64Min;
  const std::int64_t high = static_cast<std::int64_t>(static_cast<std::uint64_t>(H) << up);
  const std::int64_t low = shift == 0 ? L : ((L + (std::int64_t{1} << (shift - 1))) >> shift);
  return add_sat(high, low);
}

// --- typed formats ----------------------------------------------------------------------------

// The unit of a value as exponents of the base units the firmware uses: um, s, V and turns (of
// a phase: Hz is turn/s, a rate such as lambda is 1/s). A tag only: it changes neither the layout
// nor the generated code, it makes quantities of different units distinct types, and the unit of
// a product is derived (DimProduct).
template <int Um, int S, int V, int Turn>
struct Dim {
  static constexpr int kUm = Um;
  static constexpr int kS = S;
  static constexpr int kV = V;
  static constexpr int kTurn = Turn;
};
using Dimensionless = Dim<0, 0, 0, 0>;
template <class A, class B>
using DimProduct = Dim<A::kUm + B::kUm, A::kS + B::kS, A::kV + B::kV, A::kTurn + B::kTurn>;

template <int F, class D = Dimensionless>
struct Q32 {
  static constexpr int kFracBits = F;
  using Dimension = D;
  std::int32_t raw = 0;

  HDDSERVO_INLINE static constexpr Q32 from_raw(std::int32_t r) { return Q32{r}; }
  HDDSERVO_INLINE static constexpr Q32 from_raw_sat(std::int64_t r) { return Q32{saturate_to_int32(r)}; }
  static constexpr Q32 max() { return Q32{kInt32Max}; }
  static constexpr Q32 min() { return Q32{kInt32Min}; }
  HDDSERVO_INLINE constexpr bool operator==(const Q32&) const = default;
  HDDSERVO_INLINE constexpr auto operator<=>(const Q32&) const = default;
};

template <int F, class D = Dimensionless>
struct Q64 {
  static constexpr int kFracBits = F;
  using Dimension = D;
  std::int64_t raw = 0;

  static constexpr Q64 from_raw(std::int64_t r) { return Q64{r}; }
  static constexpr Q64 max() { return Q64{kInt64Max}; }
  static constexpr Q64 min() { return Q64{kInt64Min}; }
  HDDSERVO_INLINE constexpr bool operator==(const Q64&) const = default;
  HDDSERVO_INLINE constexpr auto operator<=>(const Q64&) const = default;
};

// Explicit conversion between formats: round to nearest, saturate.
// The unit is kept.
template <int To, int From, class D>
constexpr Q32<To, D> to_q32(Q32<From, D> v) {
  return Q32<To, D>::from_raw_sat(scale_pow2(v.raw, From - To));
}
template <int To, int From, class D>
constexpr Q32<To, D> to_q32(Q64<From, D> v) {
  return Q32<To, D>::from_raw_sat(scale_pow2(v.raw, From - To));
}
template <int To, int From, class D>
constexpr Q64<To, D> to_q64(Q32<From, D> v) {
  return Q64<To, D>{scale_pow2(v.raw, From - To)};
}
template <int To, int From, class D>
constexpr Q64<To, D> to_q64(Q64<From, D> v) {
  return Q64<To, D>{scale_pow2(v.raw, From - To)};
}

// Saturating 32-bit add and subtract: the exact sum clamped to int32 (an overflowing sum has the
// sign of b). ARMv7E-M: QADD/QSUB do exactly this.
HDDSERVO_INLINE constexpr std::int32_t add_sat32(std::int32_t a, std::int32_t b) {
#if defined(__ARM_FEATURE_DSP)
  if (!__builtin_is_constant_evaluated()) {
    std::int32_t r;
    __asm__("qadd %0, %1, %2" : "=r"(r) : "r"(a), "r"(b));
    return r;
  }
#endif
#if defined(__ARM_ARCH_6M__)
  // GCC tests the overflow with logic operations; the V flag of ADDS needs only a branch. The
  // wrapped sum of an overflow has the wrong sign: the rail is (r >> 31) ^ 0x80000000.
  if (!__builtin_is_constant_evaluated()) {
    std::int32_t r, t;
    __asm__(
        ".syntax unified\n\t"
        "adds %0, %2, %3\n\t"
        "bvc 1f\n\t"
        "asrs %0, %0, #31\n\t"
        "movs %1, #1\n\t"
        "lsls %1, %1, #31\n\t"
        "eors %0, %0, %1\n"
        "1:\n\t"
        ".syntax divided"
        : "=&l"(r), "=&l"(t)
        : "l"(a), "l"(b)
        : "cc");
    return r;
  }
#endif
  std::int32_t r = 0;
  if (__builtin_add_overflow(a, b, &r)) return b > 0 ? kInt32Max : kInt32Min;
  return r;
}
HDDSERVO_INLINE constexpr std::int32_t sub_sat32(std::int32_t a, std::int32_t b) {
#if defined(__ARM_FEATURE_DSP)
  if (!__builtin_is_constant_evaluated()) {
    std::int32_t r;
    __asm__("qsub %0, %1, %2" : "=r"(r) : "r"(a), "r"(b));
    return r;
  }
#endif
#if defined(__ARM_ARCH_6M__)
  if (!__builtin_is_constant_evaluated()) {
    std::int32_t r, t;
    __asm__(
        ".syntax unified\n\t"
        "subs %0, %2, %3\n\t"
        "bvc 1f\n\t"
        "asrs %0, %0, #31\n\t"
        "movs %1, #1\n\t"
        "lsls %1, %1, #31\n\t"
        "eors %0, %0, %1\n"
        "1:\n\t"
        ".syntax divided"
        : "=&l"(r), "=&l"(t)
        : "l"(a), "l"(b)
        : "cc");
    return r;
  }
#endif
  std::int32_t r = 0;
  if (__builtin_sub_overflow(a, b, &r)) return b < 0 ? kInt32Max : kInt32Min;
  return r;
}

// Saturating add/sub/negate within one format.
template <int F, class D>
HDDSERVO_INLINE constexpr Q32<F, D> operator+(Q32<F, D> a, Q32<F, D> b) {
  return Q32<F, D>::from_raw(add_sat32(a.raw, b.raw));
}
template <int F, class D>
HDDSERVO_INLINE constexpr Q32<F, D> operator-(Q32<F, D> a, Q32<F, D> b) {
  return Q32<F, D>::from_raw(sub_sat32(a.raw, b.raw));
}
template <int F, class D>
HDDSERVO_INLINE constexpr Q32<F, D> operator-(Q32<F, D> a) {
  return Q32<F, D>::from_raw(a.raw == kInt32Min ? kInt32Max : -a.raw);
}
template <int F, class D>
constexpr Q64<F, D> operator+(Q64<F, D> a, Q64<F, D> b) {
  return Q64<F, D>{add_sat(a.raw, b.raw)};
}
template <int F, class D>
constexpr Q64<F, D> operator-(Q64<F, D> a, Q64<F, D> b) {
  return Q64<F, D>{sub_sat(a.raw, b.raw)};
}

template <int F, class D>
constexpr Q64<F, D> operator-(Q64<F, D> a) {
  return Q64<F, D>{a.raw == kInt64Min ? kInt64Max : -a.raw};
}

// Product of two 32-bit formats into a chosen format: exact 64-bit product, one rounding. The
// general (commit-time, test) form: any shift, saturating; the step's products are fixed/typed.hpp.
template <int To, int A, class DA, int B, class DB>
constexpr Q32<To, DimProduct<DA, DB>> mul(Q32<A, DA> a, Q32<B, DB> b) {
  return Q32<To, DimProduct<DA, DB>>::from_raw_sat(scale_pow2(std::int64_t{a.raw} * b.raw, A + B - To));
}
template <int To, int A, class DA, int B, class DB>
constexpr Q64<To, DimProduct<DA, DB>> mul_wide(Q32<A, DA> a, Q32<B, DB> b) {
  return Q64<To, DimProduct<DA, DB>>{scale_pow2(std::int64_t{a.raw} * b.raw, A + B - To)};
}
// Wide value times 32-bit value, exact 96-bit product, one rounding. Requires A + B - To in [0, 94].
template <int To, int A, class DA, int B, class DB>
constexpr Q64<To, DimProduct<DA, DB>> mul_wide(Q64<A, DA> a, Q32<B, DB> b) {
  static_assert(A + B - To >= 0 && A + B - To <= 94, "mul_wide: result format out of reach");
  return Q64<To, DimProduct<DA, DB>>{mul_shift_round(a.raw, b.raw, A + B - To)};
}

template <int F, class D>
HDDSERVO_INLINE constexpr Q32<F, D> clamp(Q32<F, D> v, Q32<F, D> lo, Q32<F, D> hi) {
  return v.raw < lo.raw ? lo : (hi.raw < v.raw ? hi : v);
}
template <int F, class D>
constexpr Q64<F, D> clamp(Q64<F, D> v, Q64<F, D> lo, Q64<F, D> hi) {
  return v < lo ? lo : (hi < v ? hi : v);
}
template <int F, class D>
constexpr Q32<F, D> abs_sat(Q32<F, D> v) {
  return v.raw < 0 ? -v : v;
}

// A positive run-time coefficient c = mantissa * 2^-shift, computed once at parameter commit
// (outside the 10 kHz step) so that a product with a Q value lands directly in the wanted format.
// This is how physical gains spanning 1e-14 .. 1e13 become one multiply and one shift per sample.
struct ScaledGain {
  std::int32_t mantissa = 0;  // 0 or in [2^30, 2^31) after normalisation
  std::int32_t shift = 0;     // in [-31, 94]; negative means the coefficient exceeds 2^31

  constexpr bool operator==(const ScaledGain&) const = default;
  // round(v * c) for a wide value, saturated.
  constexpr std::int64_t apply(std::int64_t v) const {
    if (shift >= 0) return mul_shift_round(v, mantissa, shift);
    return shift_left_sat(mul_shift_round(v, mantissa, 0), -shift);
  }
};

// Builds the ScaledGain closest to value = num * 2^-exp2 (num >= 0), normalised to a 31-bit
// mantissa. Returns false (and leaves out untouched) when the coefficient is out of reach
// (above 2^62 or below 2^-63): the caller rejects the parameter set.
[[nodiscard]] constexpr bool make_scaled_gain(std::uint64_t num, int exp2, ScaledGain& out) {
  if (num == 0) {
    out = ScaledGain{0, 0};
    return true;
  }
  // Normalise num into [2^30, 2^31) with rounding.
  int shift = exp2;
  while (num >= (std::uint64_t{1} << 31)) {
    const bool round_up = (num & 1u) != 0;
    num = (num >> 1) + (round_up ? 1u : 0u);
    --shift;
  }
  while (num < (std::uint64_t{1} << 30)) {
    num <<= 1;
    ++shift;
  }
  if (shift < -31 || shift > 94) return false;
  out = ScaledGain{static_cast<std::int32_t>(num), shift};
  return true;
}

// Product of two ScaledGains (used at commit time, e.g. T * k * sigma).
[[nodiscard]] constexpr bool multiply_gains(const ScaledGain& a, const ScaledGain& b, ScaledGain& out) {
  const std::uint64_t p = static_cast<std::uint64_t>(a.mantissa) * static_cast<std::uint64_t>(b.mantissa);
  return make_scaled_gain(p, a.shift + b.shift, out);
}

}  // namespace hddservo::fixed

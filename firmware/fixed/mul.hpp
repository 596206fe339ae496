// The arithmetic of the 10 kHz step: exact 32x32 -> 64 products, compile-time rounding shifts and
// small run-time shifts, written so that each compiles to short straight-line code on every core.
//
// Why a separate layer from q.hpp: q.hpp's general operations (any shift 0..94, saturation on
// every path) are what commit-time code and tests want, but with the shift a run-time argument
// they compile to long branchy sequences and libgcc calls (__aeabi_llsl/__aeabi_lasr for 64-bit
// variable shifts, __aeabi_lmul for every 64-bit product on ARMv6-M). docs/targets.md has the
// measured profile. Here:
//  - smul/umul: exact 32x32 -> 64 products. ARMv7-M: one SMULL/UMULL (SMLAL when accumulated).
//    ARMv6-M has only MULS (32x32 -> low 32 bits): the product is formed from 16-bit halves with
//    four MULS, inline, instead of a call to the 64x64 __aeabi_lmul. Both give the exact product,
//    so host and target results are identical by construction (and tested: test_fixed_point.cpp
//    checks the halves version against the native product on the host).
//  - every shift is either a template parameter (a constant shift) or documented to lie in
//    [1, 31] (two 32-bit shifts and an OR: no 64-bit variable shift anywhere in the step).
// Rounding in this file: round to nearest, ties toward +infinity (floor(x + 1/2)), the rounding of
// mul_shift_round; it is one add where ties away from zero needs a sign test as well.
// Nothing here can overflow: each function states the operand ranges it relies on.
#pragma once

#include <cstdint>

#include "fixed/q.hpp"

namespace hddservo::fixed {

// --- exact products ----------------------------------------------------------------------------

// a * b for any int32 a, b, by 16-bit halves (MULS only). |a_hi| <= 2^15, halves_lo < 2^16, so
// every partial product fits its 32-bit type; the sum is formed in uint64 (wraps = exact mod 2^64).
HDDSERVO_INLINE constexpr std::int64_t smul_by_halves(std::int32_t a, std::int32_t b) {
  const std::int32_t ah = a >> 16;
  const std::int32_t bh = b >> 16;
  const auto al = static_cast<std::uint32_t>(a) & 0xFFFFu;
  const auto bl = static_cast<std::uint32_t>(b) & 0xFFFFu;
  const std::uint32_t ll = al * bl;                            // < 2^32
  const std::int32_t hh = ah * bh;                             // |.| <= 2^30
  const std::int32_t m1 = ah * static_cast<std::int32_t>(bl);  // |.| < 2^31
  const std::int32_t m2 = static_cast<std::int32_t>(al) * bh;  // |.| < 2^31
  std::uint64_t r = (static_cast<std::uint64_t>(static_cast<std::uint32_t>(hh)) << 32) | ll;
  r += static_cast<std::uint64_t>(static_cast<std::int64_t>(m1)) << 16;
  r += static_cast<std::uint64_t>(static_cast<std::int64_t>(m2)) << 16;
  return static_cast<std::int64_t>(r);
}

HDDSERVO_INLINE constexpr std::uint64_t umul_by_halves(std::uint32_t a, std::uint32_t b) {
  const std::uint32_t ah = a >> 16, al = a & 0xFFFFu, bh = b >> 16, bl = b & 0xFFFFu;
  std::uint64_t r = (static_cast<std::uint64_t>(ah * bh) << 32) | (al * bl);
  r += static_cast<std::uint64_t>(ah * bl) << 16;
  r += static_cast<std::uint64_t>(al * bh) << 16;
  return r;
}

// floor(a * b / 2^32) for unsigned a, b: the high word of the product.
HDDSERVO_INLINE constexpr std::uint32_t umulhi_by_halves(std::uint32_t a, std::uint32_t b) {
  return static_cast<std::uint32_t>(umul_by_halves(a, b) >> 32);
}

// ARMv7-M: GCC 12 often loses track of a 64-bit operand being a sign-extended 32-bit one (e.g.
// int32(w >> 32)) and emits a 64x64 multiply; the SMULL/SMLAL/UMULL/UMLAL forms are
// written out. They compute exactly the C expression next to them (the host runs that).
#if defined(__ARM_ARCH_7EM__) || defined(__ARM_ARCH_7M__)
#define HDDSERVO_ARM_LONG_MUL 1
#endif

namespace detail {
HDDSERVO_INLINE constexpr std::int64_t join(std::uint32_t lo, std::uint32_t hi) {
  return static_cast<std::int64_t>((static_cast<std::uint64_t>(hi) << 32) | lo);
}
}  // namespace detail

#if defined(__ARM_ARCH_6M__)
// ARMv6-M: smul_by_halves / umul_by_halves as straight-line MULS sequences (GCC 12 -Os spills
// the halves of the C forms; docs/targets.md has the counts).
namespace detail {
HDDSERVO_INLINE std::int64_t smul_v6m(std::int32_t a, std::int32_t b) {
  std::uint32_t lo, hi, t0, t1, t2;
  __asm__(
      ".syntax unified\n\t"        // GCC brackets Thumb-1 inline asm with .syntax divided
      "uxth %[t0], %[a]\n\t"       // al
      "asrs %[t1], %[a], #16\n\t"  // ah
      "uxth %[t2], %[b]\n\t"       // bl
      "asrs %[hi], %[b], #16\n\t"  // bh
      "movs %[lo], %[t0]\n\t"
      "muls %[lo], %[t2]\n\t"  // al bl
      "muls %[t0], %[hi]\n\t"  // al bh
      "muls %[t2], %[t1]\n\t"  // ah bl
      "muls %[hi], %[t1]\n\t"  // ah bh
      "lsls %[t1], %[t0], #16\n\t"
      "asrs %[t0], %[t0], #16\n\t"
      "adds %[lo], %[lo], %[t1]\n\t"
      "adcs %[hi], %[hi], %[t0]\n\t"
      "lsls %[t1], %[t2], #16\n\t"
      "asrs %[t2], %[t2], #16\n\t"
      "adds %[lo], %[lo], %[t1]\n\t"
      "adcs %[hi], %[hi], %[t2]\n\t"
      ".syntax divided"
      : [lo] "=&l"(lo), [hi] "=&l"(hi), [t0] "=&l"(t0), [t1] "=&l"(t1), [t2] "=&l"(t2)
      : [a] "l"(a), [b] "l"(b)
      : "cc");
  return static_cast<std::int64_t>((static_cast<std::uint64_t>(hi) << 32) | lo);
}

HDDSERVO_INLINE std::uint64_t umul_v6m(std::uint32_t a, std::uint32_t b) {
  std::uint32_t lo, hi, t0, t1, t2;
  __asm__(
      ".syntax unified\n\t"
      "uxth %[t0], %[a]\n\t"       // al
      "lsrs %[t1], %[a], #16\n\t"  // ah
      "uxth %[t2], %[b]\n\t"       // bl
      "lsrs %[hi], %[b], #16\n\t"  // bh
      "movs %[lo], %[t0]\n\t"
      "muls %[lo], %[t2]\n\t"         // al bl
      "muls %[t0], %[hi]\n\t"         // al bh
      "muls %[t2], %[t1]\n\t"         // ah bl
      "muls %[hi], %[t1]\n\t"         // ah bh
      "adds %[t0], %[t0], %[t2]\n\t"  // al bh + ah bl: 33 bits, C = bit 32
      "movs %[t2], #0\n\t"            // (MOVS #imm keeps C)
      "adcs %[t2], %[t2], %[t2]\n\t"  // t2 = C
      "lsls %[t2], %[t2], #16\n\t"
      "lsls %[t1], %[t0], #16\n\t"
      "lsrs %[t0], %[t0], #16\n\t"
      "adds %[t0], %[t0], %[t2]\n\t"  // the 33-bit middle sum >> 16
      "adds %[lo], %[lo], %[t1]\n\t"
      "adcs %[hi], %[hi], %[t0]\n\t"
      ".syntax divided"
      : [lo] "=&l"(lo), [hi] "=&l"(hi), [t0] "=&l"(t0), [t1] "=&l"(t1), [t2] "=&l"(t2)
      : [a] "l"(a), [b] "l"(b)
      : "cc");
  return (static_cast<std::uint64_t>(hi) << 32) | lo;
}
}  // namespace detail
#endif

HDDSERVO_INLINE constexpr std::int64_t smul(std::int32_t a, std::int32_t b) {
#if defined(__ARM_ARCH_6M__)
  if (__builtin_is_constant_evaluated()) return smul_by_halves(a, b);
  return detail::smul_v6m(a, b);
#elif defined(HDDSERVO_ARM_LONG_MUL)
  if (__builtin_is_constant_evaluated()) return std::int64_t{a} * b;
  std::uint32_t lo, hi;
  __asm__("smull %0, %1, %2, %3" : "=&r"(lo), "=&r"(hi) : "r"(a), "r"(b));
  return detail::join(lo, hi);
#else
  return std::int64_t{a} * b;
#endif
}

// acc + a * b (SMLAL); the sum must not overflow (callers bound it).
HDDSERVO_INLINE constexpr std::int64_t smlal(std::int64_t acc, std::int32_t a, std::int32_t b) {
#if defined(HDDSERVO_ARM_LONG_MUL)
  if (__builtin_is_constant_evaluated()) return acc + std::int64_t{a} * b;
  auto lo = static_cast<std::uint32_t>(acc);
  auto hi = static_cast<std::uint32_t>(static_cast<std::uint64_t>(acc) >> 32);
  __asm__("smlal %0, %1, %2, %3" : "+r"(lo), "+r"(hi) : "r"(a), "r"(b));
  return detail::join(lo, hi);
#else
  return acc + smul(a, b);
#endif
}

HDDSERVO_INLINE constexpr std::uint64_t umul(std::uint32_t a, std::uint32_t b) {
#if defined(__ARM_ARCH_6M__)
  if (__builtin_is_constant_evaluated()) return umul_by_halves(a, b);
  return detail::umul_v6m(a, b);
#elif defined(HDDSERVO_ARM_LONG_MUL)
  if (__builtin_is_constant_evaluated()) return std::uint64_t{a} * b;
  std::uint32_t lo, hi;
  __asm__("umull %0, %1, %2, %3" : "=&r"(lo), "=&r"(hi) : "r"(a), "r"(b));
  return static_cast<std::uint64_t>(detail::join(lo, hi));
#else
  return std::uint64_t{a} * b;
#endif
}

// acc + a * b, unsigned (UMLAL); the sum must stay below 2^64.
HDDSERVO_INLINE constexpr std::uint64_t umlal(std::uint64_t acc, std::uint32_t a, std::uint32_t b) {
#if defined(HDDSERVO_ARM_LONG_MUL)
  if (__builtin_is_constant_evaluated()) return acc + std::uint64_t{a} * b;
  auto lo = static_cast<std::uint32_t>(acc);
  auto hi = static_cast<std::uint32_t>(acc >> 32);
  __asm__("umlal %0, %1, %2, %3" : "+r"(lo), "+r"(hi) : "r"(a), "r"(b));
  return static_cast<std::uint64_t>(detail::join(lo, hi));
#else
  return acc + umul(a, b);
#endif
}

HDDSERVO_INLINE constexpr std::uint32_t umulhi(std::uint32_t a, std::uint32_t b) {
  return static_cast<std::uint32_t>(umul(a, b) >> 32);
}

HDDSERVO_INLINE constexpr std::int64_t shr_small(std::int64_t v, int s);

// floor(v * m / 2^32) for a 64-bit v and a non-negative 32-bit m (a mantissa): exact, |result| <
// 2^62. v = v_hi 2^32 + v_lo (v_lo unsigned): v m / 2^32 = v_hi m + v_lo m / 2^32.
HDDSERVO_INLINE constexpr std::int64_t mulhi_64x32(std::int64_t v, std::int32_t m) {
  return smlal(static_cast<std::int64_t>(umulhi(static_cast<std::uint32_t>(v), static_cast<std::uint32_t>(m))),
               static_cast<std::int32_t>(v >> 32), m);
}

// floor((v m / 2^32 + 2^(s-1)) / 2^s) for a non-negative mantissa m < 2^31 and s in [1, 31]:
// round(v m 2^-(32+s)) exactly. The low word's contribution floor(v_lo m / 2^32) < 2^31 and the
// half 2^(s-1) <= 2^30 are added in 32 bits (no carry), then SMLAL adds v_hi m.
HDDSERVO_INLINE constexpr std::int64_t round_mulhi_64x32(std::int64_t v, std::int32_t m, int s) {
  const std::uint32_t low = umulhi(static_cast<std::uint32_t>(v), static_cast<std::uint32_t>(m)) + (1u << (s - 1));
  return shr_small(smlal(static_cast<std::int64_t>(low), static_cast<std::int32_t>(v >> 32), m), s);
}

// floor(v * b / 2^32) for a 64-bit v and any int32 b: exact. v_lo * b with b signed is
// v_lo * (b mod 2^32) - [b < 0] v_lo 2^32, so the high word loses v_lo when b < 0.
HDDSERVO_INLINE constexpr std::int64_t mulhi_64x32_signed(std::int64_t v, std::int32_t b) {
  const auto lo = static_cast<std::uint32_t>(v);
  const std::int64_t hi_part = smul(static_cast<std::int32_t>(v >> 32), b);
  const std::int64_t lo_part = static_cast<std::int64_t>(umulhi(lo, static_cast<std::uint32_t>(b)));
  const std::int64_t correction = b < 0 ? static_cast<std::int64_t>(lo) : 0;
  return hi_part + lo_part - correction;
}

// --- rounding shifts ---------------------------------------------------------------------------

// floor((v + 2^(S-1)) / 2^S) for a compile-time S in [1, 62]; v + 2^(S-1) must not overflow
// (callers pass products of 32-bit values, |v| <= 2^62).
template <int S>
HDDSERVO_INLINE constexpr std::int64_t round_shift(std::int64_t v) {
  static_assert(S >= 1 && S <= 62);
  return (v + (std::int64_t{1} << (S - 1))) >> S;
}

// round(a * b / 2^S), ties toward +inf: one product and one constant rounding shift.
template <int S>
HDDSERVO_INLINE constexpr std::int64_t mul_round(std::int32_t a, std::int32_t b) {
  return round_shift<S>(smul(a, b));
}

// v >> s (floor) for a run-time s in [1, 31]: two 32-bit shifts and an OR, no 64-bit shift helper.
HDDSERVO_INLINE constexpr std::int64_t shr_small(std::int64_t v, int s) {
#if defined(__x86_64__) || defined(__aarch64__)
  return v >> s;  // 64-bit hosts: the same floor shift, native (the simulator's hot loop)
#endif
  const auto lo = static_cast<std::uint32_t>(v);
  const auto hi = static_cast<std::int32_t>(v >> 32);
  const std::uint32_t rlo = (lo >> s) | (static_cast<std::uint32_t>(hi) << (32 - s));
  const std::int32_t rhi = hi >> s;
  return static_cast<std::int64_t>((static_cast<std::uint64_t>(static_cast<std::uint32_t>(rhi)) << 32) | rlo);
}

// floor((v + 2^(s-1)) / 2^s), s in [1, 31]; v + 2^30 must not overflow. The half is formed with
// a 32-bit shift (a 64-bit one by a run-time amount is a libgcc call on ARMv6-M).
HDDSERVO_INLINE constexpr std::int64_t round_shr_small(std::int64_t v, int s) {
  return shr_small(v + static_cast<std::int64_t>(std::uint32_t{1} << (s - 1)), s);
}

// floor((p + 2^(s-1)) / 2^s) for s in [32, 62] and |p| < 2^62, in 32-bit operations: with
// q = floor(p / 2^31) (an int32 for |p| < 2^62) and k = s - 31 in [1, 31], it is
// floor((q + 2^(k-1)) / 2^k) = (q >> k) + bit k-1 of q (2^(s-1) is a multiple of 2^31).
HDDSERVO_INLINE constexpr std::int32_t round_shr_high(std::int64_t p, int s) {
  const auto lo = static_cast<std::uint32_t>(p);
  const auto hi = static_cast<std::uint32_t>(static_cast<std::uint64_t>(p) >> 32);
  const auto q = static_cast<std::int32_t>((hi << 1) | (lo >> 31));
  const int k = s - 31;
  return (q >> k) + ((q >> (k - 1)) & 1);
}

// Saturating 64-bit add, branch-light: the overflow flag of one 64-bit add.
// a + b saturated at INT64_MAX, for b >= 0 (increments that only push up).
HDDSERVO_INLINE constexpr std::int64_t add_sat_up(std::int64_t a, std::int64_t b) {
#if defined(HDDSERVO_ARM_LONG_MUL)
  if (!__builtin_is_constant_evaluated()) {  // ADDS/ADCS, then INT64_MAX on signed overflow (V)
    auto lo = static_cast<std::uint32_t>(a);
    auto hi = static_cast<std::uint32_t>(static_cast<std::uint64_t>(a) >> 32);
    __asm__("adds %0, %0, %2\n\tadcs %1, %1, %3\n\titt vs\n\tmovvs %0, #-1\n\tmvnvs %1, #0x80000000"
            : "+r"(lo), "+r"(hi)
            : "r"(static_cast<std::uint32_t>(b)), "r"(static_cast<std::uint32_t>(static_cast<std::uint64_t>(b) >> 32))
            : "cc");
    return detail::join(lo, hi);
  }
#endif
  std::int64_t r = 0;
  if (__builtin_add_overflow(a, b, &r)) return INT64_MAX;
  return r;
}

// round(v * c) for an unsigned 32-bit v (|r| up to 2^31): exactly ScaledGain::apply(v).
HDDSERVO_INLINE constexpr std::int64_t apply_u32(const ScaledGain& g, std::uint32_t v);

HDDSERVO_INLINE constexpr std::int64_t add_sat_fast(std::int64_t a, std::int64_t b) {
  std::int64_t r = 0;
  if (__builtin_add_overflow(a, b, &r)) return b > 0 ? INT64_MAX : INT64_MIN;
  return r;
}
HDDSERVO_INLINE constexpr std::int64_t sub_sat_fast(std::int64_t a, std::int64_t b) {
  std::int64_t r = 0;
  if (__builtin_sub_overflow(a, b, &r)) return b < 0 ? INT64_MAX : INT64_MIN;
  return r;
}

HDDSERVO_INLINE constexpr std::int32_t sat32(std::int64_t v) { return saturate_to_int32(v); }

// The number of significant bits of x (0 for 0), by a five-step binary search: ARMv6-M has no
// CLZ (GCC would call libgcc's __clzsi2). Compiled everywhere so the host tests it.
HDDSERVO_INLINE constexpr int bit_length_by_search(std::uint32_t x) {
  int n = 0;
  if (x >= (1u << 16)) {
    x >>= 16;
    n += 16;
  }
  if (x >= (1u << 8)) {
    x >>= 8;
    n += 8;
  }
  if (x >= (1u << 4)) {
    x >>= 4;
    n += 4;
  }
  if (x >= (1u << 2)) {
    x >>= 2;
    n += 2;
  }
  if (x >= (1u << 1)) {
    x >>= 1;
    n += 1;
  }
  return n + static_cast<int>(x);
}
// 32 - clz(x): CLZ where the core has it.
HDDSERVO_INLINE constexpr int bit_length(std::uint32_t x) {
#if defined(__ARM_ARCH_6M__)
  return bit_length_by_search(x);
#else
  return x == 0 ? 0 : 32 - __builtin_clz(x);
#endif
}

// --- coefficients formed at commit (ScaledGain: mantissa in [2^30, 2^31) or 0, any shift) -----

// round(v * c) for a 32-bit v: exactly ScaledGain::apply(v) (same value, same saturation), with
// one 32x32 product and a shift chosen by a branch on the commit-time shift (predictable).
// The rounding of apply32 given the product p = v * mantissa (|p| < 2^62).
HDDSERVO_INLINE constexpr std::int64_t apply_to_product(const ScaledGain& g, std::int64_t p) {
  const int s = g.shift;
  if (s >= 32) {
    if (s >= 63) return 0;  // |p| < 2^62 <= 2^(s-1): floor((p + 2^(s-1)) / 2^s) = 0
    return round_shr_high(p, s);
  }
  if (s >= 1) return round_shr_small(p, s);
  if (s == 0) return p;
  return shift_left_sat(p, -s);
}

HDDSERVO_INLINE constexpr std::int64_t apply32(const ScaledGain& g, std::int32_t v) {
  return apply_to_product(g, smul(v, g.mantissa));
}

// saturate_to_int16(apply32(g, v)): the same value; the usual shift >= 32 path (a DAC scaling)
// has a 32-bit result, saturated without the 64-bit test.
HDDSERVO_INLINE constexpr std::int16_t apply32_sat16(const ScaledGain& g, std::int32_t v) {
  const std::int64_t p = smul(v, g.mantissa);
  if (g.shift >= 32 && g.shift < 63) return saturate32_to_int16(round_shr_high(p, g.shift));
  return saturate_to_int16(apply_to_product(g, p));
}

// a * b for |a| <= 2^15 (a 16-bit converter code) and any int32 b, exact: with b = 2^16 b_h + b_l,
// |a b_h| <= 2^30 and |a b_l| < 2^31 both fit int32. ARMv6-M: two partial products instead of four.
HDDSERVO_INLINE constexpr std::int64_t smul_16x32(std::int32_t a, std::int32_t b) {
#if defined(__ARM_ARCH_6M__)
  const std::int32_t high = a * (b >> 16);
  const std::int32_t low = a * static_cast<std::int32_t>(static_cast<std::uint32_t>(b) & 0xFFFFu);
  return static_cast<std::int64_t>(static_cast<std::uint64_t>(static_cast<std::int64_t>(high)) << 16) + low;
#else
  return smul(a, b);
#endif
}

HDDSERVO_INLINE constexpr std::int64_t apply_u32(const ScaledGain& g, std::uint32_t v) {
  const auto p = static_cast<std::int64_t>(umul(v, static_cast<std::uint32_t>(g.mantissa)));  // < 2^62
  const int s = g.shift;
  if (s >= 32) {
    if (s >= 63) return 0;
    return round_shr_high(p, s);
  }
  if (s >= 1) return round_shr_small(p, s);
  if (s == 0) return p;
  return shift_left_sat(p, -s);
}

// A ScaledGain applied to 64-bit values (adaptive states, products of two signals). The fast form
// is c = mantissa * 2^-(32 + shift_hi) with shift_hi in [1, 31]:
//   round(v c) = floor((v c 2^32 + 2^(shift_hi - 1)) / 2^shift_hi),  v c 2^32 = floor(v m / 2^32)
// which is exactly mul_shift_round(v, m, 32 + shift_hi) (the bits below 2^32 cannot carry into
// the result when shift_hi >= 1), without saturation (|result| < 2^61). Coefficients outside
// that range take the second form below (shift in [1, 31]) or the general exact path (shift <= 0,
// 32 or >= 64: c >= 2^30, c in [2^-2, 2^-1) or c < 2^-63).
// A second fast form covers c in [2^-2, 2^30) (shift in [1, 31], e.g. T k_m into m^'s Q83), where
// the result can exceed int64 and saturates: with v m = H 2^32 + L (H = floor(v m / 2^32), the
// low word L = (v_lo m) mod 2^32),
//   round(v c) = H 2^(32 - s) + floor((L + 2^(s-1)) / 2^s),  saturated,
// exactly mul_shift_round's shift < 32 branch, with 32-bit shifts only.
struct WideGain {
  ScaledGain gain;
  std::int32_t shift_hi = 0;  // gain.shift - 32 if in [1, 31], else 0
  std::int32_t shift_lo = 0;  // gain.shift if in [1, 31] (and shift_hi == 0), else 0; both 0: general path

  static constexpr WideGain from(const ScaledGain& g) {
    WideGain w{g, 0, 0};
    if (g.mantissa == 0) w.shift_hi = 1;  // c = 0: the fast path gives 0
    if (g.mantissa != 0 && g.shift >= 33 && g.shift <= 63) w.shift_hi = g.shift - 32;
    if (g.mantissa != 0 && g.shift >= 1 && g.shift <= 31) w.shift_lo = g.shift;
    return w;
  }
  constexpr bool operator==(const WideGain&) const = default;
};

// round(v m 2^-s) saturated, m in [0, 2^31), s in [1, 31] (see WideGain).
HDDSERVO_INLINE constexpr std::int64_t round_mul_64x32_sat(std::int64_t v, std::int32_t m, int s) {
  const std::uint64_t p = umul(static_cast<std::uint32_t>(v), static_cast<std::uint32_t>(m));
  const auto low_word = static_cast<std::uint32_t>(p);
  const std::int64_t h =
      smlal(static_cast<std::int64_t>(p >> 32), static_cast<std::int32_t>(v >> 32), m);  // |h| < 2^62
  const int up = 32 - s;
  // h > INT64_MAX >> up, h < ~(INT64_MAX >> up), compared on the high word: the limit's low word
  // is all ones (its complement's all zeros), so only the high words decide.
  const auto h_top = static_cast<std::int32_t>(h >> 32);
  const std::int32_t limit_hi = INT32_MAX >> up;
  if (h_top > limit_hi) return INT64_MAX;
  if (h_top < ~limit_hi) return INT64_MIN;
  // h << up with 32-bit shifts (up in [1, 31]); no overflow after the limit check.
  const auto h_lo = static_cast<std::uint32_t>(h);
  const auto h_hi = static_cast<std::uint32_t>(static_cast<std::uint64_t>(h) >> 32);
  const std::uint32_t r_hi = (h_hi << up) | (h_lo >> s);
  const std::uint32_t r_lo = h_lo << up;
  const std::uint32_t low = (low_word >> s) + ((low_word >> (s - 1)) & 1u);  // floor((L + 2^(s-1)) / 2^s) <= 2^(32-s)
  return add_sat_up(detail::join(r_lo, r_hi), low);
}

HDDSERVO_INLINE constexpr std::int64_t apply_wide(const WideGain& w, std::int64_t v) {
  if (w.shift_hi > 0) return round_mulhi_64x32(v, w.gain.mantissa, w.shift_hi);
  if (w.shift_lo > 0) return round_mul_64x32_sat(v, w.gain.mantissa, w.shift_lo);
  return w.gain.apply(v);
}

}  // namespace hddservo::fixed

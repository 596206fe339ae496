// exp(-q) for q >= 0 in fixed point: range reduction to a power of two and a table.
//
//   exp(-q) = 2^-(q log2 e) = 2^-n * 2^-f,  n integer, f in [0, 1)
//
// 2^-f comes from a 257-entry Q30 table with linear interpolation (worst-case error 9.2e-7
// relative, from the curvature (ln 2)^2 h^2 / 8 with h = 1/256), 2^-n is a rounding shift.
// The table is built at compile time with integer arithmetic only. Fixed cost, no branches
// that depend on data except the flush to zero for q > 21 (exp(-21) < 2^-30).
#pragma once

#include <array>
#include <cstdint>

#include "fixed/decimal.hpp"
#include "fixed/mul.hpp"
#include "fixed/q.hpp"

namespace hddservo::fixed {

using Unit30 = Q32<30>;  // dimensionless values in [0, 2): Gaussian outputs, table entries
using Arg24 = Q32<24>;   // dimensionless arguments up to 128

namespace detail {
inline constexpr int kExpTableBits = 8;
inline constexpr int kExpTableSize = (1 << kExpTableBits) + 1;

// exp(-y) for 0 <= y <= ln 2, y in Q31, by its Taylor series in Q31 (terms shrink below 1 LSB by n = 16).
consteval std::int64_t exp_neg_taylor_q31(std::int64_t y_q31) {
  std::int64_t sum = std::int64_t{1} << 31;
  std::int64_t term = std::int64_t{1} << 31;
  for (int n = 1; n <= 20; ++n) {
    term = shift_right_round(term * y_q31, 31) / n;
    sum += (n % 2 == 1) ? -term : term;
  }
  return sum;
}

consteval std::array<std::int32_t, kExpTableSize> make_exp2_neg_table() {
  std::array<std::int32_t, kExpTableSize> table{};
  constexpr std::int64_t ln2_q40 = decimal_to_raw(0.693147180559945309417232_dec, 40);
  for (int i = 0; i < kExpTableSize; ++i) {
    const std::int64_t y_q31 = shift_right_round(ln2_q40 * i, 40 - 31 + kExpTableBits);  // ln2 * i / 256
    table[static_cast<unsigned>(i)] = static_cast<std::int32_t>(shift_right_round(exp_neg_taylor_q31(y_q31), 1));
  }
  return table;
}
}  // namespace detail

// 2^(-i/256) in Q30, i = 0..256.
inline constexpr std::array<std::int32_t, detail::kExpTableSize> kExp2NegTableQ30 = detail::make_exp2_neg_table();

// 2^-y in Q30 for y >= 0 in Q24 (y < 2^31): the core of exp_neg and of the RBF Gaussians.
// y = n + f: n = y >> 24, f = 8 table bits + 16 weight bits. The interpolation
// round((T[i+1] - T[i]) w / 2^16) needs a 38-bit product (|T[i+1] - T[i]| < 2^22, w < 2^16);
// with w = 256 w_h + w_l it is floor((A + floor(B / 2^8)) / 2^8), A = d w_h, B = d w_l + 2^15,
// both 32-bit: two 32-bit multiplies, exact (ties toward +inf).
// exp2_neg_q24_below31 is the part for y < 31 * 2^24 (the RBF Gaussians flush before, on |d'|),
// exp2_neg_q24 adds the flush for y >= 31 in Q24.
HDDSERVO_INLINE constexpr std::int32_t exp2_neg_q24_below31(std::int32_t y) {
  const std::int32_t n = y >> 24;  // <= 30
  const auto index = static_cast<std::uint32_t>(y >> 16) & 0xFFu;
  const std::int32_t lo = kExp2NegTableQ30[index];
  const std::int32_t d = kExp2NegTableQ30[index + 1] - lo;                // (-2^22, 0]
  const std::int32_t a = d * static_cast<std::int32_t>((y >> 8) & 0xFF);  // |.| < 2^30
  const std::int32_t b = d * static_cast<std::int32_t>(y & 0xFF) + (1 << 15);
  const std::int32_t interpolated = lo + ((a + (b >> 8)) >> 8);  // in (0, 2^30]
  return (interpolated + ((1 << n) >> 1)) >> n;                  // round(. / 2^n), n <= 30
}

HDDSERVO_INLINE constexpr std::int32_t exp2_neg_q24(std::int32_t y) {
  if ((y >> 24) >= 31) return 0;  // 2^-31 < half an LSB of Q30
  return exp2_neg_q24_below31(y);
}

// exp(-q); q < 0 is treated as 0 (callers pass squared distances, never negative).
constexpr Unit30 exp_neg(Arg24 q) {
  constexpr std::int64_t log2e_q30 = decimal_to_raw(1.44269504088896340736_dec, 30);
  if (q.raw <= 0) return Unit30::from_raw(1 << 30);
  const std::int64_t y_q24 = shift_right_round(std::int64_t{q.raw} * log2e_q30, 30);  // q log2 e
  if (y_q24 >= (std::int64_t{31} << 24)) return Unit30::from_raw(0);
  return Unit30::from_raw(exp2_neg_q24(static_cast<std::int32_t>(y_q24)));
}

}  // namespace hddservo::fixed

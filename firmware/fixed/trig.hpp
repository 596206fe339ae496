// sin and cos of a 32-bit phase (one full turn = 2^32), Q30 results.
//
// A quarter-wave table of 1024 intervals (4 KiB of flash) with linear interpolation: worst-case
// error (pi/2048)^2 / 8 = 2.9e-7 of full scale. Phase is an unsigned accumulator, so it wraps by
// definition (no signed overflow) and a reference generator keeps exact periodicity.
#pragma once

#include <array>
#include <cstdint>

#include "fixed/decimal.hpp"
#include "fixed/q.hpp"

namespace hddservo::fixed {

namespace detail {
inline constexpr int kSinTableBits = 10;
inline constexpr int kSinTableIntervals = 1 << kSinTableBits;

// sin(theta) for 0 <= theta <= pi/2 (+1 interval), theta in Q30, Taylor series in Q30.
consteval std::int64_t sin_taylor_q30(std::int64_t theta_q30) {
  const std::int64_t theta2 = shift_right_round(theta_q30 * theta_q30, 30);
  std::int64_t term = theta_q30;
  std::int64_t sum = theta_q30;
  for (int n = 1; n <= 12; ++n) {
    term = shift_right_round(term * theta2, 30) / ((2 * n) * (2 * n + 1));
    sum += (n % 2 == 1) ? -term : term;
  }
  return sum;
}

// Entries 0..1024 are sin(pi/2 * i / 1024); entry 1025 mirrors 1023 so interpolation at the
// top never reads past the end.
consteval std::array<std::int32_t, kSinTableIntervals + 2> make_quarter_sin_table() {
  std::array<std::int32_t, kSinTableIntervals + 2> table{};
  constexpr std::int64_t half_pi_q40 = decimal_to_raw(1.57079632679489661923132_dec, 40);
  for (int i = 0; i <= kSinTableIntervals; ++i) {
    const std::int64_t theta_q30 = shift_right_round(half_pi_q40 * i, 40 - 30 + kSinTableBits);
    const std::int64_t s = sin_taylor_q30(theta_q30);
    table[static_cast<unsigned>(i)] = static_cast<std::int32_t>(s > (1 << 30) ? (1 << 30) : s);
  }
  table[kSinTableIntervals + 1] = table[kSinTableIntervals - 1];
  return table;
}
}  // namespace detail

inline constexpr std::array<std::int32_t, detail::kSinTableIntervals + 2> kQuarterSinTableQ30 =
    detail::make_quarter_sin_table();

namespace detail {
// sin(pi/2 position / 2^30) for position in [0, 2^30] (one quadrant), Q30. The interpolation
// round((T[i+1] - T[i]) w / 2^16) with a 16-bit weight needs up to 37 bits; with
// w = 256 w_h + w_l it is floor((A + floor(B / 2^8)) / 2^8), A = d w_h, B = d w_l + 2^15
// (d < 2^21: both fit 32 bits): two 32-bit multiplies, the same value.
HDDSERVO_INLINE constexpr std::int32_t quarter_sin(std::uint32_t position) {
  const std::uint32_t index = position >> 20;  // 0..1024
  const std::int32_t lo = kQuarterSinTableQ30[index];
  const std::int32_t d = kQuarterSinTableQ30[index + 1] - lo;  // [0, 2^21) (negative only with w = 0)
  const std::int32_t a = d * static_cast<std::int32_t>((position >> 12) & 0xFFu);
  const std::int32_t b = d * static_cast<std::int32_t>((position >> 4) & 0xFFu) + (1 << 15);
  return lo + ((a + (b >> 8)) >> 8);
}
}  // namespace detail

// sin(2 pi phase / 2^32) in Q30: the quadrant's table, mirrored in odd quadrants (position
// 2^30 - p: 1..2^30), negated in the second half turn.
HDDSERVO_INLINE constexpr Q32<30> sin_turns(std::uint32_t phase) {
  const std::uint32_t quadrant = phase >> 30;
  std::uint32_t position = phase & 0x3FFFFFFFu;          // within the quadrant, 30 bits
  if (quadrant & 1u) position = 0x40000000u - position;  // mirror: 1..2^30
  const std::int32_t value = detail::quarter_sin(position);
  return Q32<30>::from_raw(quadrant >= 2 ? -value : value);
}

HDDSERVO_INLINE constexpr Q32<30> cos_turns(std::uint32_t phase) { return sin_turns(phase + 0x40000000u); }

// sin_turns(phase) and cos_turns(phase) together, the same values: phase + 2^30 has the same
// position in its quadrant and the next quadrant, so cos reads the table at the position sin
// does not (p or 2^30 - p), and is negative in quadrants 1 and 2.
struct SinCos {
  Q32<30> sin;
  Q32<30> cos;
};
HDDSERVO_INLINE constexpr SinCos sincos_turns(std::uint32_t phase) {
  const std::uint32_t position = phase & 0x3FFFFFFFu;
  const std::uint32_t mirrored = 0x40000000u - position;
  const bool odd = (phase & 0x40000000u) != 0;
  const std::int32_t s = detail::quarter_sin(odd ? mirrored : position);
  const std::int32_t c = detail::quarter_sin(odd ? position : mirrored);
  return SinCos{Q32<30>::from_raw(phase >= 0x80000000u ? -s : s),
                Q32<30>::from_raw(phase + 0x40000000u >= 0x80000000u ? -c : c)};
}

}  // namespace hddservo::fixed

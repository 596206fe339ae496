// FDCAN bit timing, computed at compile time from the kernel clock (Bosch M_CAN as in the STM32G4
// and G0 FDCAN). A bit is 1 (sync) + tseg1 + tseg2 time quanta of brp kernel clocks; the sample
// point is at (1 + tseg1) / (1 + tseg1 + tseg2).
//
// The solver takes every prescaler that gives the bit rate exactly, places tseg2 for the sample
// point nearest the target, and keeps the candidate closest to the target; on a tie the smaller
// prescaler (more quanta per bit, finer resynchronisation). SJW = tseg2 (the largest the phase
// segment allows), capped by the field.
#pragma once

#include <cstdint>

namespace hddservo::stm32 {

struct BitTimingLimits {
  std::uint32_t brp_max, tseg1_min, tseg1_max, tseg2_min, tseg2_max, sjw_max;
};
// NBTP: NBRP 1..512, NTSEG1 2..256, NTSEG2 2..128, NSJW 1..128 (fields hold value - 1).
inline constexpr BitTimingLimits kNominalLimits{512, 2, 256, 2, 128, 128};
// DBTP: DBRP 1..32, DTSEG1 1..32, DTSEG2 1..16, DSJW 1..16.
inline constexpr BitTimingLimits kDataLimits{32, 1, 32, 1, 16, 16};

struct BitTiming {
  std::uint32_t brp = 0, tseg1 = 0, tseg2 = 0, sjw = 0;  // actual values (not minus 1)
  bool valid = false;
  constexpr std::uint32_t quanta() const { return 1u + tseg1 + tseg2; }
  constexpr std::uint32_t sample_point_permille() const { return (1000u * (1u + tseg1) + quanta() / 2u) / quanta(); }
  constexpr std::uint32_t bit_rate(std::uint32_t clock_hz) const { return clock_hz / (brp * quanta()); }
};

constexpr std::uint32_t abs_diff(std::uint32_t a, std::uint32_t b) { return a > b ? a - b : b - a; }

constexpr BitTiming solve_bit_timing(std::uint32_t clock_hz, std::uint32_t bit_rate,
                                     std::uint32_t sample_point_permille, const BitTimingLimits& lim) {
  BitTiming best{};
  std::uint32_t best_err = ~0u;
  for (std::uint32_t brp = 1; brp <= lim.brp_max; ++brp) {
    const std::uint64_t per_bit = std::uint64_t{brp} * bit_rate;
    if (per_bit == 0 || clock_hz % per_bit != 0) continue;
    const std::uint32_t q = static_cast<std::uint32_t>(clock_hz / per_bit);
    if (q < 1u + lim.tseg1_min + lim.tseg2_min || q > 1u + lim.tseg1_max + lim.tseg2_max) continue;
    std::uint32_t tseg2 = (q * (1000u - sample_point_permille) + 500u) / 1000u;
    if (tseg2 < lim.tseg2_min) tseg2 = lim.tseg2_min;
    if (tseg2 > lim.tseg2_max) tseg2 = lim.tseg2_max;
    const std::uint32_t tseg1 = q - 1u - tseg2;
    if (tseg1 < lim.tseg1_min || tseg1 > lim.tseg1_max) continue;
    const std::uint32_t err = abs_diff(1000u * (1u + tseg1), sample_point_permille * q) / q;
    if (err < best_err) {
      best_err = err;
      best = {brp, tseg1, tseg2, tseg2 < lim.sjw_max ? tseg2 : lim.sjw_max, true};
    }
  }
  return best;
}

// Register encodings.
constexpr std::uint32_t encode_nbtp(const BitTiming& t) {
  return ((t.sjw - 1u) << 25) | ((t.brp - 1u) << 16) | ((t.tseg1 - 1u) << 8) | (t.tseg2 - 1u);
}
inline constexpr std::uint32_t kDbtpTdc = 1u << 23;  // transmitter delay compensation on
constexpr std::uint32_t encode_dbtp(const BitTiming& t, bool tdc) {
  return (tdc ? kDbtpTdc : 0u) | ((t.brp - 1u) << 16) | ((t.tseg1 - 1u) << 8) | ((t.tseg2 - 1u) << 4) | (t.sjw - 1u);
}
// Transmitter delay compensation: the secondary sample point sits at the measured TX->RX loop
// delay plus TDCO, TDCO = the data-phase sample point in kernel clocks ((1 + tseg1) * brp). TDCF
// (filter window) 0: off.
constexpr std::uint32_t tdc_offset(const BitTiming& data) { return (1u + data.tseg1) * data.brp; }
constexpr std::uint32_t encode_tdcr(const BitTiming& data) { return (tdc_offset(data) & 0x7Fu) << 8; }

// The whole configuration of a controller: the nominal (arbitration) and data phases.
struct FdcanTiming {
  BitTiming nominal;
  BitTiming data;
  std::uint32_t nbtp;
  std::uint32_t dbtp;
  std::uint32_t tdcr;
};

constexpr FdcanTiming fdcan_timing(std::uint32_t kernel_clock_hz, std::uint32_t nominal_bps, std::uint32_t data_bps,
                                   std::uint32_t sample_point_permille) {
  const BitTiming n = solve_bit_timing(kernel_clock_hz, nominal_bps, sample_point_permille, kNominalLimits);
  const BitTiming d = solve_bit_timing(kernel_clock_hz, data_bps, sample_point_permille, kDataLimits);
  // TDC is needed (and allowed) only with DBRP 1 or 2; it is what makes > 1 Mbit/s data work.
  const bool tdc = d.valid && d.brp <= 2u && data_bps > 1000000u;
  return {n, d, n.valid ? encode_nbtp(n) : 0u, d.valid ? encode_dbtp(d, tdc) : 0u, tdc ? encode_tdcr(d) : 0u};
}

}  // namespace hddservo::stm32

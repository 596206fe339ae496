// Measurement and actuation models between the plant and the firmware's HAL.
#pragma once

#include <cstdint>
#include <optional>

#include "sim/disturbance.hpp"
#include "sim/params.hpp"
#include "sim/random.hpp"

namespace hddservo::sim {

class Plant;

// LDV + ADC: measured = head position + runout + LDV noise (um), volts = measured / ldv_um_per_V,
// counts = clamp(round(volts / full_scale * 2^(bits-1)), -2^(bits-1), 2^(bits-1) - 1).
// Default (8 um/V, +-10 V, 16 bit): 1 count = 10/4096 um. Over-range saturates and is flagged,
// never wraps. Rounding is to nearest, halves away from zero.
class Sensor {
 public:
  explicit Sensor(const PlantParams& params);

  // Samples the plant at plant.time_s(). Throws std::domain_error for a non-finite position.
  std::int16_t sample_counts(const Plant& plant);

  bool over_range() const { return over_range_; }  // last sample saturated
  std::uint64_t over_range_count() const { return over_range_count_; }
  std::int16_t counts() const { return counts_; }  // last sample
  // Last sample in um as the firmware sees it: counts * um_per_count() (the analog value when
  // quantization is switched off).
  double measured_position_um() const { return measured_um_; }
  double runout_um() const { return runout_um_; }  // runout part of the last sample
  double noise_um() const { return noise_um_; }    // LDV noise part of the last sample

  double um_per_count() const { return um_per_count_; }
  std::int16_t min_counts() const { return min_counts_; }
  std::int16_t max_counts() const { return max_counts_; }
  // The quantizer alone (for tests and tools): um -> counts, saturating; sets *saturated.
  std::int16_t counts_from_um(double y_um, bool* saturated) const;

 private:
  SensorParams params_;
  Runout runout_;
  std::optional<Random> noise_;
  double um_per_count_;
  std::int16_t min_counts_, max_counts_;
  std::int16_t counts_ = 0;
  bool over_range_ = false;
  std::uint64_t over_range_count_ = 0;
  double measured_um_ = 0, runout_um_ = 0, noise_um_ = 0;
};

// DAC + VCM driver: counts over +-full_scale_V, u = counts * full_scale / 2^(bits-1); counts are
// clamped to the code range (the driver saturates at the DAC range) and the clamp is flagged.
class Dac {
 public:
  explicit Dac(const DacParams& params);

  double volts_from_counts(std::int32_t counts);  // clamps, flags saturated()
  // Nearest code for a voltage, clamped (flags saturated()). Throws std::domain_error on NaN/Inf.
  std::int16_t counts_from_volts(double u_V);
  // What the driver applies for a commanded voltage: quantized to the nearest code (when
  // quantization is on) and saturated at the DAC range.
  double apply_V(double u_V);

  bool saturated() const { return saturated_; }  // last conversion clamped
  std::uint64_t saturation_count() const { return saturation_count_; }
  double volts_per_count() const { return volts_per_count_; }
  std::int16_t min_counts() const { return min_counts_; }
  std::int16_t max_counts() const { return max_counts_; }

 private:
  DacParams params_;
  double volts_per_count_;
  std::int16_t min_counts_, max_counts_;
  bool saturated_ = false;
  std::uint64_t saturation_count_ = 0;
};

}  // namespace hddservo::sim

#include "sim/sensor.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "sim/plant.hpp"

namespace hddservo::sim {
namespace {

std::string text(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

// Round to nearest (halves away from zero) and clamp to [lo, hi] without ever converting an
// out-of-range double to an integer (that is undefined behaviour).
std::int16_t round_clamp(double value, std::int16_t lo, std::int16_t hi, bool* saturated) {
  const double rounded = std::round(value);
  if (rounded > hi) {
    *saturated = true;
    return hi;
  }
  if (rounded < lo) {
    *saturated = true;
    return lo;
  }
  *saturated = false;
  return static_cast<std::int16_t>(rounded);
}

}  // namespace

Sensor::Sensor(const PlantParams& params) : params_(params.sensor), runout_(params.runout) {
  validate(params, params.source.empty() ? "plant parameters" : "plant file '" + params.source + "'");
  const double half_range = std::ldexp(1.0, params_.adc_bits - 1);
  um_per_count_ = params_.ldv_um_per_V * params_.adc_full_scale_V / half_range;
  min_counts_ = static_cast<std::int16_t>(-half_range);
  max_counts_ = static_cast<std::int16_t>(half_range - 1.0);
  if (params_.noise_enabled && params_.noise_rms_um > 0.0) noise_.emplace(params_.noise_seed);
}

std::int16_t Sensor::counts_from_um(double y_um, bool* saturated) const {
  return round_clamp(y_um / um_per_count_, min_counts_, max_counts_, saturated);
}

std::int16_t Sensor::sample_counts(const Plant& plant) {
  const double y_um = plant.position_um();
  if (!std::isfinite(y_um))
    throw std::domain_error("Sensor: non-finite head position " + text(y_um) + " um at t = " + text(plant.time_s()) +
                            " s");
  runout_um_ = runout_.position_at_sample_um(plant.sample_count(), plant.sample_period_s());
  noise_um_ = noise_ ? params_.noise_rms_um * noise_->gaussian() : 0.0;
  const double analog_um = y_um + runout_um_ + noise_um_;
  counts_ = counts_from_um(analog_um, &over_range_);
  if (over_range_) ++over_range_count_;
  // Quantization off: the analog value, still clipped to the ADC range.
  measured_um_ = params_.quantize ? counts_ * um_per_count_
                                  : std::clamp(analog_um, min_counts_ * um_per_count_, max_counts_ * um_per_count_);
  return counts_;
}

Dac::Dac(const DacParams& params) : params_(params) {
  if (params_.bits < 2 || params_.bits > 16 || !std::isfinite(params_.full_scale_V) || !(params_.full_scale_V > 0.0))
    throw std::invalid_argument("Dac: bits must be within [2, 16] and full_scale_V > 0");
  const double half_range = std::ldexp(1.0, params_.bits - 1);
  volts_per_count_ = params_.full_scale_V / half_range;
  min_counts_ = static_cast<std::int16_t>(-half_range);
  max_counts_ = static_cast<std::int16_t>(half_range - 1.0);
}

double Dac::volts_from_counts(std::int32_t counts) {
  std::int32_t clamped = counts;
  saturated_ = false;
  if (clamped > max_counts_) {
    clamped = max_counts_;
    saturated_ = true;
  } else if (clamped < min_counts_) {
    clamped = min_counts_;
    saturated_ = true;
  }
  if (saturated_) ++saturation_count_;
  return clamped * volts_per_count_;
}

std::int16_t Dac::counts_from_volts(double u_V) {
  if (!std::isfinite(u_V)) throw std::domain_error("Dac: non-finite command " + text(u_V) + " V");
  const std::int16_t counts = round_clamp(u_V / volts_per_count_, min_counts_, max_counts_, &saturated_);
  if (saturated_) ++saturation_count_;
  return counts;
}

double Dac::apply_V(double u_V) {
  if (params_.quantize) return counts_from_volts(u_V) * volts_per_count_;
  if (!std::isfinite(u_V)) throw std::domain_error("Dac: non-finite command " + text(u_V) + " V");
  const double lo = min_counts_ * volts_per_count_;
  const double hi = max_counts_ * volts_per_count_;
  saturated_ = u_V > hi || u_V < lo;
  if (saturated_) ++saturation_count_;
  return std::clamp(u_V, lo, hi);
}

}  // namespace hddservo::sim

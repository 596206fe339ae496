// Disturbance generators, all deterministic for a given seed.
#pragma once

#include <cstdint>
#include <vector>

#include "sim/params.hpp"
#include "sim/random.hpp"

namespace hddservo::sim {

// Band-limited white noise: Gaussian white noise at the sample rate through a 2nd-order
// Butterworth low-pass (bilinear, prewarped), scaled so that its steady-state RMS is rms.
// The filter starts in its stationary distribution, so there is no start-up ramp.
class BandLimitedNoise {
 public:
  BandLimitedNoise(double rms, double bandwidth_Hz, double sample_period_s, std::uint64_t seed);
  double next();  // one sample
  double rms() const { return rms_; }

 private:
  Random random_;
  double rms_;
  double b0_ = 0, b1_ = 0, b2_ = 0, a1_ = 0, a2_ = 0;  // normalized biquad, input scaled
  double s1_ = 0, s2_ = 0;                             // transposed direct form II state
};

// Repeatable runout at spindle harmonics; position in um at time t.
class Runout {
 public:
  explicit Runout(const RunoutParams& params);
  double position_um(double t_s) const;
  // Same value at t = index * period_s; consecutive indices reuse the last angle (one complex
  // rotation instead of sin/cos), re-anchored exactly every 4096 samples.
  double position_at_sample_um(std::uint64_t index, double period_s);
  bool enabled() const { return enabled_; }

 private:
  double sum_harmonics(double cos1, double sin1) const;
  std::uint64_t last_index_ = ~std::uint64_t{0};
  double last_period_s_ = 0, cos_step_ = 1, sin_step_ = 0, cos_now_ = 1, sin_now_ = 0;
  bool enabled_;
  double rotation_Hz_;
  std::vector<int> harmonics_;
  std::vector<double> amplitudes_um_;
  std::vector<double> cos_phase_, sin_phase_;
};

}  // namespace hddservo::sim

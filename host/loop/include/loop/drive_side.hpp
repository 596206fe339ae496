// The drive as the firmware sees it, one sample at a time: plant -> LDV/ADC counts out, DAC code in.
//
//   counts_k = sample()            the LDV/ADC sample that starts period k
//   apply(code_k)                  the command computed from it; the plant then advances one period
//
// With the one-sample computational delay on (the real loop: the command of sample k goes out at
// the next sample interrupt), code_k is held over period k+1 and period k runs with code_{k-1}.
// Off, code_k is held over period k (an idealised zero-latency loop).
#pragma once

#include <cstdint>

#include "sim/params.hpp"
#include "sim/plant.hpp"
#include "sim/sensor.hpp"

namespace hddservo::loop {

class DriveSide {
 public:
  DriveSide(const sim::PlantParams& params, bool computational_delay = true, double sample_period_s = 1e-4);

  std::uint32_t index() const { return index_; }
  std::int16_t counts() const { return counts_; }  // sample index()
  bool over_range() const { return sensor_.over_range(); }

  // The command computed from sample index(); advances to sample index() + 1.
  void apply(std::int16_t dac_code);

  const sim::Plant& plant() const { return plant_; }
  const sim::Sensor& sensor() const { return sensor_; }
  double applied_V() const { return applied_V_; }  // what the driver held over the last period

 private:
  sim::Plant plant_;
  sim::Sensor sensor_;
  sim::Dac dac_;
  bool delay_;
  std::int16_t held_code_ = 0;
  double applied_V_ = 0;
  std::uint32_t index_ = 0;
  std::int16_t counts_ = 0;
};

}  // namespace hddservo::loop

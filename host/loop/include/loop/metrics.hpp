// The metrics the paper compares, from the firmware's view of a run (the LDV-measured position,
// as the paper's PES): RMS and peak tracking error after the transient, overshoot and settling
// time of every step, control effort, final estimates.
#pragma once

#include <string>
#include <vector>

#include "loop/trajectory.hpp"

namespace hddservo::loop {

struct MetricOptions {
  double transient_s = 0.5;      // metrics use t >= transient_s
  double settle_band = 0.05;     // settling: |x - x_d| within this fraction of the step size
};

struct Metrics {
  double rms_error_um = 0;       // after the transient
  double peak_error_um = 0;
  double rms_command_V = 0;      // control effort after the transient
  double peak_command_V = 0;
  int steps = 0;                 // square-wave edges after the transient
  double overshoot_pct_mean = 0, overshoot_pct_worst = 0;
  double settling_ms_mean = 0, settling_ms_worst = 0;
  int steps_not_settled = 0;
  double final_sigma_hat = 0, final_m_hat = 0, final_phi_hat = 0, final_w_hat_norm = 0;
  double max_abs_m_hat = 0, max_abs_sigma_hat = 0, max_abs_phi_hat = 0, max_w_hat_norm = 0;
};

// Throws std::invalid_argument for a transient that is negative or not inside the run (no sample
// would be left), or a settling band outside (0, 1].
Metrics compute_metrics(const std::vector<FirmwareSample>& run, const MetricOptions& options = {});

}  // namespace hddservo::loop

// The metrics the paper compares, from the firmware's view of a run (the LDV-measured position,
// as the paper's PES): RMS and peak tracking error after the transient, overshoot and settling
// time of every step, control effort, final estimates.
#pragma once

#include <string>
#include <vector>

#include "loop/trajectory.hpp"

namespace hddservo::loop {

struct MetricOptions {
  double transient_s = 0.5;       // metrics use t >= transient_s
  double settle_band = 0.05;      // settling: |x - x_d| within this fraction of the step size
  double static_window_s = 1e-3;  // static offset: mean error over the last 1 ms of each level
};

struct Metrics {
  double rms_error_um = 0;  // after the transient
  double peak_error_um = 0;
  double rms_command_V = 0;  // control effort after the transient
  double peak_command_V = 0;
  int steps = 0;  // square-wave edges after the transient
  double overshoot_pct_mean = 0, overshoot_pct_worst = 0;
  double settling_ms_mean = 0, settling_ms_worst = 0;
  int steps_not_settled = 0;
  // Static offset of each step: |mean of x - x_d| over the last static_window_s of its level.
  double static_offset_um_mean = 0, static_offset_um_worst = 0;
  double final_sigma_hat = 0, final_m_hat = 0, final_phi_hat = 0, final_w_hat_norm = 0;
  double max_abs_m_hat = 0, max_abs_sigma_hat = 0, max_abs_phi_hat = 0, max_w_hat_norm = 0;
};

// Throws std::invalid_argument for a transient that is negative or not inside the run (no sample
// would be left), or a settling band outside (0, 1].
Metrics compute_metrics(const std::vector<FirmwareSample>& run, const MetricOptions& options = {});

}  // namespace hddservo::loop

namespace hddservo::loop {

// The benchmark's metrics (docs/benchmark.md) over a steady-state window: the last window_s of
// the run; the transient apart (the paper's t in [0.5, 1] s).
struct WindowOptions {
  double window_s = 10.0;
  double settle_band_um = 0.05;     // steps: settled from the first sample after which |e| stays
  double settle_hold_s = 0.002;     //   within the band for this long (a drive's settle-and-write test)
  double track_pitch_um = 0.170;    // 3-sigma PES in % of it
  double high_frequency_Hz = 3000;  // command power above this (what excites the modes)
  double level_tail_s = 0.01;  // static offset: mean e over the last this much of each level (at most a fifth of it)
  double u_max_V = 5.0;        // saturation: |u| at the driver range
};

struct WindowMetrics {
  double window_s = 0;
  double rms_error_um = 0, peak_error_um = 0;
  double mean_error_nm = 0, pes_3sigma_nm = 0, pes_3sigma_pct_track = 0;
  double rms_command_mV = 0, peak_command_mV = 0, command_hf_rms_mV = 0, saturated_pct = 0;
  int steps = 0, steps_not_settled = 0;
  double overshoot_pct_mean = 0, overshoot_pct_worst = 0, overshoot_nm_worst = 0;
  // The same worst overshoot of the head's true position on the track (the plant's y plus the
  // runout, without the LDV noise and the ADC's quantisation) against x_d: the step response
  // without the sensor's noise peaks; 0 without plant data.
  double head_overshoot_nm_worst = 0;
  double settling_ms_mean = 0, settling_ms_worst = 0;            // unsettled levels count as their length
  double static_offset_nm_mean = 0, static_offset_nm_worst = 0;  // |mean e| over each level's tail
  double transient_rms_error_um = 0;                             // t in [0.5, 1] s
  double final_m_hat = 0, final_sigma_hat = 0, final_phi_hat = 0, final_w_hat_norm = 0;
  double max_abs_m_hat = 0, max_abs_sigma_hat = 0, max_abs_phi_hat = 0, max_w_hat_norm = 0;
  double final_c_hat = 0, final_theta_hat = 0, max_abs_c_hat = 0, max_abs_theta_hat = 0;  // friction learning (V)
};

// head_um: the head's true position on the track at every sample of the run (y + runout), for
// head_overshoot_nm_worst; may be null.
WindowMetrics compute_window_metrics(const std::vector<FirmwareSample>& run, const WindowOptions& options,
                                     const std::vector<double>* head_um = nullptr);

// Mean square of the part of x above f_Hz (Welch: 1024-point Hann segments, half overlap; the
// whole record if shorter), at the 10 kHz sample rate.
double mean_square_above(const std::vector<double>& x, double f_Hz);

}  // namespace hddservo::loop

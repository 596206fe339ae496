// Stepped-sine frequency response analyser, in continuous time like the dynamic signal analyser
// of Fig. 5: the plant is driven by u = A sin(2 pi f t) (linear between fine steps of
// 1/(f * points_per_cycle), integrated exactly by the plant's linear part), not through the
// 10 kHz loop sampler, and the head position is correlated over whole periods after the transient.
//
// The free double integrator drifts under a sine started from rest (v = A/(m w) (1 - cos w t)
// has a non-zero mean). The analyser therefore (1) starts every point in the periodic steady
// state of a linear approximation (the exact one when friction is off: no transient at all;
// the presliding spring-damper for amplitudes below fs; the friction-free one above), and
// (2) fits y = a sin + b cos + c + e t over each window, so a remaining offset and drift
// cannot leak into the response.
#pragma once

#include <complex>
#include <vector>

#include "sim/params.hpp"

namespace hddservo::sim {

struct FrfOptions {
  double amplitude_V = 0.01;
  int points_per_cycle = 256;      // fine integration steps per period of the drive
  int settle_cycles = 4;           // the transient is skipped for at least this many periods
  double settle_s = 0.02;          // ... and at least this long
  int window_cycles = 4;           // one measurement window: at least this many whole periods
  double window_s = 0.01;          // ... and at least this long
  int max_windows = 30;            // windows are repeated until two agree within tolerance
  double tolerance = 2e-4;         // relative change of the response between consecutive windows
  bool force_disturbance = false;  // the analyser measures the deterministic plant by default
};

struct FrfPoint {
  double frequency_Hz = 0;
  double amplitude_V = 0;
  std::complex<double> response_um_per_V;  // measured head position / input
  double gain_dB = 0;                      // 20 log10 |response| (um/V)
  double phase_deg = 0;                    // unwrapped along the sweep by measure_frf
  double identified_gain_dB = 0;           // G_P * G_R1..4, analytic
  double identified_phase_deg = 0;
  double double_integrator_gain_dB = 0;  // G_P alone
  double window_change = 0;              // relative change between the last two windows
  double drift_um_s = 0;                 // fitted linear trend of the last window
  double peak_position_um = 0;           // largest |y - offset| in the last window
  int windows = 0;
  bool settled = false;
};

FrfPoint measure_frf_point(const PlantParams& params, double frequency_Hz, const FrfOptions& options);
// Points in the given order; phase unwrapped from the first point (taken in (-360, 0]).
std::vector<FrfPoint> measure_frf(const PlantParams& params, const std::vector<double>& frequencies_Hz,
                                  const FrfOptions& options);
std::vector<double> log_spaced(double first, double last, int count);

}  // namespace hddservo::sim

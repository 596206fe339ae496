// The loop measured the way a lab measures it (docs/frf.md): from the time series of the injected
// signal d, the command u = c + d and the position error e, one stepped-sine frequency at a time,
// by single-frequency correlation (single-bin DFTs over whole periods) averaged over blocks:
//
//   S = U / D         sensitivity (d enters at the plant input: u = S d)
//   L = 1 / S - 1     open loop (= -C / U with c = u - d)
//   T = 1 - S = L S   complementary sensitivity
//   P = Y / U         plant as the loop sees it: from the command of sample k to the position of
//                     sample k, so the one-sample computational delay is part of it (P z^-1 in
//                     margins.hpp's terms, where L = C z^-1 P)
//
// with Y the error e (a constant reference: e = y - x_d). The coherence of a pair is
// |sum_b A_b* B_b|^2 / (sum_b |A_b|^2 sum_b |B_b|^2) over the blocks b: 1 for a response that is
// the same in every block, lower with noise, drift or nonlinearity. The same code serves hddsim
// closed-loop --inject (in-process) and servoctl frf (a drive's capture over CAN).
#pragma once

#include <complex>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace hddservo::loop {

struct FrfPoint {
  double f_Hz = 0;
  std::complex<double> S, L, T, P;
  double coherence_u = 0;  // d -> u
  double coherence_e = 0;  // d -> e
  double d_amplitude = 0;  // fitted amplitudes (units of the series)
  double u_amplitude = 0, e_amplitude = 0;
  int blocks = 0;
  int cycles = 0;  // whole periods used
  double coherence() const { return coherence_u < coherence_e ? coherence_u : coherence_e; }
};

// One frequency from n samples of each series (the measurement window, after settling), sample
// period T_s. The window is cut into `blocks` blocks of whole periods each (fewer if the window
// holds fewer periods). Throws std::invalid_argument if the window holds less than one period or
// the injection is zero.
FrfPoint analyse_sine(const std::vector<double>& d, const std::vector<double>& u, const std::vector<double>& e,
                      double f_Hz, double T_s = 1e-4, int blocks = 4);

// A periodic excitation (the firmware's chirp, inject_kind 3: one sweep f0 -> f1 per `period`
// samples, repeated): the series (after settling) cut into whole periods, each period's DFT
// (no leakage: the steady-state response repeats with the excitation), and per DFT bin k
// (f = k / (period T_s)) inside [f_min_Hz, f_max_Hz] the H1 estimates over the periods:
// S = sum U D* / sum |D|^2, P = sum E D* / sum U D* (d as the instrument: unbiased by the loop's
// noise), L = 1 / S - 1, T = 1 - S, and the coherences of d->u and d->e over the periods (1 for
// a single period). The periods may come from several captures (the estimates are the same
// for any shift of a block inside the period). `blocks_d` etc. hold whole periods, back to back.
// Throws std::invalid_argument for fewer samples than one period or bins without excitation.
std::vector<FrfPoint> analyse_periodic(const std::vector<double>& d, const std::vector<double>& u,
                                       const std::vector<double>& e, int period, double f_min_Hz, double f_max_Hz,
                                       double T_s = 1e-4);

// Crossover and margins from measured points sorted by frequency (log-frequency interpolation
// between neighbours; points with coherence below min_coherence are skipped).
struct FrfMargins {
  double crossover_Hz = 0;  // highest |L| = 1 crossing (0: none)
  double phase_margin_deg = std::numeric_limits<double>::infinity();
  double gain_margin_dB = std::numeric_limits<double>::infinity();
  double gain_margin_Hz = 0;
  double peak_sensitivity = 0;
  double peak_sensitivity_Hz = 0;
};
FrfMargins frf_margins(const std::vector<FrfPoint>& points, double min_coherence = 0.9);

// A stepped sine: measure(f) at every frequency, then (refine > 0) `refine` bisections in log f
// around each |L| = 1 and each -180 deg crossing and the largest |S|, so the margins come from
// nearby points. `progress`
// (optional) is told each point as it is measured. Returns the points sorted by frequency.
std::vector<FrfPoint> stepped_sine(const std::vector<double>& frequencies_Hz,
                                   const std::function<FrfPoint(double)>& measure, int refine = 4,
                                   const std::function<void(const FrfPoint&)>& progress = {});

std::vector<double> log_frequencies(double f_min_Hz, double f_max_Hz, int points);

// Whole periods of f that fit a window of at least min_s and min_cycles periods: the window length
// in samples of T_s (rounded to the nearest sample of a whole number of periods).
int window_samples(double f_Hz, double min_s, int min_cycles, double T_s = 1e-4);

// CSV (columns in docs/frf.md) and a Bode plot of L, S, T and P (gnuplot, pngcairo). `model`, if
// given, adds the analytic curves (the same columns, coherence 1).
std::string frf_csv(const std::vector<FrfPoint>& points, const std::string& comment = {});
void write_bode_png(const std::string& path, const std::string& title, const std::vector<FrfPoint>& measured,
                    const std::vector<FrfPoint>& model = {});
void write_bode_png_series(const std::string& path, const std::string& title,
                           const std::vector<std::pair<std::string, std::vector<FrfPoint>>>& series,
                           const std::vector<FrfPoint>& model = {});

}  // namespace hddservo::loop

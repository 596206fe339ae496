// Stability margins of the sampled loop: plant (friction off: the exact ZOH discretization of the
// rigid body and the four modes), the one-sample computational delay, the firmware's velocity
// estimator and the controller's linear part, in double precision from the parameter set
// (docs/benchmark.md, "Margins"). Cross-checked by a simulated sine-injection measurement with
// the fixed-point ServoLoop in the loop (measure_loop_gain).
//
// Sign convention: the controller gives u = -C(z) y; the loop gain is L(z) = C(z) z^-1 P(z),
// S = 1 / (1 + L).
#pragma once

#include <complex>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "params/param_table.hpp"
#include "sim/params.hpp"

namespace hddservo::loop {

// The small-signal operating point of the adaptive NN law: its estimates and the friction bound
// W^.S + phi^ (inside the boundary layer the friction term is a gain bound/Phi on r). All zero:
// the law's linear part -k r alone.
struct NnOperatingPoint {
  double m_hat = 0, sigma_hat = 0, friction_bound_V = 0;
};

// The controller's linear part as a discrete state space from y (um) to u (V): x+ = A x + B y,
// u = Cx x + D y.
struct ControllerModel {
  Eigen::MatrixXd A;
  Eigen::VectorXd B;
  Eigen::RowVectorXd C;
  double D = 0;
};

// Throws std::invalid_argument for a controller without a linear loop (off).
ControllerModel controller_model(const params::ParamSet& set, const NnOperatingPoint& nn = {});

struct LoopModel {
  Eigen::MatrixXd Phi;  // plant over one sample (friction off), state [x, v, modes]
  Eigen::VectorXd Gamma;
  Eigen::RowVectorXd C;
  ControllerModel controller;
};
LoopModel loop_model(const sim::PlantParams& plant, const params::ParamSet& set, const NnOperatingPoint& nn = {});

std::complex<double> loop_gain(const LoopModel& m, double f_Hz);
std::complex<double> plant_response(const LoopModel& m, double f_Hz);       // P(e^jwT), um/V, no delay
std::complex<double> controller_response(const LoopModel& m, double f_Hz);  // C(e^jwT), V/um
// Largest |eigenvalue| of the closed loop's state matrix (plant, delay, controller): < 1 is stable.
double closed_loop_spectral_radius(const LoopModel& m);

struct Margins {
  bool stable = false;  // closed-loop spectral radius < 1
  double spectral_radius = 0;
  double crossover_Hz = 0;      // highest |L| = 1 crossing
  double phase_margin_deg = 0;  // smallest over all |L| = 1 crossings
  double gain_margin_dB = 0;    // smallest 1/|L| over the -180 deg crossings with |L| < 1 (inf if none)
  double gain_margin_Hz = 0;
  double peak_sensitivity = 0;  // Ms = max |S| up to Nyquist
  double peak_sensitivity_Hz = 0;
};
// On a log grid from 1 Hz to just below Nyquist (the crossings refined by bisection).
Margins compute_margins(const LoopModel& m);

// The robustness targets every shipped default must meet on the nominal drive (docs/benchmark.md).
struct RobustnessTargets {
  double max_peak_sensitivity = 2.0;  // Ms <= 2 (6 dB)
  double min_gain_margin_dB = 6.0;
  double min_phase_margin_deg = 30.0;
};
inline constexpr RobustnessTargets kRobustnessTargets{};
bool meets(const Margins& m, const RobustnessTargets& t = kRobustnessTargets);

// Sine injection with the fixed-point ServoLoop (adaptation frozen at zero estimates) on the
// plant with friction and every disturbance off: w = amplitude sin(2 pi f t) added to the
// applied command at the plant input, L = -U_applied / (U_applied + W) from single-bin DFTs over
// whole periods after settling. f is rounded to a whole number of periods in the window.
struct InjectionResult {
  double f_Hz = 0;
  std::complex<double> loop_gain;
};
InjectionResult measure_loop_gain(const sim::PlantParams& plant, const params::ParamSet& set, double f_Hz,
                                  double amplitude_V = 0.02, double settle_s = 0.3, double window_s = 0.5);

}  // namespace hddservo::loop

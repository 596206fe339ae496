#include "sim/frf.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <Eigen/Dense>

#include "sim/linear_model.hpp"
#include "sim/plant.hpp"

namespace hddservo::sim {
namespace {

double db(double magnitude) { return 20.0 * std::log10(magnitude); }

// Periodic steady state at t = 0 of ds/dt = A s + B A_V sin(w t): s(0) = Im[(jw - A)^-1 B] A_V.
Eigen::VectorXd periodic_start(const Eigen::MatrixXd& A, const Eigen::VectorXd& B, double w, double amplitude_V) {
  const Eigen::Index n = A.rows();
  const Eigen::MatrixXcd M =
      std::complex<double>(0.0, w) * Eigen::MatrixXcd::Identity(n, n) - A.cast<std::complex<double>>();
  const Eigen::VectorXcd phasor = M.fullPivLu().solve(B.cast<std::complex<double>>()) * amplitude_V;
  return phasor.imag();
}

struct Fit {
  std::complex<double> phasor;  // y ~ Im[phasor e^{jwt}] = Re(phasor) sin + Im(phasor) cos
  double drift = 0;
  double peak = 0;
};

// Least squares y = a sin(wt) + b cos(wt) + c + e (t - t_mid) over whole periods.
Fit fit_window(const std::vector<double>& y, const std::vector<double>& sin_table, const std::vector<double>& cos_table,
               double dt, int points_per_cycle) {
  const std::size_t count = y.size();
  const double t_mid = 0.5 * static_cast<double>(count - 1) * dt;
  Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();
  Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t phase = k % static_cast<std::size_t>(points_per_cycle);
    const Eigen::Vector4d row(sin_table[phase], cos_table[phase], 1.0, static_cast<double>(k) * dt - t_mid);
    normal.noalias() += row * row.transpose();
    rhs.noalias() += row * y[k];
  }
  const Eigen::Vector4d coef = normal.ldlt().solve(rhs);
  Fit fit;
  fit.phasor = {coef(0), coef(1)};
  fit.drift = coef(3);
  for (std::size_t k = 0; k < count; ++k) {
    const double residual_base = y[k] - coef(2) - coef(3) * (static_cast<double>(k) * dt - t_mid);
    fit.peak = std::max(fit.peak, std::abs(residual_base));
  }
  return fit;
}

}  // namespace

std::vector<double> log_spaced(double first, double last, int count) {
  if (!(first > 0.0) || !(last >= first) || count < 1)
    throw std::invalid_argument("log_spaced: need 0 < first <= last, count >= 1");
  std::vector<double> out;
  if (count == 1) return {first};
  for (int i = 0; i < count; ++i) out.push_back(first * std::pow(last / first, static_cast<double>(i) / (count - 1)));
  return out;
}

FrfPoint measure_frf_point(const PlantParams& params_in, double frequency_Hz, const FrfOptions& options) {
  if (!std::isfinite(frequency_Hz) || !(frequency_Hz > 0.0)) throw std::invalid_argument("FRF: frequency must be > 0");
  if (!std::isfinite(options.amplitude_V) || !(options.amplitude_V > 0.0))
    throw std::invalid_argument("FRF: amplitude must be > 0");
  if (options.points_per_cycle < 8) throw std::invalid_argument("FRF: points_per_cycle must be >= 8");

  PlantParams params = params_in;
  if (!options.force_disturbance) params.force_disturbance.enabled = false;
  const int ppc = options.points_per_cycle;
  const double dt = 1.0 / (frequency_Hz * ppc);
  Plant plant(params, dt);
  const double w = 2.0 * std::numbers::pi * frequency_Hz;
  const double amplitude = options.amplitude_V;

  // Start in a periodic steady state (see frf.hpp).
  const FrictionParams& f = params.friction;
  const ContinuousModel& model = plant.linear_model();
  const int n = static_cast<int>(model.A.rows());
  if (!f.enabled) {
    const Eigen::VectorXd s0 = periodic_start(model.A, model.B, w, amplitude);
    plant.set_state(s0(0), s0(1), 0.0, s0.tail(n - 2));
  } else if (amplitude < f.fs_V) {
    // Presliding: z follows x (dz = v), force sigma0 z; the damping is already in model.A.
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n + 1, n + 1);
    A.topLeftCorner(n, n) = model.A;
    A.block(0, n, n, 1) = -model.B * f.sigma0_V_per_um;
    A(n, 1) = 1.0;
    Eigen::VectorXd B = Eigen::VectorXd::Zero(n + 1);
    B.head(n) = model.B;
    const Eigen::VectorXd s0 = periodic_start(A, B, w, amplitude);
    plant.set_state(s0(0), s0(1), s0(n), s0.segment(2, n - 2));
  } else {
    // Sliding: the friction-free periodic motion, bristles at their steady deflection.
    const ContinuousModel free = continuous_model(params, 0.0);
    const Eigen::VectorXd s0 = periodic_start(free.A, free.B, w, amplitude);
    const double v0 = s0(1);
    const double k = plant.bristle_rate_per_s(s0(0), v0);
    const double z0 = k > 0.0 ? v0 / k : 0.0;
    plant.set_state(s0(0), v0, z0, s0.tail(n - 2));
  }

  std::vector<double> sin_table(static_cast<std::size_t>(ppc)), cos_table(static_cast<std::size_t>(ppc));
  for (int k = 0; k < ppc; ++k) {
    sin_table[static_cast<std::size_t>(k)] = std::sin(2.0 * std::numbers::pi * k / ppc);
    cos_table[static_cast<std::size_t>(k)] = std::cos(2.0 * std::numbers::pi * k / ppc);
  }
  std::size_t phase = 0;  // sample index modulo ppc: the drive's phase, exactly
  auto step = [&] {
    const double u0 = amplitude * sin_table[phase];
    phase = (phase + 1) % static_cast<std::size_t>(ppc);
    const double u1 = amplitude * sin_table[phase];
    plant.advance_ramp(u0, u1);
  };

  const long settle_cycles =
      std::max<long>(options.settle_cycles, std::lround(std::ceil(options.settle_s * frequency_Hz)));
  for (long i = 0; i < settle_cycles * ppc; ++i) step();

  const long window_cycles =
      std::max<long>(std::max(1, options.window_cycles), std::lround(std::ceil(options.window_s * frequency_Hz)));
  const std::size_t window_points = static_cast<std::size_t>(window_cycles * ppc);
  std::vector<double> y(window_points);

  FrfPoint point;
  point.frequency_Hz = frequency_Hz;
  point.amplitude_V = amplitude;
  std::complex<double> previous;
  for (int window = 1; window <= std::max(2, options.max_windows); ++window) {
    // Sample k of the window is taken at phase k: the plant is at a whole period here.
    for (std::size_t k = 0; k < window_points; ++k) {
      y[k] = plant.position_um();
      step();
    }
    const Fit fit = fit_window(y, sin_table, cos_table, dt, ppc);
    const std::complex<double> response = fit.phasor / amplitude;
    point.windows = window;
    point.response_um_per_V = response;
    point.drift_um_s = fit.drift;
    point.peak_position_um = fit.peak;
    if (window > 1) {
      point.window_change = std::abs(response - previous) / std::abs(response);
      if (point.window_change <= options.tolerance) {
        point.settled = true;
        break;
      }
    }
    previous = response;
  }
  point.gain_dB = db(std::abs(point.response_um_per_V));
  point.phase_deg = std::arg(point.response_um_per_V) * 180.0 / std::numbers::pi;
  point.identified_gain_dB = db(std::abs(identified_response(params, frequency_Hz)));
  point.identified_phase_deg = identified_phase_deg(params, frequency_Hz);
  point.double_integrator_gain_dB = db(std::abs(rigid_body_response(params, frequency_Hz)));
  return point;
}

std::vector<FrfPoint> measure_frf(const PlantParams& params, const std::vector<double>& frequencies_Hz,
                                  const FrfOptions& options) {
  std::vector<FrfPoint> points;
  points.reserve(frequencies_Hz.size());
  for (double frequency : frequencies_Hz) {
    FrfPoint p = measure_frf_point(params, frequency, options);
    if (points.empty()) {
      if (p.phase_deg > 0.0) p.phase_deg -= 360.0;  // first point in (-360, 0]
    } else {
      const double reference = points.back().phase_deg;
      p.phase_deg -= 360.0 * std::round((p.phase_deg - reference) / 360.0);
    }
    points.push_back(p);
  }
  return points;
}

}  // namespace hddservo::sim

#include "sim/linear_model.hpp"

#include <cmath>
#include <numbers>

#include <unsupported/Eigen/MatrixFunctions>

namespace hddservo::sim {
namespace {

std::complex<double> mode_response(const ModeParams& mode, double f_Hz) {
  const std::complex<double> s(0.0, 2.0 * std::numbers::pi * f_Hz);
  const auto& n = mode.numerator;
  const auto& d = mode.denominator;
  return (n[0] * s * s + n[1] * s + n[2]) / (d[0] * s * s + d[1] * s + d[2]);
}

}  // namespace

ContinuousModel continuous_model(const PlantParams& params, double viscous_V_s_per_um) {
  const bool modes_on = params.modes.enabled && !params.modes.modes.empty();
  const int mode_count = modes_on ? static_cast<int>(params.modes.modes.size()) : 0;
  const int n = 2 + 2 * mode_count;
  ContinuousModel model;
  model.mode_states = 2 * mode_count;
  model.A = Eigen::MatrixXd::Zero(n, n);
  model.B = Eigen::VectorXd::Zero(n);
  const double inverse_m = params.rigid.inverse_mass_um_per_V_s2;
  model.A(0, 1) = 1.0;
  model.A(1, 1) = -viscous_V_s_per_um * inverse_m;
  model.B(1) = inverse_m;

  // Cascade: the input of mode i is the output of mode i-1 (the first one sees x). Each mode
  // G = (b0 s^2 + b1 s + b2)/(s^2 + a1 s + a2) in companion form w1' = w2, w2' = -a2 w1 - a1 w2 + in,
  // out = (b2 - b0 a2) w1 + (b1 - b0 a1) w2 + b0 in, rescaled to p = w^2 w1, r = w w2 (w = sqrt(a2)):
  //   p' = w r,  r' = -w p - a1 r + w in,  out = (b2/a2 - b0) p + (b1 - b0 a1)/w r + b0 in.
  Eigen::RowVectorXd input_row = Eigen::RowVectorXd::Zero(n);
  input_row(0) = 1.0;
  for (int i = 0; i < mode_count; ++i) {
    const ModeParams& mode = params.modes.modes[static_cast<std::size_t>(i)];
    const double a0 = mode.denominator[0];
    const double a1 = mode.denominator[1] / a0;
    const double a2 = mode.denominator[2] / a0;
    const double b0 = mode.numerator[0] / a0;
    const double b1 = mode.numerator[1] / a0;
    const double b2 = mode.numerator[2] / a0;
    const double w = std::sqrt(a2);
    const int p = 2 + 2 * i;
    const int r = p + 1;
    model.A(p, r) = w;
    model.A(r, p) = -w;
    model.A(r, r) = -a1;
    model.A.row(r) += w * input_row;
    Eigen::RowVectorXd output_row = b0 * input_row;
    output_row(p) += b2 / a2 - b0;
    output_row(r) += (b1 - b0 * a1) / w;
    input_row = output_row;
  }
  model.C = input_row;
  return model;
}

DiscreteModel discretize(const ContinuousModel& model, double dt_s) {
  const int n = static_cast<int>(model.A.rows());
  // Scale so the exponential sees O(1) entries: v -> v*dt (um), g -> g*dt^2/m (um).
  // Physical = D * scaled.
  Eigen::VectorXd state_scale = Eigen::VectorXd::Ones(n);
  state_scale(1) = 1.0 / dt_s;
  const double inverse_m = model.B(1) != 0.0 ? model.B(1) : 1.0;
  const double input_scale = 1.0 / (dt_s * dt_s * inverse_m);

  Eigen::MatrixXd augmented = Eigen::MatrixXd::Zero(n + 2, n + 2);
  const Eigen::MatrixXd A_scaled = state_scale.cwiseInverse().asDiagonal() * model.A * state_scale.asDiagonal();
  const Eigen::VectorXd B_scaled = state_scale.cwiseInverse().asDiagonal() * model.B * input_scale;
  augmented.topLeftCorner(n, n) = A_scaled * dt_s;
  augmented.block(0, n, n, 1) = B_scaled * dt_s;
  augmented(n, n + 1) = 1.0;  // w0' = w1 / dt, times dt
  const Eigen::MatrixXd E = augmented.exp();

  DiscreteModel out;
  out.Phi = state_scale.asDiagonal() * E.topLeftCorner(n, n) * state_scale.cwiseInverse().asDiagonal();
  const Eigen::VectorXd gamma0 = state_scale.asDiagonal() * E.block(0, n, n, 1) / input_scale;
  const Eigen::VectorXd gamma1 = state_scale.asDiagonal() * E.block(0, n + 1, n, 1) / input_scale;
  out.Gamma = gamma0;
  // Input g_mid + slope (tau/dt - 1/2) = g_mid * 1 + slope * (tau/dt) - slope/2.
  out.Gamma_slope = gamma1 - 0.5 * gamma0;
  return out;
}

std::complex<double> rigid_body_response(const PlantParams& params, double f_Hz) {
  const double w = 2.0 * std::numbers::pi * f_Hz;
  return {-params.rigid.inverse_mass_um_per_V_s2 / (w * w), 0.0};
}

std::complex<double> mode_chain_response(const PlantParams& params, double f_Hz) {
  std::complex<double> g(1.0, 0.0);
  if (!params.modes.enabled) return g;
  for (const ModeParams& mode : params.modes.modes) g *= mode_response(mode, f_Hz);
  return g;
}

std::complex<double> identified_response(const PlantParams& params, double f_Hz) {
  return rigid_body_response(params, f_Hz) * mode_chain_response(params, f_Hz);
}

std::complex<double> presliding_response(const PlantParams& params, double f_Hz) {
  const std::complex<double> s(0.0, 2.0 * std::numbers::pi * f_Hz);
  const FrictionParams& f = params.friction;
  const double m = params.mass_V_s2_per_um();
  const std::complex<double> rigid =
      1.0 / (m * s * s + (f.sigma1_V_s_per_um + f.sigma2_V_s_per_um) * s + f.sigma0_V_per_um);
  return rigid * mode_chain_response(params, f_Hz);
}

double identified_phase_deg(const PlantParams& params, double f_Hz) {
  double phase = -180.0;
  if (params.modes.enabled)
    for (const ModeParams& mode : params.modes.modes)
      phase += std::arg(mode_response(mode, f_Hz)) * 180.0 / std::numbers::pi;
  return phase;
}

}  // namespace hddservo::sim

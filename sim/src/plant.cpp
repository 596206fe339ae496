#include "sim/plant.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace hddservo::sim {
namespace {

// phi1(a) = (1 - e^-a)/a for a >= 0: its Taylor series below 0.5 (no cancellation, no 0/0, no
// libm call on the common path; truncation < 4e-14 relative), expm1 above. The series is
// evaluated by Estrin's scheme (pairs, then t^2, t^4, t^8): 7 dependent operations instead of
// Horner's 24, which matters because the bristle update of each substep waits for it.
inline double phi1(double a) {
  if (a < 0.5) {
    // sum_{k=0}^{11} c_k t^k, c_k = 1/(k+1)!, t = -a
    const double t = -a;
    const double t2 = t * t;
    const double t4 = t2 * t2;
    const double t8 = t4 * t4;
    const double q0 = 1.0 + (1.0 / 2.0) * t;
    const double q1 = 1.0 / 6.0 + (1.0 / 24.0) * t;
    const double q2 = 1.0 / 120.0 + (1.0 / 720.0) * t;
    const double q3 = 1.0 / 5040.0 + (1.0 / 40320.0) * t;
    const double q4 = 1.0 / 362880.0 + (1.0 / 3628800.0) * t;
    const double q5 = 1.0 / 39916800.0 + (1.0 / 479001600.0) * t;
    const double r0 = q0 + q1 * t2;
    const double r1 = q2 + q3 * t2;
    const double r2 = q4 + q5 * t2;
    return (r0 + r1 * t4) + r2 * t8;
  }
  return -std::expm1(-a) / a;
}

std::string text(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

}  // namespace

Plant::Plant(const PlantParams& params, double sample_period_s) : params_(params), sample_period_s_(sample_period_s) {
  validate(params_, params_.source.empty() ? "plant parameters" : "plant file '" + params_.source + "'");
  if (!std::isfinite(sample_period_s) || !(sample_period_s > 0.0))
    throw std::invalid_argument("Plant: sample period " + text(sample_period_s) + " s must be finite and > 0");

  const FrictionParams& f = params_.friction;
  friction_on_ = f.enabled;
  alpha_is_eq4_ = !f.alpha_override;
  sigma0_ = f.sigma0_V_per_um;
  sigma1_ = f.sigma1_V_s_per_um;
  sigma2_ = f.sigma2_V_s_per_um;
  fc_ = f.fc_V;
  fs_minus_fc_ = f.fs_V - f.fc_V;
  inv_dxs_ = 1.0 / f.dxs_um_s;
  stribeck_scale_ = inv_dxs_ * (kStribeckIntervals / kStribeckMaxR);
  z_bound_um_ = f.fs_V / f.sigma0_V_per_um;
  if (alpha_is_eq4_) build_stribeck_table();
  if (f.change_at_s >= 0.0 && f.change_factor != 1.0) {
    change_pending_ = true;
    change_sample_ = static_cast<std::uint64_t>(std::ceil(f.change_at_s / sample_period_s_ - 1e-9));
  }

  // Only sigma2 dx is linear in dx; sigma0 z + sigma1 dz is the friction substep's business.
  model_ = continuous_model(params_, friction_on_ ? sigma2_ : 0.0);
  mode_states_ = model_.mode_states;
  modes_on_ = mode_states_ > 0;
  for (int i = 0; i < mode_states_; ++i) output_q_[static_cast<std::size_t>(i)] = model_.C(2 + i);
  output_x_ = model_.C(0);

  // Without friction every part is linear and exact over the whole period: one step.
  int fine = 1, coarse = 1;
  if (friction_on_) {
    const double ratio = sample_period_s_ / params_.numerics.max_substep_s;
    if (ratio > 1e6)
      throw std::invalid_argument("Plant: sample period " + text(sample_period_s_) +
                                  " s needs more than 1e6 substeps of " + text(params_.numerics.max_substep_s) + " s");
    fine = std::max(1, static_cast<int>(std::ceil(ratio * (1.0 - 1e-12))));
    coarse = std::max(1, static_cast<int>(std::ceil(fine / static_cast<double>(kCoarseRatio) - 1e-12)));
  }
  build_level(levels_[0], fine);
  build_level(levels_[1], coarse);
  net_force_V_.assign(static_cast<std::size_t>(fine), 0.0);
  net_force_change_V_.assign(static_cast<std::size_t>(fine), 0.0);
  if (modes_on_) {
    switch (mode_states_) {
      case 2:
        update_modes_ = &Plant::update_modes<2>;
        break;
      case 4:
        update_modes_ = &Plant::update_modes<4>;
        break;
      case 6:
        update_modes_ = &Plant::update_modes<6>;
        break;
      case 8:
        update_modes_ = &Plant::update_modes<8>;
        break;
      case 10:
        update_modes_ = &Plant::update_modes<10>;
        break;
      case 12:
        update_modes_ = &Plant::update_modes<12>;
        break;
      default:
        throw std::logic_error("Plant: unsupported number of mode states");
    }
  }

  if (params_.force_disturbance.enabled && params_.force_disturbance.rms_V > 0.0)
    force_noise_.emplace(params_.force_disturbance.rms_V, params_.force_disturbance.bandwidth_Hz, sample_period_s_,
                         params_.force_disturbance.seed);
  d_now_V_ = force_noise_ ? force_noise_->next() : 0.0;

  // Start at rest at the initial position: the mode chain at its equilibrium for that x.
  Eigen::VectorXd q0 = Eigen::VectorXd::Zero(mode_states_);
  if (modes_on_ && params_.rigid.initial_position_um != 0.0) {
    const Eigen::MatrixXd& A = model_.A;
    const int m = mode_states_;
    q0 = -A.block(2, 2, m, m).fullPivLu().solve(A.block(2, 0, m, 1)) * params_.rigid.initial_position_um;
  }
  set_state(params_.rigid.initial_position_um, params_.rigid.initial_velocity_um_s, friction_on_ ? f.initial_z_um : 0.0,
            q0);
}

void Plant::apply_friction_change() {
  const double factor = params_.friction.change_factor;
  fc_ *= factor;
  fs_minus_fc_ *= factor;
  z_bound_um_ *= factor;
  z_um_ = std::clamp(z_um_, -z_bound_um_, z_bound_um_);
  if (alpha_is_eq4_) build_stribeck_table();
  alpha_begin_valid_ = false;
  change_pending_ = false;
}

void Plant::build_level(Level& level, int substeps) {
  level.substeps = substeps;
  level.dt_s = sample_period_s_ / substeps;
  level.inv_dt = 1.0 / level.dt_s;
  const int n = 2 + mode_states_;
  const DiscreteModel step = discretize(model_, level.dt_s);
  ContinuousModel rigid;
  rigid.A = model_.A.topLeftCorner(2, 2);
  rigid.B = model_.B.head(2);
  rigid.C = model_.C.head(2);
  const DiscreteModel half = discretize(rigid, 0.5 * level.dt_s);
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      level.phi[i][j] = step.Phi(i, j);
      level.phi_half[i][j] = half.Phi(i, j);
    }
    level.gamma[i] = step.Gamma(i);
    level.gamma_slope[i] = step.Gamma_slope(i);
    level.gamma_half[i] = half.Gamma(i);
    level.gamma_slope_half[i] = half.Gamma_slope(i);
  }
  if (!modes_on_) return;
  // Modes over the whole sample, unrolled: the state after n substeps is
  //   Phi^n s0 + sum_j Phi^(n-1-j) (Gamma g_j + Gamma_slope dg_j).
  const int m = mode_states_;
  Eigen::MatrixXd power = Eigen::MatrixXd::Identity(n, n);  // Phi^(n-1-j), from j = n-1 down
  level.gamma_q.assign(static_cast<std::size_t>(substeps * m), 0.0);
  level.gamma_slope_q.assign(static_cast<std::size_t>(substeps * m), 0.0);
  for (int j = substeps - 1; j >= 0; --j) {
    const Eigen::VectorXd gamma = power * step.Gamma;
    const Eigen::VectorXd gamma_slope = power * step.Gamma_slope;
    for (int i = 0; i < m; ++i) {
      level.gamma_q[static_cast<std::size_t>(j * m + i)] = gamma(2 + i);
      level.gamma_slope_q[static_cast<std::size_t>(j * m + i)] = gamma_slope(2 + i);
    }
    power = power * step.Phi;
  }
  for (int c = 0; c < m; ++c)
    for (int r = 0; r < m; ++r) level.phi_qq[static_cast<std::size_t>(c * m + r)] = power(2 + r, 2 + c);
  for (int i = 0; i < m; ++i) {
    level.phi_qx[static_cast<std::size_t>(i)] = power(2 + i, 0);
    level.phi_qv[static_cast<std::size_t>(i)] = power(2 + i, 1);
  }
}

void Plant::build_stribeck_table() {
  // 1/g(r) of eq. (4), r = |v|/dxs, on [0, kStribeckMaxR] (beyond it the exponential is below
  // 1e-18: 1/g = 1/fc), cubic Hermite with exact slopes; relative error below 1e-11.
  stribeck_table_.resize(2 * (kStribeckIntervals + 1));
  const double h = kStribeckMaxR / kStribeckIntervals;
  for (int i = 0; i <= kStribeckIntervals; ++i) {
    const double r = i * h;
    const double e = std::exp(-r * r);
    const double g = fc_ + fs_minus_fc_ * e;
    stribeck_table_[static_cast<std::size_t>(2 * i)] = 1.0 / g;
    stribeck_table_[static_cast<std::size_t>(2 * i + 1)] = h * (fs_minus_fc_ * 2.0 * r * e) / (g * g);  // h d(1/g)/dr
  }
}

// The general alpha(x, dx) of eq. (6), checked (Assumption 3); out of line, off the hot path.
[[gnu::noinline]] double Plant::alpha_from_override(double x_um, double v_um_s) const {
  const double alpha = params_.friction.alpha_override(x_um, v_um_s);
  if (!std::isfinite(alpha) || !(alpha > 0.0))
    throw std::domain_error("Plant: alpha_override(x = " + text(x_um) + " um, dx = " + text(v_um_s) +
                            " um/s) returned " + text(alpha) + "; alpha must be finite and > 0 (Assumption 3)");
  return alpha;
}

double Plant::bristle_alpha(double x_um, double v_um_s) const { return alpha_at(x_um, v_um_s); }

// The hot-path form (inlined into the substep): eq. (4) from the table, or the override.
[[gnu::always_inline]] inline double Plant::alpha_at(double x_um, double v_um_s) const {
  if (!alpha_is_eq4_) [[unlikely]]
    return alpha_from_override(x_um, v_um_s);
  // Eq. (4): alpha = sigma0 / g(v), g = fc + (fs - fc) exp(-(v/dxs)^2), 1/g from the table.
  const double t = std::abs(v_um_s) * stribeck_scale_;
  if (!(t < kStribeckIntervals)) return sigma0_ / fc_;
  const int i = static_cast<int>(t);
  const double f = t - i;
  const double* node = stribeck_table_.data() + 2 * i;
  const double f2 = f * f;
  const double f3 = f2 * f;
  const double inverse_g = (2.0 * f3 - 3.0 * f2 + 1.0) * node[0] + (f3 - 2.0 * f2 + f) * node[1] +
                           (3.0 * f2 - 2.0 * f3) * node[2] + (f3 - f2) * node[3];
  return sigma0_ * inverse_g;
}

double Plant::bristle_rate_per_s(double x_um, double v_um_s) const { return alpha_at(x_um, v_um_s) * std::abs(v_um_s); }

// dz/dt = v - alpha |v| z is, in the travelled distance s (ds = |v| dt), dz/ds = sgn(v) - alpha z:
//   z(S) = z + (sgn - alpha z) S phi1(alpha S),
// exact for constant alpha and stable for any S. alpha is its mean over the distance by Simpson's
// rule in s (ends and the point where half the distance is covered; for v linear in t the speed
// there is the RMS of the end speeds).
[[gnu::always_inline]] inline Plant::BristleHalf Plant::bristle_along(double z, double sign, double distance_um,
                                                                      double alpha) {
  const double b = alpha * distance_um;
  const double p1 = phi1(b);
  BristleHalf out;
  out.z = z + (sign - alpha * z) * distance_um * p1;
  out.decay = 1.0 - b * p1;                // e^(-b)
  out.dz_dD = 1.0 - sign * alpha * out.z;  // dz/dD at the end (D signed displacement)
  return out;
}

// One half step: v goes from v_begin to v_end with signed displacement D (from the parabola
// through the substep's three velocities). A sign change inside (located on the chord) splits it
// at the reversal: no sgn(0) anywhere (s = 0 when v = 0) and no error from the kink of |v|.
// Also returns dz/dD at the end and dz_end/dz_begin, which the corrector uses.
[[gnu::always_inline]] inline Plant::BristleHalf Plant::bristle_half(double z, double alpha_begin, double alpha_end,
                                                                     double v_begin, double v_end,
                                                                     double displacement_um, double duration_s,
                                                                     double x_um) const {
  constexpr double kInvSqrt2 = 0.70710678118654752;
  if ((v_begin > 0.0 && v_end < 0.0) || (v_begin < 0.0 && v_end > 0.0)) {
    const double a = std::abs(v_begin), b = std::abs(v_end);
    const double alpha_rest = alpha_at(x_um, 0.0);
    const double alpha_before = (alpha_begin + 4.0 * alpha_at(x_um, v_begin * kInvSqrt2) + alpha_rest) * (1.0 / 6.0);
    const double alpha_after = (alpha_rest + 4.0 * alpha_at(x_um, v_end * kInvSqrt2) + alpha_end) * (1.0 / 6.0);
    const double sign_begin = v_begin > 0.0 ? 1.0 : -1.0;
    const BristleHalf before = bristle_along(z, sign_begin, 0.5 * a * a / (a + b) * duration_s, alpha_before);
    BristleHalf after = bristle_along(before.z, -sign_begin, 0.5 * b * b / (a + b) * duration_s, alpha_after);
    after.decay *= before.decay;
    return after;
  }
  const double sign = displacement_um >= 0.0 ? 1.0 : -1.0;
  const double speed_mid = std::sqrt(0.5 * (v_begin * v_begin + v_end * v_end));
  const double alpha = (alpha_begin + 4.0 * alpha_at(x_um, sign * speed_mid) + alpha_end) * (1.0 / 6.0);
  return bristle_along(z, sign, std::abs(displacement_um), alpha);
}

// One substep of the friction: the bristle state over the substep and the mean and change of the
// non-viscous friction force sigma0 z + sigma1 dz, for the rigid body starting at (x, v) with the
// known drive (u - d mean and change).
inline Plant::FrictionStep Plant::friction_substep(const Level& level, double x, double v, double z, double drive,
                                                   double drive_change) {
  const double dt = level.dt_s;
  const double h = 0.5 * dt;
  // Velocity at the middle and end of the substep for a net force with mean g and change dg.
  auto velocities = [&](double g, double dg, double* v_half, double* v_end, double* x_half) {
    const double g_first_half = g - 0.25 * dg;  // mean over [0, dt/2]
    *x_half = level.phi_half[0][0] * x + level.phi_half[0][1] * v + level.gamma_half[0] * g_first_half +
              level.gamma_slope_half[0] * (0.5 * dg);
    *v_half = level.phi_half[1][0] * x + level.phi_half[1][1] * v + level.gamma_half[1] * g_first_half +
              level.gamma_slope_half[1] * (0.5 * dg);
    *v_end = level.phi[1][0] * x + level.phi[1][1] * v + level.gamma[1] * g + level.gamma_slope[1] * dg;
  };
  // Displacements over the two halves for the parabola through v, v_half, v_end.
  auto first_displacement = [&](double v1, double v2) { return h * (5.0 * v + 8.0 * v1 - v2) * (1.0 / 12.0); };
  auto second_displacement = [&](double v1, double v2) { return h * (-v + 8.0 * v1 + 5.0 * v2) * (1.0 / 12.0); };

  // 1. Predictor: the friction force (mean and change) extrapolated from the last two substeps.
  double v_half = 0, v_end = 0, x_half = 0;
  velocities(drive - (2.0 * friction_rest_V_ - friction_rest_prev_V_),
             drive_change - (friction_rest_V_ - friction_rest_prev_V_), &v_half, &v_end, &x_half);
  // 2. Bristles over the two halves, alpha linear in s between its values at the three points.
  const double x_end = x + (v + 4.0 * v_half + v_end) * (dt / 6.0);
  const double alpha_begin = alpha_begin_valid_ ? alpha_begin_ : alpha_at(x, v);
  const double alpha_half = alpha_at(x_half, v_half);
  const double alpha_end = alpha_at(x_end, v_end);
  const double d1 = first_displacement(v_half, v_end);
  const double d2 = second_displacement(v_half, v_end);
  const BristleHalf first = bristle_half(z, alpha_begin, alpha_half, v, v_half, d1, h, x_half);
  const BristleHalf second = bristle_half(first.z, alpha_half, alpha_end, v_half, v_end, d2, h, x_half);

  // 3. Corrector: the velocities again with this force, and z moved to first order in the change
  //    of displacement (dz/dD and the decay carry it; no new exponentials).
  auto rest_force = [&](double z_half_um, double z_end_um, double v_end_um_s, FrictionStep* out) {
    // Mean: Simpson for z, the exact integral of dz. Change: from the end points.
    const double z_mean = (z + 4.0 * z_half_um + z_end_um) * (1.0 / 6.0);
    out->rest_mean_V = sigma0_ * z_mean + sigma1_ * ((z_end_um - z) * level.inv_dt);
    const double rest_begin = sigma0_ * z + sigma1_ * (v - alpha_begin * std::abs(v) * z);
    const double rest_end = sigma0_ * z_end_um + sigma1_ * (v_end_um_s - alpha_end * std::abs(v_end_um_s) * z_end_um);
    out->rest_change_V = rest_end - rest_begin;
    out->z_end_um = z_end_um;
  };
  FrictionStep step;
  rest_force(first.z, second.z, v_end, &step);
  double v_half_c = 0, v_end_c = 0, x_half_c = 0;
  velocities(drive - step.rest_mean_V, drive_change - step.rest_change_V, &v_half_c, &v_end_c, &x_half_c);
  const double z_half_c = first.z + first.dz_dD * (first_displacement(v_half_c, v_end_c) - d1);
  double z_end_c =
      second.z + second.decay * (z_half_c - first.z) + second.dz_dD * (second_displacement(v_half_c, v_end_c) - d2);
  // Lemma 1: |z| <= 1/alpha_min = fs/sigma0 is invariant; the linear shift must not step out.
  if (alpha_is_eq4_) z_end_c = std::clamp(z_end_c, -z_bound_um_, z_bound_um_);
  rest_force(z_half_c, z_end_c, v_end_c, &step);

  friction_rest_prev_V_ = friction_rest_V_;
  friction_rest_V_ = step.rest_mean_V;
  alpha_begin_ = alpha_end;  // at the predicted end velocity: off by the corrector's tiny change
  alpha_begin_valid_ = true;
  return step;
}

void Plant::advance(double u_V) {
  if (!std::isfinite(u_V))
    throw std::domain_error("Plant::advance: non-finite input u = " + text(u_V) + " V at t = " + text(time_s()) + " s");
  advance_impl(u_V, u_V);
}

void Plant::advance_ramp(double u_begin_V, double u_end_V) {
  if (!std::isfinite(u_begin_V) || !std::isfinite(u_end_V))
    throw std::domain_error("Plant::advance_ramp: non-finite input u = " + text(u_begin_V) + " .. " + text(u_end_V) +
                            " V at t = " + text(time_s()) + " s");
  advance_impl(u_begin_V, u_end_V);
}

// The fine level where the friction is hard to integrate: a velocity reversal that moves the
// bristles by more than a small part of their range, or a change of alpha along the sample
// (Stribeck curve). Decided from the velocity predicted at the end of the sample.
bool Plant::needs_fine_level(double drive_V) const {
  const double T = sample_period_s_;
  const double accel = (drive_V - friction_rest_V_ - sigma2_ * v_um_s_) * params_.rigid.inverse_mass_um_per_V_s2;
  const double v_end = v_um_s_ + accel * T;
  const double alpha_begin = alpha_begin_valid_ ? alpha_begin_ : alpha_at(x_um_, v_um_s_);
  const double alpha_end = alpha_at(x_um_, v_end);
  const double speed = std::max(std::abs(v_um_s_), std::abs(v_end));
  const bool reversal = (v_um_s_ > 0.0) != (v_end > 0.0);
  if (reversal && std::max(alpha_begin, alpha_end) * speed * T > 1e-3) return true;
  return std::abs(alpha_end - alpha_begin) > 1e-3 * std::min(alpha_begin, alpha_end);
}

void Plant::advance_impl(double u_begin_V, double u_end_V) {
  if (change_pending_ && sample_count_ >= change_sample_) [[unlikely]]
    apply_friction_change();
  const double d_begin = d_now_V_;
  const double d_end = external_d_V_ + (force_noise_ ? force_noise_->next() : 0.0);
  d_now_V_ = d_end;

  const double drive_begin = u_begin_V - d_begin;               // u - d at the start of the period
  const double drive_change = (u_end_V - d_end) - drive_begin;  // its change over the period
  const bool fine = !friction_on_ || needs_fine_level(drive_begin + 0.5 * drive_change);
  const Level& level = levels_[fine ? 0 : 1];
  if (fine && friction_on_) ++fine_samples_;
  const int n = level.substeps;
  const double inv_n = 1.0 / n;
  const double slope = drive_change * inv_n;  // change over one substep

  double x = x_um_;
  double v = v_um_s_;
  double z = z_um_;
  const double x0 = x;
  const double v0 = v;
  for (int j = 0; j < n; ++j) {
    const double drive = drive_begin + drive_change * ((j + 0.5) * inv_n);  // u - d at the midpoint
    // Net force on the rigid body over the substep, linear in time: mean g and change g_change.
    double g = drive;
    double g_change = slope;
    if (friction_on_) {
      const FrictionStep step = friction_substep(level, x, v, z, drive, slope);
      g = drive - step.rest_mean_V;
      g_change = slope - step.rest_change_V;
      z = step.z_end_um;
    }
    // Linear parts, exact for a net force linear over the substep.
    const double x_new =
        level.phi[0][0] * x + level.phi[0][1] * v + level.gamma[0] * g + level.gamma_slope[0] * g_change;
    const double v_new =
        level.phi[1][0] * x + level.phi[1][1] * v + level.gamma[1] * g + level.gamma_slope[1] * g_change;
    x = x_new;
    v = v_new;
    net_force_V_[static_cast<std::size_t>(j)] = g;
    net_force_change_V_[static_cast<std::size_t>(j)] = g_change;
  }
  x_um_ = x;
  v_um_s_ = v;
  z_um_ = z;
  if (modes_on_) (this->*update_modes_)(level, x0, v0);
  ++sample_count_;
  check_finite_state();
}

template <int N>
void Plant::update_modes(const Level& level, double x0_um, double v0_um_s) {
  using Vector = Eigen::Matrix<double, N, 1>;
  Eigen::Map<Vector> q(q_.data());
  Vector next = Eigen::Map<const Eigen::Matrix<double, N, N>>(level.phi_qq.data()).lazyProduct(q);
  next +=
      Eigen::Map<const Vector>(level.phi_qx.data()) * x0_um + Eigen::Map<const Vector>(level.phi_qv.data()) * v0_um_s;
  for (int j = 0; j < level.substeps; ++j) {
    const auto offset = static_cast<std::ptrdiff_t>(j) * N;
    next += Eigen::Map<const Vector>(level.gamma_q.data() + offset) * net_force_V_[static_cast<std::size_t>(j)] +
            Eigen::Map<const Vector>(level.gamma_slope_q.data() + offset) *
                net_force_change_V_[static_cast<std::size_t>(j)];
  }
  q = next;
}

Eigen::VectorXd Plant::mode_state() const {
  Eigen::VectorXd out(mode_states_);
  for (int i = 0; i < mode_states_; ++i) out(i) = q_[static_cast<std::size_t>(i)];
  return out;
}

void Plant::check_finite_state() const {
  // NaN or Inf anywhere makes the sum non-finite. The modes are a stable filter of x and start
  // finite (set_state checks), so x covers them.
  if (!std::isfinite(x_um_ + v_um_s_ + z_um_)) [[unlikely]]
    throw std::domain_error("Plant: state became non-finite at t = " + text(time_s()) + " s (x = " + text(x_um_) +
                            " um, v = " + text(v_um_s_) + " um/s, z = " + text(z_um_) + ")");
}

double Plant::position_um() const {
  double y = output_x_ * x_um_;
  for (int i = 0; i < mode_states_; ++i) y += output_q_[static_cast<std::size_t>(i)] * q_[static_cast<std::size_t>(i)];
  return y;
}

double Plant::friction_V() const {
  if (!friction_on_) return 0.0;
  const double dz = v_um_s_ - bristle_rate_per_s(x_um_, v_um_s_) * z_um_;
  return sigma0_ * z_um_ + sigma1_ * dz + sigma2_ * v_um_s_;
}

void Plant::set_external_disturbance_V(double d_V) {
  if (!std::isfinite(d_V))
    throw std::domain_error("Plant::set_external_disturbance_V: non-finite d = " + text(d_V) + " V");
  external_d_V_ = d_V;
}

void Plant::set_state(double x_um, double v_um_s, double z_um, const Eigen::Ref<const Eigen::VectorXd>& mode_state) {
  if (!std::isfinite(x_um) || !std::isfinite(v_um_s) || !std::isfinite(z_um) || !mode_state.allFinite())
    throw std::domain_error("Plant::set_state: non-finite state");
  if (mode_state.size() != mode_states_)
    throw std::invalid_argument("Plant::set_state: mode state has " + std::to_string(mode_state.size()) +
                                " entries, the plant has " + std::to_string(mode_states_));
  x_um_ = x_um;
  v_um_s_ = v_um_s;
  z_um_ = friction_on_ ? z_um : 0.0;
  q_.fill(0.0);
  for (int i = 0; i < mode_states_; ++i) q_[static_cast<std::size_t>(i)] = mode_state(i);
  // The predictor's history: the friction force (without sigma2 dx) of this state, held.
  friction_rest_V_ =
      friction_on_ ? sigma0_ * z_um_ + sigma1_ * (v_um_s_ - bristle_rate_per_s(x_um_, v_um_s_) * z_um_) : 0.0;
  friction_rest_prev_V_ = friction_rest_V_;
  alpha_begin_valid_ = false;
}

}  // namespace hddservo::sim

// The double-precision twin of ServoLoop: the same discrete-time equations (firmware/control/*.hpp
// state them), in double, from the same parameter set. Used only by tests and tools to measure
// the fixed-point error instead of guessing it.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <utility>

#include "app/loop_config.hpp"
#include "control/reference.hpp"
#include "control/signals.hpp"
#include "params/param_table.hpp"

namespace hddservo::twin {

using params::ParamId;

template <ParamId Id>
double param(const params::ParamSet& set) {
  constexpr std::size_t i = params::kIndex<Id>;
  return std::ldexp(static_cast<double>(set.raw[i]), -params::kParamTable[i].frac_bits);
}

struct TwinEstimates {
  double sigma_hat = 0;
  double m_hat = 0;
  double phi_hat = 0;
  double c_hat = 0;        // Coulomb level
  double theta_hat = 0;    // integral action in r
  double theta_other = 0;  // the other approach direction's theta^ (nn_theta_dirs)
  std::array<double, control::kMaxNodes> w_hat{};
};

struct TwinSample {
  double x_um = 0, v_um_s = 0, x_d = 0, dx_d = 0, ddx_d = 0, e = 0, r = 0;
  double u_V = 0;         // saturated command
  double dac_counts = 0;  // u in DAC counts, unrounded
};

class TwinLoop {
 public:
  explicit TwinLoop(const params::ParamSet& set) : p_(set) { (void)app::derive_loop_config(set, config_); }

  const TwinEstimates& estimates() const { return est_; }
  double pid_integrator_V() const { return integrator_; }

  TwinSample step(std::int32_t adc_counts) {
    constexpr double T = 1e-4;
    TwinSample s{};
    const double counts = std::clamp<double>(adc_counts, -32768, 32767);
    s.x_um = counts * param<ParamId::ldv_sensitivity>(p_) * 10.0 / 32768.0;
    if (!started_) {
      last_x_ = s.x_um;
      started_ = true;
    }
    const double a = 1.0 - std::exp(-2.0 * std::numbers::pi * param<ParamId::velocity_cutoff>(p_) * T);
    const double d = (s.x_um - last_x_) / T;
    last_x_ = s.x_um;
    v_ += a * (d - v_);
    s.v_um_s = v_;

    const double A = param<ParamId::ref_amplitude>(p_);
    const double f = param<ParamId::ref_freq>(p_);
    const double offset = param<ParamId::ref_offset>(p_);
    // The same 32-bit phase as the firmware (its frequency resolution is part of the law).
    const double angle = 2.0 * std::numbers::pi * std::ldexp(static_cast<double>(phase_), -32);
    const double w = std::numbers::pi * f;
    switch (p_.get<ParamId::ref_type>()) {
      case 1:
        s.x_d = offset + A * std::sin(angle);
        s.dx_d = A * w * std::cos(angle);
        s.ddx_d = -A * w * w * std::sin(angle);
        break;
      case 2:
        s.x_d = offset + (phase_ < 0x80000000u ? A : 0.0);
        break;
      default:
        s.x_d = offset;
    }
    phase_ += control::phase_step_from_freq(p_.get<ParamId::ref_freq>());
    // theta^'s condition "the reference holds still" is the firmware's test of its quantised dx_d
    // against 0, which a sine's turnaround sample can round to: a rounding decision, not part of
    // the law's arithmetic, so the twin takes it from the firmware's reference generator.
    {
      control::Position_um x_d;
      control::Velocity_um_s dx_d;
      control::Accel_um_s2 ddx_d;
      reference_.next(config_.reference, x_d, dx_d, ddx_d);
      reference_still_ = dx_d.raw == 0 && ddx_d.raw == 0;
      x_d_raw_ = x_d.raw;
    }

    const double u_max = param<ParamId::dac_full_scale>(p_) * 32767.0 / 32768.0;
    const double e = s.x_um - s.x_d;
    const double de = s.v_um_s - s.dx_d;
    s.e = e;
    double u = 0;
    switch (p_.get<ParamId::controller>()) {
      case 1:
        u = pid_step(e, de, u_max, T);
        break;
      case 2:
        u = nn_step(s, e, de, u_max, T);
        break;
      default:
        break;
    }
    s.u_V = u;
    s.dac_counts = u * 32768.0 / param<ParamId::dac_full_scale>(p_);
    return s;
  }

 private:
  double pid_step(double e, double de, double u_max, double T) {
    const double u_unsat = -(param<ParamId::pid_kp>(p_) * e + integrator_ + param<ParamId::pid_kd>(p_) * de);
    const double u = std::clamp(u_unsat, -u_max, u_max);
    const double increment = T * param<ParamId::pid_ki>(p_) * e;
    const bool held = (u_unsat > u_max && increment < 0) || (u_unsat < -u_max && increment > 0);
    const double limit = param<ParamId::pid_integrator_limit>(p_);
    if (!held) integrator_ = std::clamp(integrator_ + increment, -limit, limit);
    return u;
  }

  double nn_step(TwinSample& s, double e, double de, double u_max, double T) {
    const double lambda = param<ParamId::nn_lambda>(p_);
    // Seek mode: lambda e limited to V_seek = alpha u_max / (m_nom lambda) (docs/control.md).
    const double alpha = param<ParamId::nn_seek_accel>(p_), m_nom = param<ParamId::nominal_mass>(p_);
    const double v_seek = alpha > 0 && m_nom > 0 && lambda > 0
                              ? alpha * param<ParamId::dac_full_scale>(p_) / (m_nom * lambda)
                              : std::numeric_limits<double>::infinity();
    const bool seek = std::abs(lambda * e) > v_seek;
    const double lambda_e = seek ? std::copysign(v_seek, e) : lambda * e;
    const double r = de + lambda_e;
    const double ddx_r = seek ? s.ddx_d : s.ddx_d - lambda * de;
    s.r = r;

    // RBF grid.
    const int nx = p_.get<ParamId::rbf_nx>();
    const int nv = p_.get<ParamId::rbf_nv>();
    const double x_min = param<ParamId::rbf_x_min>(p_), x_max = param<ParamId::rbf_x_max>(p_);
    const double v_min = param<ParamId::rbf_v_min>(p_), v_max = param<ParamId::rbf_v_max>(p_);
    const double bx = param<ParamId::rbf_width_x>(p_), bv = param<ParamId::rbf_width_v>(p_);
    std::array<double, control::kMaxNodes> S{};
    for (int i = 0; i < nx; ++i) {
      const double cx = nx == 1 ? x_min : x_min + (x_max - x_min) * i / (nx - 1);
      const double gx = std::exp(-std::pow((s.x_um - cx) / bx, 2));
      for (int j = 0; j < nv; ++j) {
        const double cv = nv == 1 ? v_min : v_min + (v_max - v_min) * j / (nv - 1);
        const double gv = std::exp(-std::pow((s.v_um_s - cv) / bv, 2));
        S[static_cast<std::size_t>(i * nv + j)] = gx * gv;
      }
    }
    const int nodes = nx * nv;
    double ws = 0;
    for (int n = 0; n < nodes; ++n) ws += est_.w_hat[static_cast<std::size_t>(n)] * S[static_cast<std::size_t>(n)];
    const double phi_b = param<ParamId::nn_boundary_layer>(p_);
    const double sw = phi_b == 0 ? (r > 0 ? 1.0 : (r < 0 ? -1.0 : 0.0)) : std::clamp(r / phi_b, -1.0, 1.0);
    const double psi = std::clamp(s.dx_d / param<ParamId::nn_coulomb_layer>(p_), -1.0, 1.0);
    const double u_unsat = -param<ParamId::nn_k>(p_) * r + est_.sigma_hat * s.v_um_s + est_.m_hat * ddx_r -
                           (ws + est_.phi_hat) * sw + est_.c_hat * psi - est_.theta_hat;
    const double u = std::clamp(u_unsat, -u_max, u_max);

    const double abs_r = std::abs(r);
    const double k_sigma = param<ParamId::nn_k_sigma>(p_), k_m = param<ParamId::nn_k_m>(p_);
    const double k_phi = param<ParamId::nn_k_phi>(p_), gamma = param<ParamId::nn_gamma>(p_);
    if (std::abs(lambda * e) <= v_seek / 2) {  // sigma^ and m^ held far from the target (docs/control.md)
      est_.sigma_hat -= T * k_sigma * (s.v_um_s * r + param<ParamId::nn_sigma_sigma>(p_) * est_.sigma_hat);
      est_.m_hat -= T * k_m * (ddx_r * r + param<ParamId::nn_sigma_m>(p_) * est_.m_hat);
    }
    est_.phi_hat += T * k_phi * (abs_r - param<ParamId::nn_sigma_phi>(p_) * est_.phi_hat);
    // Projection onto [0, phi_max] (docs/control.md: departure from eq. 17); 0 means the DAC range.
    const double phi_max = param<ParamId::nn_phi_max>(p_) > 0 ? param<ParamId::nn_phi_max>(p_) : u_max;
    if (est_.phi_hat > phi_max) est_.phi_hat = phi_max;
    // Coulomb level and integral action (docs/control.md: not in the paper), bounded by the DAC range.
    const double fmax = param<ParamId::nn_coulomb_fmax>(p_);
    const bool tone_too_fast = p_.get<ParamId::ref_type>() == 1 && fmax > 0 && param<ParamId::ref_freq>(p_) > 2 * fmax;
    const double k_c = tone_too_fast ? 0.0 : param<ParamId::nn_k_c>(p_);  // c^ held on a fast tone
    est_.c_hat = std::clamp(est_.c_hat - T * k_c * r * psi, 0.0, u_max);
    const double dx_r = s.dx_d - lambda_e;
    // Only while the reference holds still (reference_still_, from the firmware's quantised dx_d).
    const double rho =
        !reference_still_
            ? 0.0
            : 1.0 - std::min(1.0, std::max(std::abs(dx_r), std::abs(s.v_um_s)) / param<ParamId::nn_theta_gate>(p_));
    // theta^ per direction of the last reference step (nn_theta_dirs): the firmware's quantised
    // x_d decides when a step happened, as it decides reference_still_.
    if (reference_still_ && p_.get<ParamId::nn_theta_dirs>() != 0 && x_d_raw_ != last_x_d_raw_) {
      const int dir = x_d_raw_ > last_x_d_raw_ ? 1 : -1;
      last_x_d_raw_ = x_d_raw_;
      if (dir != direction_) {
        direction_ = dir;
        std::swap(est_.theta_hat, est_.theta_other);
      }
    }
    const double step_theta = T * param<ParamId::nn_k_theta>(p_) * rho * r;
    const bool held = (u_unsat > u_max && step_theta < 0) || (u_unsat < -u_max && step_theta > 0);
    if (!held) est_.theta_hat = std::clamp(est_.theta_hat + step_theta, -u_max, u_max);
    const double sigma_w = param<ParamId::nn_sigma_w>(p_);
    for (int n = 0; n < nodes; ++n) {
      auto& w = est_.w_hat[static_cast<std::size_t>(n)];
      w += T * gamma * (S[static_cast<std::size_t>(n)] * abs_r - sigma_w * w);
    }
    return u;
  }

  params::ParamSet p_;
  app::LoopConfig config_{};
  control::ReferenceGenerator reference_;
  bool reference_still_ = false;
  std::int32_t x_d_raw_ = 0, last_x_d_raw_ = 0;
  int direction_ = 0;
  bool started_ = false;
  double last_x_ = 0;
  double v_ = 0;
  std::uint32_t phase_ = 0;
  double integrator_ = 0;
  TwinEstimates est_{};
};

}  // namespace hddservo::twin

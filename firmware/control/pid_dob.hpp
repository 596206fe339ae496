// Benchmark baseline (docs/benchmark.md): the PID of control/pid.hpp with a disturbance observer,
// the HDD industry's usual friction and bias compensation. The nominal plant is the double
// integrator m_nom ddx = u - d; the observer estimates d (friction, bias, force noise) in volts
// and adds it to the command.
//
//   a_k     = (v_k - v_{k-1}) / T                        acceleration from the velocity estimate
//   uf_k    = p uf_{k-1} + a (u_{k-2} + u_{k-3}) / 2     the commands through the same path
//   delta_k = uf_k - m_nom a_k                           raw estimate of d
//   dhat_k  = dhat_{k-1} + q (delta_k - dhat_{k-1})      Q filter, first order
//   u_k     = sat_DAC( -(kp e_k + I_k + kd de_k) + dhat_k ),  |dhat| <= u_max
//
// Why those delays: with the one-sample computational delay, u_{k-2} is held over [t_{k-1}, t_k];
// the ZOH double integrator gives (x_k - 2 x_{k-1} + x_{k-2}) / T^2 = (u_{k-2} + u_{k-3}) / (2 m);
// the velocity estimator's low-pass (a, p = 1 - a, control/velocity_estimator.hpp) filters
// (v_k - v_{k-1}) / T, so the commands pass through the same low-pass: delta = d (filtered) exactly
// on the nominal double integrator. Q(z) = q / (1 - (1 - q) z^-1), q = 1 - exp(-2 pi f_Q T):
// f_Q = dob_cutoff, chosen so that the loop meets the robustness targets (docs/benchmark.md,
// docs/control.md). The PID integrator and its conditional integration stay as in pid.hpp.
#pragma once

#include "control/control_input.hpp"
#include "control/pid.hpp"
#include "control/signals.hpp"
#include "fixed/typed.hpp"

namespace hddservo::control {

struct PidDobConfig {
  PidConfig pid;
  fixed::Gain<Velocity_um_s, Volts> mass_per_T;  // v_k - v_{k-1} -> V: m_nom / T
  Unit lp_gain{};                                // a of the velocity estimator
  Unit lp_pole{};                                // 1 - a
  Unit q_gain{};                                 // q
};

struct PidDobSignals {
  Volts dhat{};
};

class PidDobController {
 public:
  void reset() {
    pid_.reset();
    u1_ = u2_ = u3_ = uf_ = dhat_ = Volts{};
    v_prev_ = Velocity_um_s{};
    started_ = false;
  }
  VoltsWide integrator() const { return pid_.integrator(); }
  const PidDobSignals& signals() const { return sig_; }

  Volts step(const ControlInput& in, const PidDobConfig& c) {
    using fixed::narrow_sat;
    using fixed::round_sat;
    using fixed::round_to;
    if (!started_) {  // the first sample has no previous velocity: no acceleration spike
      v_prev_ = in.v;
      started_ = true;
    }
    // Observer: each product with a Unit coefficient rounded once.
    uf_ = round_sat<Volts>(uf_ * c.lp_pole + fixed::mean_of(u2_, u3_) * c.lp_gain);
    const fixed::WideOf<Volts> accel_force = fixed::apply(c.mass_per_T, in.v - v_prev_);
    v_prev_ = in.v;
    const Volts delta = narrow_sat<Volts>(fixed::widen(uf_) - accel_force);
    const Volts dhat = fixed::clamp_symmetric(
        narrow_sat<Volts>(fixed::widen(dhat_) + round_to<Volts>((delta - dhat_) * c.q_gain)), c.pid.u_max);
    dhat_ = dhat;

    const Position_um e = in.x - in.x_d;
    const Velocity_um_s de = in.v - in.dx_d;
    const Volts u = pid_.close(e, de, PidController::proportional_derivative(e, de, c.pid), fixed::widen(dhat), c.pid);
    u3_ = u2_;
    u2_ = u1_;
    u1_ = u;
    sig_.dhat = dhat;
    return u;
  }

 private:
  PidController pid_;
  Volts u1_{}, u2_{}, u3_{};  // commands of samples k-1, k-2, k-3, as sent
  Volts uf_{}, dhat_{};
  Velocity_um_s v_prev_{};
  bool started_ = false;
  PidDobSignals sig_{};
};

}  // namespace hddservo::control

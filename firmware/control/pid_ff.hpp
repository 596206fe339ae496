// Benchmark baseline (docs/benchmark.md): the PID of control/pid.hpp plus the two standard
// feedforward terms the adaptive NN law has and the PID lacks.
//
//   u_k = sat_DAC( -(kp e_k + I_k + kd de_k) + m_nom ddx_d,k + fc_ff sw_k )
//   sw_k = -sat(r_k / Phi),  r_k = de_k + (kp/kd) e_k   (ff_signal 0: the NN's switching signal; with
//                                                       kp = k lambda, kd = k it is the NN's r)
//   sw_k = +sat(dx_d,k / Phi)                           (ff_signal 1: the reference velocity, pure feedforward)
//   I_k+1 as in pid.hpp (conditional integration on the command including the feedforward)
//
// m_nom ddx_d is acceleration feedforward with the drive's nominal mass; fc_ff sw is a fixed
// Coulomb feedforward with the value the NN's projection gives phi^ (nn_phi_max = 6 mV): the same
// prior, fixed instead of adapted. r / Phi = (kp e + kd de) / (kd Phi): one commit-time gain.
#pragma once

#include "control/control_input.hpp"
#include "control/pid.hpp"
#include "control/signals.hpp"
#include "fixed/typed.hpp"

namespace hddservo::control {

struct PidFfConfig {
  PidConfig pid;
  fixed::Gain<Accel_um_s2, Volts> mass_accel;              // ddx_d -> V: m_nom
  Volts coulomb{};                                         // fc_ff
  fixed::Gain<Volts, Unit> inv_layer_of_pd;                // ff_signal 0: kp e + kd de -> r / Phi: 1 / (kd Phi)
  fixed::Gain<Velocity_um_s, Unit> inv_layer_of_velocity;  // ff_signal 1: dx_d -> dx_d / Phi: 1 / Phi
  bool reference_velocity = false;
};

struct PidFfSignals {
  Volts feedforward{};  // m_nom ddx_d + fc_ff sw
};

class PidFfController {
 public:
  void reset() { pid_.reset(); }
  VoltsWide integrator() const { return pid_.integrator(); }
  const PidFfSignals& signals() const { return sig_; }

  Volts step(const ControlInput& in, const PidFfConfig& c) {
    const Position_um e = in.x - in.x_d;
    const Velocity_um_s de = in.v - in.dx_d;
    const fixed::WideOf<Volts> pd = PidController::proportional_derivative(e, de, c.pid);
    // sat(. / Phi), clamped before the sign flip (apply saturates at the int64 limits for extreme
    // gains); -sat(r / Phi) on r, +sat(dx_d / Phi) on the reference velocity.
    constexpr auto kOne = fixed::WideOf<Unit>::from_raw(fixed::one<Unit>().raw);
    const fixed::WideOf<Unit> sw =
        c.reference_velocity
            ? fixed::clamp_symmetric(fixed::apply(c.inv_layer_of_velocity, in.dx_d), kOne)
            : -fixed::clamp_symmetric(fixed::apply(c.inv_layer_of_pd, fixed::narrow_sat<Volts>(pd)), kOne);
    // |m_nom ddx_d| < 2^35 and |fc_ff sw| <= 2^31 in Q27.
    const fixed::WideOf<Volts> feedforward =
        fixed::apply(c.mass_accel, in.ddx_d) + fixed::round_to<Volts>(c.coulomb * fixed::narrow_in_range<Unit>(sw));
    sig_.feedforward = fixed::narrow_sat<Volts>(feedforward);
    return pid_.close(e, de, pd, feedforward, c.pid);
  }

 private:
  PidController pid_;
  PidFfSignals sig_{};
};

}  // namespace hddservo::control

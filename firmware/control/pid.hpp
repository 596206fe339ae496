// The paper's baseline: PID with a filtered derivative and anti-windup, same sign convention as
// the adaptive law (e = x - x_d, u = -(...)).
//
//   u_k = sat_DAC( -(kp e_k + I_k + kd de_k) ),  de_k = v_k - dx_d,k
//   I_k+1 = clamp(I_k + T ki e_k, +-I_max)  unless u_k is saturated and the increment would
//           push it further into saturation (conditional integration)
//
// The derivative acts on de from the velocity estimator, whose first-order low-pass is the
// derivative filter; dx_d is the reference's exact derivative, so a step demand gives no
// derivative kick. With kp = k lambda, kd = k the PID has the linear part of the NN law
// (-k r = -k (de + lambda e)) plus an integrator: the same crossover, a fair comparison.
#pragma once

#include "control/control_input.hpp"
#include "control/signals.hpp"
#include "fixed/mul.hpp"
#include "fixed/typed.hpp"

// Inlined into ServoLoop::step on ARMv7-M (no call overhead); out of line on ARMv6-M, where its
// locals would grow the step's frame, on the sample interrupt's stack path (docs/targets.md, "The
// step outside the controller law").
#if defined(__ARM_ARCH_6M__)
#define HDDSERVO_PID_INLINE
#else
#define HDDSERVO_PID_INLINE HDDSERVO_INLINE
#endif

namespace hddservo::control {

struct PidConfig {
  Gain_V_per_um kp{};
  fixed::Gain<Position_um, VoltsWide> integral_gain;  // e -> I: T ki
  Gain_V_s_per_um kd{};
  VoltsWide integrator_limit{};
  Volts u_max{};
};

struct PidSignals {
  Position_um e{};
  Velocity_um_s de{};
  Volts u_unsaturated{};
  Volts u{};
  bool integrator_held = false;
};

class PidController {
 public:
  void reset() { integrator_ = {}; }
  VoltsWide integrator() const { return integrator_; }
  const PidSignals& signals() const { return sig_; }

  HDDSERVO_PID_INLINE Volts step(const ControlInput& in, const PidConfig& c) {
    const Position_um e = in.x - in.x_d;
    const Velocity_um_s de = in.v - in.dx_d;
    return close(e, de, proportional_derivative(e, de, c), fixed::WideOf<Volts>{}, c);
  }

  // kp e + kd de, each product rounded to Volts: below 2^38 in Q27 each.
  HDDSERVO_INLINE static fixed::WideOf<Volts> proportional_derivative(Position_um e, Velocity_um_s de,
                                                                      const PidConfig& c) {
    return fixed::round_to<Volts>(c.kp * e) + fixed::round_to<Volts>(c.kd * de);
  }

  // u = sat_DAC(-(pd + I) + added), with conditional integration on that command: the PID itself
  // (added = 0) and the benchmark baselines, which add their feedforward or disturbance estimate
  // (|added| < 2^35 in Q27: the sum cannot overflow).
  HDDSERVO_INLINE Volts close(Position_um e, Velocity_um_s de, fixed::WideOf<Volts> pd, fixed::WideOf<Volts> added,
                              const PidConfig& c) {
    const fixed::WideOf<Volts> sum = pd + fixed::floor_to<Volts>(integrator_) - added;
    const Volts u_unsat = fixed::narrow_sat<Volts>(-sum);
    const Volts u = fixed::clamp_symmetric(u_unsat, c.u_max);  // u_max >= 0

    // Conditional integration: u = -(... + I), so a positive increment lowers u.
    const fixed::WideOf<VoltsWide> increment = fixed::apply(c.integral_gain, e);
    const bool pushes_up = increment.raw < 0;
    const std::int32_t u_max = c.u_max.raw;
    const bool held = (u_unsat.raw > u_max && pushes_up) || (u_unsat.raw < -u_max && !pushes_up && increment.raw != 0);
    if (!held) integrator_ = fixed::clamp_symmetric(fixed::add_sat_fast(integrator_, increment), c.integrator_limit);
    // Field by field: a PidSignals temporary is copied with memcpy on ARMv6-M.
    sig_.e = e;
    sig_.de = de;
    sig_.u_unsaturated = u_unsat;
    sig_.u = u;
    sig_.integrator_held = held;
    return u;
  }

 private:
  VoltsWide integrator_{};
  PidSignals sig_{};
};

}  // namespace hddservo::control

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

// Inlined into ServoLoop::step on ARMv7-M (9 instructions of call overhead less); out of line
// on ARMv6-M, where its locals would grow the step's frame by 16 B, and the NN path's stack depth
// with it (servo_service's worst case is within 2 KiB by less than that).
#if defined(__ARM_ARCH_6M__)
#define HDDSERVO_PID_INLINE
#else
#define HDDSERVO_PID_INLINE HDDSERVO_INLINE
#endif

namespace hddservo::control {

struct PidConfig {
  Q32<28> kp{};                     // V/um
  fixed::ScaledGain integral_gain;  // e (Q24) -> I (Q59): T ki
  Q32<38> kd{};                     // V s/um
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
    using fixed::mul_round;
    const Position_um e = in.x - in.x_d;
    const Velocity_um_s de = in.v - in.dx_d;
    // Three terms, each below 2^38 in Q27: the sum cannot overflow.
    std::int64_t sum_q27 = mul_round<28 + 24 - 27>(c.kp.raw, e.raw);
    sum_q27 += integrator_.raw >> 32;
    sum_q27 += mul_round<38 + 14 - 27>(c.kd.raw, de.raw);
    const std::int32_t u_unsat = fixed::saturate_to_int32(-sum_q27);
    const std::int32_t u_max = c.u_max.raw;  // >= 0: -u_max does not overflow
    const std::int32_t u = u_unsat > u_max ? u_max : (u_unsat < -u_max ? -u_max : u_unsat);

    // Conditional integration: u = -(... + I), so a positive increment lowers u.
    const std::int64_t increment = fixed::apply32(c.integral_gain, e.raw);
    const bool pushes_up = increment < 0;
    const bool held = (u_unsat > u_max && pushes_up) || (u_unsat < -u_max && !pushes_up && increment != 0);
    if (!held) {
      const std::int64_t next = fixed::add_sat_fast(integrator_.raw, increment);
      const std::int64_t limit = c.integrator_limit.raw;
      integrator_.raw = next > limit ? limit : (next < -limit ? -limit : next);
    }
    // Field by field: a PidSignals temporary is copied with memcpy on ARMv6-M.
    sig_.e = e;
    sig_.de = de;
    sig_.u_unsaturated = Volts::from_raw(u_unsat);
    sig_.u = Volts::from_raw(u);
    sig_.integrator_held = held;
    return Volts::from_raw(u);
  }

 private:
  VoltsWide integrator_{};
  PidSignals sig_{};
};

}  // namespace hddservo::control

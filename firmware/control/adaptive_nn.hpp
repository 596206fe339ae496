// The adaptive neural-network friction compensator of the seed paper, eqs. (7)-(18), at T = 0.1 ms.
//
// Discrete-time law, sample k (x_k measured, v_k = velocity estimate, reference x_d, dx_d, ddx_d):
//   e_k     = x_k - x_d,k                          de_k = v_k - dx_d,k
//   r_k     = de_k + lambda e_k                                             (7)
//   ddx_r,k = ddx_d,k - lambda de_k                                         (8)
//   S_k     = S(x_k, v_k)                          RBF grid, eq. (11)
//   sw_k    = sat(r_k / Phi)  (Phi > 0)  or  sgn(r_k)  (Phi = 0)            boundary layer
//   u_k     = sat_DAC( -k r_k + sigma^_k v_k + m^_k ddx_r,k - (W^_k . S_k + phi^_k) sw_k )   (13)
// then forward-Euler updates, used from sample k+1 on:
//   sigma^_k+1 = sigma^_k - T k_sigma (v_k r_k + sigma_sigma sigma^_k)      (15)
//   m^_k+1     = m^_k     - T k_m (ddx_r,k r_k + sigma_m m^_k)              (16)
//   phi^_k+1   = min(phi_max, phi^_k + T k_phi (|r_k| - sigma_phi phi^_k))  (17), projected
//   W^_k+1     = W^_k     + T gamma (S_k |r_k| - sigma_w W^_k)              (18), Gamma = gamma I
// The projection of phi^ onto [0, phi_max] is not in the paper (docs/control.md says why: with
// sigma-modification alone phi^ ~ <|r|>/sigma_phi vanishes with the error); phi_max = 0 disables it.
// The leakage factors T k sigma must be < 1 (checked when a parameter set is committed), so the
// discrete leakage is a contraction like the continuous one.
#pragma once

#include <array>
#include <cstdint>

#include "control/nn_weights.hpp"
#include "control/rbf_network.hpp"
#include "control/signals.hpp"
#include "fixed/mul.hpp"

namespace hddservo::control {

struct AdaptiveNnConfig {
  Rate_per_s lambda{};
  Q32<38> k{};                    // V s/um
  fixed::WideGain sigma_gain;     // v r (Q28)        -> sigma^ (Q70): T k_sigma
  fixed::WideGain sigma_leak;     // sigma^           -> sigma^: T k_sigma sigma_sigma
  fixed::WideGain mass_gain;      // ddx_r r (Q16)    -> m^ (Q83): T k_m
  fixed::WideGain mass_leak;      // T k_m sigma_m
  fixed::ScaledGain phi_gain;     // |r| (Q14)        -> phi^ (Q59): T k_phi
  fixed::WideGain phi_leak;       // T k_phi sigma_phi
  VoltsWide phi_max{fixed::kInt64Max};  // projection bound of phi^ (departure from eq. 17, docs/control.md)
  fixed::ScaledGain weight_gain;  // |r| (Q14)        -> W^ (Q59), times S_i: T gamma
  fixed::ScaledGain weight_leak;  // high word of W^ (Q27) -> W^ (Q59): T gamma sigma_w 2^32, shift in [1, 31]
  bool pure_sign = false;         // Phi == 0
  fixed::ScaledGain inv_boundary; // r (Q14) -> r / Phi (Q30)
  Volts u_max{};                  // DAC range
  RbfConfig rbf;
};

struct AdaptiveNnEstimates {
  SigmaHat sigma_hat{};
  MassHat m_hat{};
  VoltsWide phi_hat{};
  std::array<VoltsWide, kMaxNodes> w_hat{};
};

// What one sample computed, for telemetry, replay and the twin comparison.
struct AdaptiveNnSignals {
  Position_um e{};
  Velocity_um_s r{};
  Accel_um_s2 ddx_r{};
  Volts u_unsaturated{};
  Volts u{};
  Volts friction_term{};  // (W^ . S + phi^) sw
};

struct ControlInput {
  Position_um x{};
  Velocity_um_s v{};
  Position_um x_d{};
  Velocity_um_s dx_d{};
  Accel_um_s2 ddx_d{};
};

class AdaptiveNnController {
 public:
  void reset() { est_ = AdaptiveNnEstimates{}; }
  const AdaptiveNnEstimates& estimates() const { return est_; }
  AdaptiveNnEstimates& estimates() { return est_; }
  const AdaptiveNnSignals& signals() const { return sig_; }
  // The node outputs S of the last sample (formed on request from the per-axis Gaussians).
  RbfOutputs rbf_outputs(const RbfConfig& c) const { return node_outputs(c, gx_, gv_); }

  // One sample: returns the saturated command; with adapt == false the estimates stay frozen.
  Volts step(const ControlInput& in, const AdaptiveNnConfig& c, bool adapt = true) {
    using fixed::mul_round;
    const Position_um e = in.x - in.x_d;
    const Velocity_um_s de = in.v - in.dx_d;
    const Velocity_um_s r = de + Velocity_um_s::from_raw(fixed::sat32(mul_round<16 + 24 - 14>(c.lambda.raw, e.raw)));
    const Accel_um_s2 ddx_r = in.ddx_d - Accel_um_s2::from_raw(fixed::sat32(mul_round<16 + 14 - 2>(c.lambda.raw, de.raw)));
    evaluate_rbf_axes(c.rbf, in.x, in.v, gx_, gv_);

    // W^ . S and (if adapting) the weight update, in one pass over the nodes.
    const auto abs_r = static_cast<std::uint32_t>(r.raw < 0 ? -std::int64_t{r.raw} : std::int64_t{r.raw});
    const std::int64_t ws_q53 = adapt ? weights_pass(c, abs_r) : dot_pass(c);
    // The bound W^ . S + phi^ in V, clamped to the Q27 range (+-16 V, far beyond any DAC).
    const std::int32_t bound_q27 = fixed::sat32(fixed::round_shift<53 - 27>(ws_q53) + (est_.phi_hat.raw >> 32));

    std::int32_t sw = 0;  // Q30
    if (c.pure_sign) {
      sw = r.raw > 0 ? (1 << 30) : (r.raw < 0 ? -(1 << 30) : 0);
    } else {
      const std::int64_t ratio = fixed::apply32(c.inv_boundary, r.raw);
      sw = static_cast<std::int32_t>(ratio > (1 << 30) ? (1 << 30) : (ratio < -(1 << 30) ? -(1 << 30) : ratio));
    }
    const std::int64_t friction_q27 = mul_round<30>(bound_q27, sw);  // |.| <= |bound|

    // Each term is below 2^38 in Q27: the sum cannot overflow. sigma^ v and m^ ddx_r are the exact
    // 96-bit products, rounded once (floor(sigma^ v / 2^32) keeps everything the rounding needs).
    std::int64_t u_q27 = -mul_round<38 + 14 - 27>(c.k.raw, r.raw);
    u_q27 += fixed::round_shift<70 + 14 - 27 - 32>(fixed::mulhi_64x32_signed(est_.sigma_hat.raw, in.v.raw));
    u_q27 += fixed::round_shift<83 + 2 - 27 - 32>(fixed::mulhi_64x32_signed(est_.m_hat.raw, ddx_r.raw));
    u_q27 -= friction_q27;
    const Volts u_unsat = Volts::from_raw_sat(u_q27);
    const Volts u = fixed::clamp(u_unsat, -c.u_max, c.u_max);

    sig_.e = e;
    sig_.r = r;
    sig_.ddx_r = ddx_r;
    sig_.u_unsaturated = u_unsat;
    sig_.u = u;
    sig_.friction_term = Volts::from_raw(static_cast<std::int32_t>(friction_q27));

    if (adapt) {
      using fixed::add_sat_fast;
      using fixed::apply_wide;
      using fixed::sub_sat_fast;
      const std::int64_t v_r = fixed::smul(in.v.raw, r.raw);   // Q28
      const std::int64_t a_r = fixed::smul(ddx_r.raw, r.raw);  // Q16
      auto& est = est_;
      est.sigma_hat.raw = sub_sat_fast(est.sigma_hat.raw, add_sat_fast(apply_wide(c.sigma_gain, v_r), apply_wide(c.sigma_leak, est.sigma_hat.raw)));
      est.m_hat.raw = sub_sat_fast(est.m_hat.raw, add_sat_fast(apply_wide(c.mass_gain, a_r), apply_wide(c.mass_leak, est.m_hat.raw)));
      const std::int64_t phi_next = add_sat_fast(est.phi_hat.raw, sub_sat_fast(fixed::apply_u32(c.phi_gain, abs_r), apply_wide(c.phi_leak, est.phi_hat.raw)));
      est.phi_hat.raw = phi_next > c.phi_max.raw ? c.phi_max.raw : phi_next;  // projection onto [0, phi_max] (the leakage keeps phi^ >= 0)
    }
    return u;
  }

 private:
  // One pass over the nx * nv nodes. Returns W^ . S in Q53 (W^ high words Q27 times Gaussians in
  // Q29, inner sums rounded to Q24); with kAdapt also applies (18) to every weight:
  //   W^_ij += T gamma |r| gx_i gv_j - T gamma sigma_w W^_ij
  // Bounds: |W_hi gv29| <= 2^31 2^29, 7 terms < 2^63; inner sum Q24 < 7 2^28; outer 7 terms of
  // gx29 * inner < 49 2^57 < 2^63. No saturation needed anywhere in the dot product.
  // The increment: P = |r| mantissa(T gamma) < 2^62 is cut to 31 bits (P32 = P >> k, exponent
  // kept), q_i = round(P32 gx_i / 2^30) < 2^31 per row, and the node's increment is
  // round(q_i gv_j / 2^s) in Q59, s = shift(T gamma) + 30 - k. s in [1, 31] is the usual case;
  // s > 31 (increments below 2^-29 V) pre-shifts q_i (the result stays within 1 LSB of Q59);
  // s < 1 (increments above 2 V per sample, absurd gains) takes the saturating left shift.
  // The leakage multiplies all 64 bits of W^ (high word signed, low word unsigned), so even a
  // weight far below a DAC LSB keeps decaying like the twin's (to 1 LSB of Q59).
  std::int64_t weights_pass(const AdaptiveNnConfig& c, std::uint32_t abs_r) {
    const std::uint64_t p = fixed::umul(abs_r, static_cast<std::uint32_t>(c.weight_gain.mantissa));  // < 2^62
    const auto p_hi = static_cast<std::uint32_t>(p >> 32);
    int k = 0;  // p >> k < 2^31
    if (p_hi != 0) {
      k = 33 - __builtin_clz(p_hi);
    } else if (static_cast<std::uint32_t>(p) >= (1u << 31)) {
      k = 1;
    }
    const auto p32 = static_cast<std::int32_t>(k == 0 ? static_cast<std::int64_t>(p) : fixed::shr_small(static_cast<std::int64_t>(p), k));
    const int s = c.weight_gain.shift + 30 - k;
    if (s > 31) return update_weights(c, p32, s - 31 > 31 ? 31 : s - 31, 31);
    if (s >= 1) [[likely]] return update_weights(c, p32, 0, s);
    return update_weights_huge(c, p32, s);
  }

  // s in [1, 31]: nn_weights() (control/nn_weights.hpp; in assembly on the Cortex-M cores).
  std::int64_t update_weights(const AdaptiveNnConfig& c, std::int32_t p32, int q_shift, int s) {
    NnWeightFrame f;
    f.leak_m = c.weight_leak.mantissa;
    f.leak_s = c.weight_leak.shift;
    f.leak_ns = 32 - f.leak_s;
    f.leak_half = 1u << (f.leak_s - 1);
    f.s = s;
    f.ns = 32 - s;
    f.inc_half = 1u << (s - 1);
    f.nv = c.rbf.nv;
    f.nx = c.rbf.nx;
    f.gv = &gv_[0].raw;
    f.gx = &gx_[0].raw;
    f.p32 = p32;
    f.q_shift = q_shift;
    return nn_weights(&est_.w_hat[0].raw, f);
  }

  // s < 1 (increments above 2 V per sample): the saturating left shift of the increment.
  std::int64_t update_weights_huge(const AdaptiveNnConfig& c, std::int32_t p32, int s) {
    const std::int32_t nx = c.rbf.nx;
    const std::int32_t nv = c.rbf.nv;
    const std::int32_t leak_m = c.weight_leak.mantissa;
    const int leak_s = c.weight_leak.shift;
    std::int64_t outer = 0;
    VoltsWide* w = est_.w_hat.data();
    for (std::int32_t i = 0; i < nx; ++i) {
      const std::int32_t gx = gx_[static_cast<std::size_t>(i)].raw;
      const auto q = static_cast<std::uint32_t>(fixed::mul_round<30>(p32, gx));  // < 2^31
      std::int64_t inner = 0;
      const Unit* gv = gv_.data();
      for (VoltsWide* const row_end = w + nv; w != row_end; ++w, ++gv) {
        const std::int64_t wv = w->raw;
        const std::int32_t g = gv->raw;
        inner = fixed::smlal(inner, static_cast<std::int32_t>(wv >> 32), g >> 1);
        const std::int64_t leaked = wv - fixed::round_mulhi_64x32(wv, leak_m, leak_s);  // |leak| <= |W|
        const std::uint64_t qg = fixed::umul(q, static_cast<std::uint32_t>(g));  // < 2^61
        w->raw = fixed::add_sat_up(leaked, fixed::shift_left_sat(static_cast<std::int64_t>(qg), -s));
      }
      const auto inner_q24 = static_cast<std::int32_t>(fixed::round_shift<32>(inner));
      outer = fixed::smlal(outer, gx >> 1, inner_q24);
    }
    return outer;
  }

  // W^ . S only (adaptation frozen).
  std::int64_t dot_pass(const AdaptiveNnConfig& c) const {
    std::int64_t outer = 0;
    const VoltsWide* w = est_.w_hat.data();
    for (std::int32_t i = 0; i < c.rbf.nx; ++i) {
      std::int64_t inner = 0;
      for (std::int32_t j = 0; j < c.rbf.nv; ++j, ++w)
        inner = fixed::smlal(inner, static_cast<std::int32_t>(w->raw >> 32), gv_[static_cast<std::size_t>(j)].raw >> 1);
      outer = fixed::smlal(outer, gx_[static_cast<std::size_t>(i)].raw >> 1, static_cast<std::int32_t>(fixed::round_shift<32>(inner)));
    }
    return outer;
  }

  AdaptiveNnEstimates est_{};
  AdaptiveNnSignals sig_{};
  RbfAxisOutputs gx_{};
  RbfAxisOutputs gv_{};
};

}  // namespace hddservo::control

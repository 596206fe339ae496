// The adaptive neural-network friction compensator of the seed paper, eqs. (7)-(18), at T = 0.1 ms.
//
// Discrete-time law, sample k (x_k measured, v_k = velocity estimate, reference x_d, dx_d, ddx_d):
//   e_k     = x_k - x_d,k                          de_k = v_k - dx_d,k
//   l_k     = clamp(lambda e_k, +-V_seek)          seek mode: V_seek = alpha u_max / (m_nom lambda)
//   r_k     = de_k + l_k                                                    (7)
//   ddx_r,k = ddx_d,k - lambda de_k  (ddx_d,k where l_k is clamped)         (8)
//   S_k     = S(x_k, v_k)                          RBF grid, eq. (11)
//   sw_k    = sat(r_k / Phi)  (Phi > 0)  or  sgn(r_k)  (Phi = 0)            boundary layer
//   psi_k   = sat(dx_d,k / Phi_c)                  direction of the reference velocity
//   u_k     = sat_DAC( -k r_k + sigma^_k v_k + m^_k ddx_r,k - (W^_k . S_k + phi^_k) sw_k
//                      + c^_k psi_k - theta^_k )                            (13) + two terms
// then forward-Euler updates, used from sample k+1 on:
//   sigma^_k+1 = sigma^_k - T k_sigma (v_k r_k + sigma_sigma sigma^_k)      (15)  } held while
//   m^_k+1     = m^_k     - T k_m (ddx_r,k r_k + sigma_m m^_k)              (16)  } |lambda e| > V_seek/2
//   phi^_k+1   = min(phi_max, phi^_k + T k_phi (|r_k| - sigma_phi phi^_k))  (17), projected
//   W^_k+1     = W^_k     + T gamma (S_k |r_k| - sigma_w W^_k)              (18), Gamma = gamma I
//   c^_k+1     = clamp(c^_k - T k_c r_k psi_k, 0, u_max)                   Coulomb level (k_c = 0
//                on a sine tone above nn_coulomb_fmax, set at the commit)
//   theta^_k+1 = clamp(theta^_k + T k_theta rho_k r_k, +-u_max)            integral action in r,
//                rho_k = 1 - min(1, max(|l_k|, |v_k|) / Phi_theta), only while the reference holds
//                still (dx_d,k = ddx_d,k = 0; otherwise theta^ is held), and held while the DAC
//                saturates and the increment would push it further (anti-windup); with
//                nn_theta_dirs one theta^ per direction of the last reference step (the other
//                one held: swapped in when the reference steps that way again)
// Not in the paper (docs/control.md says why): the projection of phi^ onto [0, phi_max] (phi_max
// = 0: the DAC range), the Coulomb estimate c^ (a regressor with the friction's sign structure,
// psi, so that the estimate can also go down: it learns the level instead of bounding it),
// theta^ (a constant-force estimate with regressor rho: zero static offset, no windup in slides)
// and the seek mode (a bounded approach velocity the driver can brake from).
// Every bound is the DAC range u_max: more than the driver can push cannot be compensated.
// The leakage factors T k sigma must be < 1 (checked when a parameter set is committed), so the
// discrete leakage is a contraction like the continuous one.
#pragma once

#include <array>
#include <cstdint>

#include "control/control_input.hpp"
#include "control/nn_weights.hpp"
#include "control/rbf_network.hpp"
#include "control/signals.hpp"
#include "fixed/mul.hpp"
#include "fixed/typed.hpp"

namespace hddservo::control {

struct AdaptiveNnConfig {
  Rate_per_s lambda{};
  Gain_V_s_per_um k{};
  fixed::WideGainOf<fixed::Product<Velocity_um_s, Velocity_um_s>, SigmaHat> sigma_gain;  // v r -> sigma^: T k_sigma
  fixed::WideGainOf<SigmaHat, SigmaHat> sigma_leak;                                      // T k_sigma sigma_sigma
  fixed::WideGainOf<fixed::Product<Accel_um_s2, Velocity_um_s>, MassHat> mass_gain;      // ddx_r r -> m^: T k_m
  fixed::WideGainOf<MassHat, MassHat> mass_leak;                                         // T k_m sigma_m
  fixed::Gain<Velocity_um_s, VoltsWide> phi_gain;                                        // |r| -> phi^: T k_phi
  fixed::WideGainOf<VoltsWide, VoltsWide> phi_leak;                                      // T k_phi sigma_phi
  VoltsWide phi_max{fixed::kInt64Max};  // projection bound of phi^ (departure from eq. 17, docs/control.md)
  fixed::ScaledGain weight_gain;        // |r| (Q14) gx gv (Q14 each) -> scaled weight V (nn_weights.hpp): T gamma 2^-14
  std::uint32_t weight_decay =
      0;  // round((1 - T gamma sigma_w) 2^32) in [1, 2^32), 0 = no leakage (below 2^-33 per sample)
  std::uint32_t weight_growth = 1u << 30;  // 1 / (1 - T gamma sigma_w) = weight_growth 2^(weight_growth_shift - 30),
  std::int32_t weight_growth_shift = 0;    //   weight_growth in [2^30, 2^31), the shift in [0, 31]
  bool pure_sign = false;                  // Phi == 0
  fixed::Gain<Velocity_um_s, Unit> inv_boundary;                            // r -> r / Phi
  fixed::Gain<Velocity_um_s, Unit> inv_coulomb_layer;                       // dx_d -> dx_d / Phi_c
  fixed::Gain<Velocity_um_s, VoltsWide> coulomb_gain;                       // r psi -> c^: T k_c
  fixed::Gain<Velocity_um_s, Unit> inv_theta_gate;                          // |dx_r| -> |dx_r| / Phi_theta
  fixed::Gain<Velocity_um_s, VoltsWide> theta_gain;                         // rho r -> theta^: T k_theta
  Velocity_um_s seek_velocity = Velocity_um_s::from_raw(fixed::kInt32Max);  // V_seek: lambda e's bound (seek mode)
  bool theta_per_direction = false;                                         // nn_theta_dirs
  VoltsWide estimate_max{};  // u_max in Q59: the bound of c^ and theta^ (and phi^ when nn_phi_max = 0)
  Volts u_max{};             // DAC range
  RbfConfig rbf;
};

struct AdaptiveNnEstimates {
  SigmaHat sigma_hat{};
  MassHat m_hat{};
  VoltsWide phi_hat{};
  VoltsWide c_hat{};      // Coulomb level, [0, u_max]
  VoltsWide theta_hat{};  // constant force (integral action in r), [-u_max, u_max]
  // theta^ per approach direction (nn_theta_dirs): the other direction's theta^, held until the
  // reference steps that way again; x_d of the last still sample and the last step's sign.
  VoltsWide theta_other{};
  std::int32_t last_x_d_raw = 0;
  std::int32_t direction = 0;
  // W^_i = w_scale 2^-32 w_scaled[i] 2^-28 V (control/nn_weights.hpp): the leakage scales
  // w_scale, shared by all weights; w_scale_inv = 1 / (w_scale 2^-32) in Q29, for the increments.
  std::array<std::int32_t, kMaxNodes> w_scaled{};
  std::uint32_t w_scale = 1u << 31;    // c in [1/2, 1), Q32
  std::int32_t w_scale_inv = 1 << 30;  // 1 / c in (1, 2], Q29: the integer nearest 2^61 / w_scale
  // W^_i in Q59 (telemetry, tests, the host tools; not used by the step): V 2^-28 times c in Q31.
  VoltsWide w_hat(std::size_t i) const {
    return fixed::narrow_in_range<VoltsWide>(ScaledWeight::from_raw(w_scaled[i]) *
                                             Q32<31>::from_raw(static_cast<std::int32_t>(w_scale >> 1)));
  }
};

// What one sample computed, for telemetry, replay and the twin comparison.
struct AdaptiveNnSignals {
  Position_um e{};
  Velocity_um_s r{};
  Accel_um_s2 ddx_r{};
  Volts u_unsaturated{};
  Volts u{};
  Volts friction_term{};  // (W^ . S + phi^) sw
  Unit psi{};             // sat(dx_d / Phi_c)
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
    using fixed::round_sat;
    using fixed::round_to;
    const Position_um e = in.x - in.x_d;
    const Velocity_um_s de = in.v - in.dx_d;
    // Seek mode: lambda e limited to +-V_seek, so far from the target r asks for the approach
    // velocity V_seek that the driver can brake within the linear zone; there dx_r is constant and
    // ddx_r = ddx_d.
    Velocity_um_s lambda_e = round_sat<Velocity_um_s>(c.lambda * e);
    Accel_um_s2 ddx_r = in.ddx_d;
    const bool far = lambda_e.raw > (c.seek_velocity.raw >> 1) || lambda_e.raw < -(c.seek_velocity.raw >> 1);
    if (lambda_e.raw > c.seek_velocity.raw) {
      lambda_e = c.seek_velocity;
    } else if (lambda_e.raw < -c.seek_velocity.raw) {
      lambda_e = -c.seek_velocity;
    } else {
      ddx_r = in.ddx_d - round_sat<Accel_um_s2>(c.lambda * de);
    }
    const Velocity_um_s r = de + lambda_e;
    evaluate_rbf_axes(c.rbf, in.x, in.v, gx_, gv_);

    // W^ . S and (if adapting) the weight update, in one pass over the nodes.
    const fixed::Magnitude<Velocity_um_s> abs_r = fixed::magnitude(r);
    const auto ws = fixed::WideOf<Volts>::from_raw(weights_pass(c, abs_r, adapt));
    // The bound W^ . S + phi^ in V, clamped to the Q27 range (+-16 V, far beyond any DAC).
    const Volts bound = fixed::narrow_sat<Volts>(ws + fixed::floor_to<Volts>(est_.phi_hat));

    Unit sw{};
    if (c.pure_sign) {
      sw = r.raw > 0 ? fixed::one<Unit>() : (r.raw < 0 ? -fixed::one<Unit>() : Unit{});
    } else {
      constexpr auto kOne = fixed::WideOf<Unit>::from_raw(fixed::one<Unit>().raw);
      sw = fixed::narrow_in_range<Unit>(fixed::clamp_symmetric(fixed::apply(c.inv_boundary, r), kOne));
    }
    const fixed::WideOf<Volts> friction = round_to<Volts>(bound * sw);  // |.| <= |bound|
    constexpr auto kOneWide = fixed::WideOf<Unit>::from_raw(fixed::one<Unit>().raw);
    const Unit psi =
        fixed::narrow_in_range<Unit>(fixed::clamp_symmetric(fixed::apply(c.inv_coulomb_layer, in.dx_d), kOneWide));

    // Each term is below 2^38 in Q27: the sum cannot overflow. sigma^ v and m^ ddx_r are the exact
    // 96-bit products, rounded once (floor(sigma^ v / 2^32) keeps everything the rounding needs).
    fixed::WideOf<Volts> u_sum = -round_to<Volts>(c.k * r);
    u_sum += round_to<Volts>(fixed::mul_hi(est_.sigma_hat, in.v));
    u_sum += round_to<Volts>(fixed::mul_hi(est_.m_hat, ddx_r));
    u_sum -= friction;
    // c^ psi and theta^: both within +-u_max (< 2^31 in Q27), so the sum still cannot overflow.
    u_sum += round_to<Volts>(fixed::mul_hi(est_.c_hat, psi));
    u_sum -= fixed::floor_to<Volts>(est_.theta_hat);
    const Volts u_unsat = fixed::narrow_sat<Volts>(u_sum);
    const Volts u = fixed::clamp(u_unsat, -c.u_max, c.u_max);

    sig_.e = e;
    sig_.r = r;
    sig_.ddx_r = ddx_r;
    sig_.u_unsaturated = u_unsat;
    sig_.u = u;
    sig_.friction_term = fixed::narrow_in_range<Volts>(friction);
    sig_.psi = psi;

    if (adapt) {
      using fixed::add_sat_fast;
      using fixed::apply;
      using fixed::sub_sat_fast;
      const auto v_r = in.v * r;
      const auto a_r = ddx_r * r;
      auto& est = est_;
      // sigma^ and m^ are held far from the target (|lambda e| > V_seek / 2): in seek mode ddx_r
      // = ddx_d, so the acceleration's share of their gradient is missing and the braking's alone,
      // read through the loop's delays, would push m^ up seek after seek.
      if (!far) {
        est.sigma_hat =
            sub_sat_fast(est.sigma_hat, add_sat_fast(apply(c.sigma_gain, v_r), apply(c.sigma_leak, est.sigma_hat)));
        est.m_hat = sub_sat_fast(est.m_hat, add_sat_fast(apply(c.mass_gain, a_r), apply(c.mass_leak, est.m_hat)));
      }
      const VoltsWide phi_next =
          add_sat_fast(est.phi_hat, sub_sat_fast(apply(c.phi_gain, abs_r), apply(c.phi_leak, est.phi_hat)));
      est.phi_hat = fixed::at_most(phi_next, c.phi_max);  // projection onto [0, phi_max] (the leakage keeps phi^ >= 0)
      learn_friction(c, in, lambda_e, r, psi, u_unsat);
    }
    return u;
  }

 private:
  // W^ . S in Q27 (of the weights before this sample's update), and with adapt (18) for every
  // weight, in the scaled representation of control/nn_weights.hpp:
  //   leakage     c' = c d 2^-32, d = (1 - T gamma sigma_w) 2^32; when c' < 1/2 it is doubled n
  //               times and every V halved n times after its update (c stays in [1/2, 1); n = 1
  //               every ~0.69 / a samples, more than 1 only for a > 1/2)
  //   1 / c'      g in Q29: predicted from the last one, g (1 / (1 - a)) 2^-n, then corrected to
  //               the nearest LSB of 2^61 / c (one exact product): no drift
  //   increment   T gamma |r| gx_i gv_j / c' = P gx_i gv_j 2^(n - shift) with P = |r| floor(m g),
  //               m 2^-shift = T gamma 2^-14; P cut to 17 bits (relative 2^-16), per row
  //               q_i = round(P17 gx_i / 2^14) (to 2^-14 of gx, the Q14 Gaussian's own step),
  //               added as round(q_i gv_j / 2^s), one s for the sample. s > 31: increments below
  //               1/2 LSB, none. s < 1 (over 2^30 LSB = 2 V per sample, absurd gains): saturated,
  //               q = 2^17 - 1, s = 1.
  // The Gaussians enter the pass in Q14 (round(g / 2^16) of the Q30 values), the dot product per
  // node as floor(V gv / 2^16): the pass's rounding is below 2^-26 V per node.
  // The scale, its inverse and the increments are integers of the scaled representation, not Q
  // formats of a quantity: they stay raw.
  // Returns the raw Q27 value: the function is out of line, and AAPCS returns an 8-byte struct
  // through memory, an int64 in two registers.
  std::int64_t weights_pass(const AdaptiveNnConfig& c, fixed::Magnitude<Velocity_um_s> abs_r, bool adapt) {
    auto& est = est_;
    auto& gv14 = gv14_;
    auto& rows = rows_;
    // The frame holds raw Q14 (the assembly's interface); the Gaussians are in [0, 1]: no overflow.
    for (std::int32_t j = 0; j < c.rbf.nv; ++j)
      gv14[static_cast<std::size_t>(j)] = fixed::round_narrow32<Gaussian14>(gv_[static_cast<std::size_t>(j)]).raw;
    for (std::int32_t i = 0; i < c.rbf.nx; ++i)
      rows[static_cast<std::size_t>(i)].gx =
          fixed::round_narrow32<Gaussian14>(gx_[static_cast<std::size_t>(i)]).raw;  // the dot-only path needs them too
    NnWeightFrame f;
    f.rows = rows.data();
    f.gv = gv14.data();
    f.nv = c.rbf.nv;
    f.nx = c.rbf.nx;
    const std::uint32_t scale = est.w_scale;  // c of the weights the dot product reads
    std::int64_t outer = 0;
    if (!adapt) {
      outer = nn_dot_reference(est.w_scaled.data(), f);
    } else {
      std::uint32_t next_scale = scale;
      std::int32_t inv = est.w_scale_inv;
      int halve = 0;
      if (c.weight_decay != 0) {
        // c d normalised back into [2^31, 2^32) (floor: a bias of 2^-31 per sample, i.e. a
        // sigma_w larger by that fraction); n = the halvings, >= 1 only when c d < 2^63.
        const std::uint64_t cd = fixed::umul(scale, c.weight_decay);  // >= 2^31
        const auto cd_hi = static_cast<std::uint32_t>(cd >> 32);
        halve = cd_hi == 0 ? 32 : 32 - fixed::bit_length(cd_hi);
        const auto cd_lo = static_cast<std::uint32_t>(cd);
        next_scale = halve == 0 ? cd_hi : (halve == 32 ? cd_lo : (cd_hi << halve) | (cd_lo >> (32 - halve)));
        // 1 / c in Q29, predicted: g e 2^-n with e = 1 / (1 - a) = growth_m 2^(growth_shift - 30);
        // c_new / c_old is in (1/2, 2), so the shift is in [30, 32] and the error at most
        // 2 x 1/2 + 1/2 + e's rounding < 2.5 LSB.
        const int t = 30 + halve - c.weight_growth_shift;
        const std::uint64_t gg = fixed::umul(static_cast<std::uint32_t>(inv), c.weight_growth);  // < 2^61
        const auto gg_hi = static_cast<std::uint32_t>(gg >> 32);
        std::uint32_t g0 = 0;  // round(gg / 2^t), 32-bit shifts only
        if (t < 32) {
          g0 = static_cast<std::uint32_t>(fixed::shr_small(static_cast<std::int64_t>(gg + (1u << (t - 1))), t));
        } else if (t == 32) {
          g0 = gg_hi + (static_cast<std::uint32_t>(gg) >> 31);
        } else {
          g0 = (gg_hi + (1u << (t - 33))) >> (t - 32);
        }
        // Corrected to the nearest LSB of 2^61 / c: delta = c g - 2^61 exactly (one product; the
        // target has no jitter from a truncated c), at most two steps of 1 LSB (= c) make it nearest.
        const std::int64_t scale64 = next_scale;
        std::int64_t delta = static_cast<std::int64_t>(fixed::umul(next_scale, g0) - (std::uint64_t{1} << 61));
        const std::int64_t half_scale = scale64 >> 1;
        if (delta > half_scale) {
          --g0;
          delta -= scale64;
          if (delta > half_scale) --g0;
        } else if (delta < -half_scale) {
          ++g0;
          delta += scale64;
          if (delta < -half_scale) ++g0;
        }
        inv = static_cast<std::int32_t>(g0);
        est.w_scale = next_scale;
        est.w_scale_inv = inv;
      }
      prepare_increments(c, abs_r.raw, static_cast<std::uint32_t>(inv), halve, f.nx, rows.data());
      f.halve = halve > 31 ? 31 : halve;  // V >> 32 would be V >> 31: 0 (or -1) either way
      outer = nn_weights(est.w_scaled.data(), f);
    }
    // sum V gx gv 2^-16 (volts once times c) times c = scale 2^-32 (c / 2 in Q31: non-negative),
    // the top 64 bits, rounded to Q27.
    const Q32<31> half_scale = Q32<31>::from_raw(static_cast<std::int32_t>(scale >> 1));
    return fixed::round_to<Volts>(fixed::mul_hi_nonnegative(WeightSum::from_raw(outer), half_scale)).raw;
  }

  // The two updates not in the paper (docs/control.md). Out of line: their temporaries stay off the
  // frame that step() keeps while the weight pass runs (the sample interrupt's stack).
  [[gnu::noinline]] void learn_friction(const AdaptiveNnConfig& c, const ControlInput& in, Velocity_um_s lambda_e,
                                        Velocity_um_s r, Unit psi, Volts u_unsat) {
    using fixed::add_sat_fast;
    using fixed::apply;
    using fixed::round_sat;
    using fixed::sub_sat_fast;
    constexpr auto kOneWide = fixed::WideOf<Unit>::from_raw(fixed::one<Unit>().raw);
    auto& est = est_;
    // Coulomb level: the gradient step -T k_c r psi, projected onto [0, u_max].
    const VoltsWide c_next = sub_sat_fast(est.c_hat, apply(c.coulomb_gain, round_sat<Velocity_um_s>(r * psi)));
    est.c_hat =
        VoltsWide::from_raw(c_next.raw < 0 ? 0 : (c_next.raw > c.estimate_max.raw ? c.estimate_max.raw : c_next.raw));
    // Integral action only while the reference holds still (dx_d = ddx_d = 0: a track, a level of
    // a step; a sine's turnaround has dx_d = 0 but not ddx_d): in motion the residual of r is the
    // friction's hysteresis, which c^ psi and W^ are for, and an integrator there would wander
    // with it. rho r with rho = 1 - min(1, max(|dx_r|, |v|) / Phi_theta) (dx_r = -lambda e):
    // near the target and with the head (nearly) still, not while it slides towards it.
    if (in.dx_d.raw != 0 || in.ddx_d.raw != 0) return;
    // One theta^ per direction of the last reference step: at rest after an approach the bristles
    // hold the head with a force whose sign is the approach's (docs/control.md), so each
    // direction's theta^ starts its level where the last level of that direction ended.
    if (c.theta_per_direction && in.x_d.raw != est.last_x_d_raw) {
      const std::int32_t dir = in.x_d.raw > est.last_x_d_raw ? 1 : -1;
      est.last_x_d_raw = in.x_d.raw;
      if (dir != est.direction) {
        est.direction = dir;
        const VoltsWide t = est.theta_hat;
        est.theta_hat = est.theta_other;
        est.theta_other = t;
      }
    }
    const fixed::Magnitude<Velocity_um_s> far = fixed::magnitude(lambda_e), moving = fixed::magnitude(in.v);
    const auto gate = fixed::apply(c.inv_theta_gate, far.raw > moving.raw ? far : moving);
    const Unit rho = Unit::from_raw(gate.raw >= kOneWide.raw ? 0 : static_cast<std::int32_t>(kOneWide.raw - gate.raw));
    const auto step_theta = apply(c.theta_gain, round_sat<Velocity_um_s>(r * rho));
    // Anti-windup: u = ... - theta^, so a growing theta^ lowers u; held while saturated that way.
    const bool held =
        (u_unsat.raw > c.u_max.raw && step_theta.raw < 0) || (u_unsat.raw < -c.u_max.raw && step_theta.raw > 0);
    if (!held) est.theta_hat = fixed::clamp_symmetric(add_sat_fast(est.theta_hat, step_theta), c.estimate_max);
  }

  // The per-row increment mantissas and shifts (see weights_pass).
  static void prepare_increments(const AdaptiveNnConfig& c, std::uint32_t abs_r, std::uint32_t inv_q29, int halve,
                                 std::int32_t nx, NnWeightRow* rows) {
    using fixed::bit_length;  // (P's bit length)
    // m g / 2^29 < 2^31 2^30 / 2^29 = 2^32; P = |r| that < 2^63.
    const auto m_g =
        static_cast<std::uint32_t>(fixed::umul(static_cast<std::uint32_t>(c.weight_gain.mantissa), inv_q29) >> 29);
    const std::uint64_t p = fixed::umul(abs_r, m_g);
    const auto p_hi = static_cast<std::uint32_t>(p >> 32);
    const int bits = p_hi != 0 ? 32 + bit_length(p_hi) : bit_length(static_cast<std::uint32_t>(p));
    const int k = bits > 17 ? bits - 17 : 0;
    auto p17 = static_cast<std::uint32_t>(
        k >= 32 ? p_hi >> (k - 32)
                : (k == 0 ? static_cast<std::uint32_t>(p)
                          : static_cast<std::uint32_t>(fixed::shr_small(static_cast<std::int64_t>(p), k))));
    // q_i = round(P17 gx_i / 2^14) <= P17 < 2^17: the increment is q_i gv_j 2^(k + n + 14 - shift).
    int shift = c.weight_gain.shift - halve - k - 14;
    std::uint32_t q_max = (1u << 17) - 1;
    if (shift > 31 || p17 == 0) {  // below 1/2 LSB: none
      shift = 1;
      p17 = 0;
      q_max = 0;
    } else if (shift < 1) {  // above 2^30 LSB per sample: saturated
      shift = 1;
      p17 = 0;
    }
    const std::uint32_t half = 1u << (shift - 1);
    for (std::int32_t i = 0; i < nx; ++i) {
      NnWeightRow& row = rows[i];
      const auto gx = static_cast<std::uint32_t>(row.gx);
      const std::uint32_t q = p17 != 0 ? (p17 * gx + (1u << 13)) >> 14 : (gx != 0 ? q_max : 0u);
      row.q = static_cast<std::int32_t>(q);
      row.half = half;
      row.s = shift;
    }
  }

  AdaptiveNnEstimates est_{};
  AdaptiveNnSignals sig_{};
  RbfAxisOutputs gx_{};
  RbfAxisOutputs gv_{};
  // The pass's per-sample inputs (members rather than locals: the step's stack stays small).
  std::array<std::int32_t, kMaxNodesPerAxis> gv14_{};
  std::array<NnWeightRow, kMaxNodesPerAxis> rows_{};
};

}  // namespace hddservo::control

#include "app/loop_config.hpp"

#include <array>
#include <cstdint>

namespace hddservo::app {
namespace {

using fixed::Decimal;
using fixed::ScaledGain;
using fixed::operator""_dec;
using params::ParamId;
using params::ParamSet;
using params::ParamStatus;

// A non-negative real number for commit-time arithmetic: value = mant * 2^exp2, with mant
// normalised to [2^31, 2^32) (or 0). Products keep 32 significant bits, about 1e-9 relative,
// far below the resolution of any parameter.
struct Real {
  std::uint64_t mant = 0;
  int exp2 = 0;
};

constexpr Real normalised(std::uint64_t mant, int exp2) {
  if (mant == 0) return Real{0, 0};
  while (mant >= (std::uint64_t{1} << 32)) {
    const bool round_up = (mant & 1u) != 0;
    mant = (mant >> 1) + (round_up ? 1u : 0u);
    ++exp2;
  }
  while (mant < (std::uint64_t{1} << 31)) {
    mant <<= 1;
    --exp2;
  }
  return Real{mant, exp2};
}

// raw * 2^-frac_bits; raw must be >= 0 (callers pass magnitudes).
Real real_of(std::int64_t raw, int frac_bits) {
  return normalised(static_cast<std::uint64_t>(raw < 0 ? -raw : raw), -frac_bits);
}
// A decimal constant, converted with `bits` fractional bits (as many as fit in 63).
consteval Real real_of(Decimal d, int bits) {
  const std::int64_t raw = fixed::decimal_to_raw(d, bits);
  std::uint64_t mant = static_cast<std::uint64_t>(raw);
  int exp2 = -bits;
  while (mant >= (std::uint64_t{1} << 32)) {
    mant = (mant >> 1) + (mant & 1u);
    ++exp2;
  }
  return Real{mant, exp2};
}

constexpr Real operator*(Real a, Real b) { return normalised(a.mant * b.mant, a.exp2 + b.exp2); }

Real reciprocal(Real a) {                                     // a > 0
  const std::uint64_t q = (std::uint64_t{1} << 63) / a.mant;  // in (2^31, 2^32]
  return normalised(q, -63 - a.exp2);
}

bool is_zero(Real a) { return a.mant == 0; }

// a < b, for a, b > 0 normalised.
bool less(Real a, Real b) {
  if (is_zero(a)) return !is_zero(b);
  if (is_zero(b)) return false;
  return a.exp2 != b.exp2 ? a.exp2 < b.exp2 : a.mant < b.mant;
}

// The coefficient value * 2^extra_exp2 as a ScaledGain.
[[nodiscard]] bool to_gain(Real value, int extra_exp2, ScaledGain& out) {
  if (is_zero(value)) {
    out = ScaledGain{0, 0};
    return true;
  }
  return fixed::make_scaled_gain(value.mant, -(value.exp2 + extra_exp2), out);
}

// round(value * 2^frac_bits) as an integer not above limit.
[[nodiscard]] bool to_integer(Real value, int frac_bits, std::int64_t limit, std::int64_t& out) {
  const int shift = -(value.exp2 + frac_bits);  // integer = mant >> shift
  if (shift <= -31) return false;               // >= 2^62
  std::int64_t v = 0;
  if (shift < 0) {
    v = static_cast<std::int64_t>(value.mant << (-shift));
  } else if (shift < 64) {
    v = static_cast<std::int64_t>((value.mant >> shift) + (shift > 0 ? ((value.mant >> (shift - 1)) & 1u) : 0u));
  }
  if (v > limit) return false;
  out = v;
  return true;
}

[[nodiscard]] bool to_wide_gain(Real value, int extra_exp2, fixed::WideGain& out) {
  ScaledGain g;
  if (!to_gain(value, extra_exp2, g)) return false;
  out = fixed::WideGain::from(g);
  return true;
}

constexpr Real kSamplePeriod_s = real_of(1e-4_dec, 62);
constexpr Real kSqrtLog2e = real_of(1.20112240878644980_dec, 62);

// One RBF axis: d' = (value - c_i) * scale in Q24, scale = mantissa 2^-shift (extra_exp2 moves
// the value's format to Q24), offset_i = 2^(shift-1) - c_i mantissa. The step's bounds need
// shift in [1, 60] and |offset_i| < 2^62 (both always hold within the parameter ranges).
template <int F, class D, std::size_t N>
[[nodiscard]] bool make_axis(Real scale, int extra_exp2, std::int32_t n, const std::array<fixed::Q32<F, D>, N>& centres,
                             control::RbfAxis& axis) {
  ScaledGain g;
  if (!to_gain(scale, extra_exp2, g) || g.shift < 1 || g.shift > 60) return false;
  axis.mantissa = g.mantissa;
  axis.shift = g.shift;
  axis.offset.fill(0);
  const std::int64_t half = std::int64_t{1} << (g.shift - 1);
  for (std::int32_t i = 0; i < n; ++i) {
    const std::int64_t offset = half - std::int64_t{centres[static_cast<std::size_t>(i)].raw} * g.mantissa;
    if (offset >= (std::int64_t{1} << 62) || offset <= -(std::int64_t{1} << 62)) return false;
    axis.offset[static_cast<std::size_t>(i)] = offset;
  }
  return true;
}
constexpr Real kPi = real_of(3.14159265358979323846_dec, 61);
constexpr Real kOne = Real{std::uint64_t{1} << 31, -31};
constexpr Real kDacCounts = Real{32768u << 16, -16};                           // 2^15
constexpr Real kAdcVoltsPerCount = real_of(10_dec, 59) * Real{1u << 31, -46};  // 10 V / 2^15
static_assert(kSamplePeriod_s.mant >= (std::uint64_t{1} << 31) && kSamplePeriod_s.mant < (std::uint64_t{1} << 32));

template <ParamId Id>
Real param_real(const ParamSet& set) {
  constexpr std::size_t i = params::kIndex<Id>;
  return real_of(set.raw[i], params::kParamTable[i].frac_bits);
}

// Collects the first failure so that each derivation step reads as one line.
struct Checker {
  std::size_t bad_index = 0;
  bool ok = true;
  template <ParamId Id>
  bool require(bool condition) {
    if (ok && !condition) {
      ok = false;
      bad_index = params::kIndex<Id>;
    }
    return condition;
  }
};

// Each part of the derivation is its own (not inlined) function: one frame of all their Real
// temporaries at once was most of derive_loop_config()'s ~0.8 KiB of stack.
#define HDDSERVO_PART [[gnu::noinline]]

HDDSERVO_PART control::Volts derive_io(const ParamSet& set, IoConfig& io, Checker& check) {
  const Real ldv_um_per_V = param_real<ParamId::ldv_sensitivity>(set);
  const Real dac_full_scale_V = param_real<ParamId::dac_full_scale>(set);
  check.require<ParamId::ldv_sensitivity>(to_gain(ldv_um_per_V * kAdcVoltsPerCount, 24, io.adc_to_position));
  check.require<ParamId::dac_full_scale>(to_gain(kDacCounts * reciprocal(dac_full_scale_V), -27, io.volts_to_dac));
  // The command saturates at the largest DAC code, +32767 counts: full scale * 32767/32768.
  std::int64_t u_max_raw = 0;
  check.require<ParamId::dac_full_scale>(
      to_integer(dac_full_scale_V * real_of(32767, 15), 27, fixed::kInt32Max, u_max_raw));
  return control::Volts::from_raw(static_cast<std::int32_t>(u_max_raw));
}

HDDSERVO_PART void derive_reference(const ParamSet& set, control::ReferenceConfig& ref, Checker& check) {
  ref.type = static_cast<control::ReferenceType>(set.get<ParamId::ref_type>());
  ref.amplitude = control::Position_um::from_raw(set.get<ParamId::ref_amplitude>());
  ref.offset = control::Position_um::from_raw(set.get<ParamId::ref_offset>());
  ref.square_high = ref.offset + ref.amplitude;
  ref.phase_step = control::phase_step_from_freq(set.get<ParamId::ref_freq>());
  const Real omega = kPi * param_real<ParamId::ref_freq>(set);  // pi f, rad/s
  const Real amplitude = param_real<ParamId::ref_amplitude>(set);
  std::int64_t vel_amp = 0;
  std::int64_t acc_amp = 0;
  check.require<ParamId::ref_freq>(to_integer(amplitude * omega, 14, fixed::kInt32Max, vel_amp));
  // The acceleration must stay inside the Q2 range of ddx_d (5.4e8 um/s^2).
  check.require<ParamId::ref_freq>(to_integer(amplitude * omega * omega, 0, fixed::kInt32Max >> 2, acc_amp));
  ref.velocity_amplitude = control::Velocity_um_s::from_raw(static_cast<std::int32_t>(vel_amp));
  ref.accel_amplitude = control::AccelAmplitude_um_s2::from_raw(static_cast<std::int32_t>(acc_amp));
}

// Velocity estimator: a = 1 - exp(-2 pi f_c T).
HDDSERVO_PART void derive_velocity(const ParamSet& set, control::VelocityConfig& velocity) {
  constexpr std::int64_t two_pi_T_q40 = fixed::decimal_to_raw(6.28318530717958647692e-4_dec, 40);
  const std::int64_t q_q24 = fixed::shift_right_round(set.get<ParamId::velocity_cutoff>() * two_pi_T_q40, 16 + 40 - 24);
  const control::Unit decay = fixed::exp_neg(fixed::Arg24::from_raw(static_cast<std::int32_t>(q_q24)));
  velocity.filter_gain = control::Unit::from_raw((1 << 30) - decay.raw);
  velocity.filter_pole = decay;
}

HDDSERVO_PART void derive_rbf(const ParamSet& set, control::RbfConfig& rbf, Checker& check) {
  rbf.nx = set.get<ParamId::rbf_nx>();
  rbf.nv = set.get<ParamId::rbf_nv>();
  const std::int64_t x_min = set.get<ParamId::rbf_x_min>();
  const std::int64_t x_max = set.get<ParamId::rbf_x_max>();
  const std::int64_t v_min = set.get<ParamId::rbf_v_min>();
  const std::int64_t v_max = set.get<ParamId::rbf_v_max>();
  check.require<ParamId::rbf_x_max>(rbf.nx == 1 || x_max > x_min);
  check.require<ParamId::rbf_v_max>(rbf.nv == 1 || v_max > v_min);
  rbf.centre_x.fill({});
  rbf.centre_v.fill({});
  for (std::int32_t i = 0; i < rbf.nx; ++i) {
    const std::int64_t span = rbf.nx == 1 ? 0 : ((x_max - x_min) * i * 2 / (rbf.nx - 1) + 1) / 2;
    rbf.centre_x[static_cast<std::size_t>(i)] = control::Position_um::from_raw_sat(x_min + span);
  }
  for (std::int32_t j = 0; j < rbf.nv; ++j) {
    const std::int64_t span = rbf.nv == 1 ? 0 : ((v_max - v_min) * j * 2 / (rbf.nv - 1) + 1) / 2;
    rbf.centre_v[static_cast<std::size_t>(j)] = control::Velocity_um_s::from_raw_sat(v_min + span);
  }
  // exp(-d^2) = 2^-(d sqrt(log2 e))^2: sqrt(log2 e) / b per axis, into Q24 (x: Q24 -> Q24, dx: Q14 -> Q24).
  check.require<ParamId::rbf_width_x>(
      make_axis(kSqrtLog2e * reciprocal(param_real<ParamId::rbf_width_x>(set)), 0, rbf.nx, rbf.centre_x, rbf.axis_x));
  check.require<ParamId::rbf_width_v>(
      make_axis(kSqrtLog2e * reciprocal(param_real<ParamId::rbf_width_v>(set)), 10, rbf.nv, rbf.centre_v, rbf.axis_v));
}

// The weight leakage a = T gamma sigma_w in [0, 1) as the decay of the weights' shared scale,
// d = round((1 - a) 2^32), and its inverse 1 / (1 - a) as a mantissa in [2^30, 2^31) and a shift
// (adaptive_nn.hpp). A leakage below 2^-33 per sample (a time constant of 8.6e9 samples, ten
// days) rounds d to 2^32: none. False when 1 - a < 2^-33 (d would be 0).
[[nodiscard]] bool derive_weight_leak(Real a, control::AdaptiveNnConfig& nn) {
  std::int64_t a62 = 0;
  if (!is_zero(a) && !to_integer(a, 62, (std::int64_t{1} << 62) - 1, a62)) return false;
  const std::uint64_t one_minus_a62 = (std::uint64_t{1} << 62) - static_cast<std::uint64_t>(a62);  // in (0, 2^62]
  const std::uint64_t d = (one_minus_a62 + (std::uint64_t{1} << 29)) >> 30;                        // in [0, 2^32]
  nn.weight_decay = 0;
  nn.weight_growth = 1u << 30;
  nn.weight_growth_shift = 0;
  if (d >= (std::uint64_t{1} << 32)) return true;
  if (d == 0) return false;
  nn.weight_decay = static_cast<std::uint32_t>(d);
  // 1 / (1 - a) = mant 2^exp2 with mant in [2^31, 2^32): growth = mant / 2, shift = exp2 + 31.
  const Real e = reciprocal(normalised(one_minus_a62, -62));
  const int shift = e.exp2 + 31;
  if (shift < 0 || shift > 31) return false;
  nn.weight_growth = static_cast<std::uint32_t>((e.mant + 1u) >> 1);
  nn.weight_growth_shift = shift;
  if (nn.weight_growth >= (1u << 31)) {  // the rounding carried: 2^31 2^(s-30) = 2^30 2^(s+1-30)
    nn.weight_growth = 1u << 30;
    nn.weight_growth_shift = shift + 1;
  }
  return nn.weight_growth_shift <= 31;
}

// Adaptive NN law. Each leakage factor T k sigma must be below 1 (a contraction). The mass and
// friction estimates' gains in a part of their own (one frame of all the law's Real temporaries
// put the M0+ parameter service over its 2 KiB stack).
HDDSERVO_PART void derive_nn_estimates(const ParamSet& set, control::AdaptiveNnConfig& nn, Checker& check) {
  const Real T = kSamplePeriod_s;
  const Real Tk_sigma = T * param_real<ParamId::nn_k_sigma>(set);
  const Real Tk_m = T * param_real<ParamId::nn_k_m>(set);
  const Real sigma_leak = Tk_sigma * param_real<ParamId::nn_sigma_sigma>(set);
  const Real mass_leak = Tk_m * param_real<ParamId::nn_sigma_m>(set);
  check.require<ParamId::nn_sigma_sigma>(less(sigma_leak, kOne));
  check.require<ParamId::nn_sigma_m>(less(mass_leak, kOne));
  check.require<ParamId::nn_k_sigma>(to_wide_gain(Tk_sigma, 70 - 28, nn.sigma_gain));
  check.require<ParamId::nn_sigma_sigma>(to_wide_gain(sigma_leak, 0, nn.sigma_leak));
  check.require<ParamId::nn_k_m>(to_wide_gain(Tk_m, 83 - 16, nn.mass_gain));
  check.require<ParamId::nn_sigma_m>(to_wide_gain(mass_leak, 0, nn.mass_leak));
}

HDDSERVO_PART void derive_nn(const ParamSet& set, control::AdaptiveNnConfig& nn, Checker& check) {
  const Real T = kSamplePeriod_s;
  nn.lambda = control::Rate_per_s::from_raw(set.get<ParamId::nn_lambda>());
  nn.k = control::Gain_V_s_per_um::from_raw(set.get<ParamId::nn_k>());
  const Real Tk_phi = T * param_real<ParamId::nn_k_phi>(set);
  const Real Tgamma = T * param_real<ParamId::nn_gamma>(set);
  const Real phi_leak = Tk_phi * param_real<ParamId::nn_sigma_phi>(set);
  const Real weight_leak = Tgamma * param_real<ParamId::nn_sigma_w>(set);
  check.require<ParamId::nn_sigma_phi>(less(phi_leak, kOne));
  check.require<ParamId::nn_sigma_w>(less(weight_leak, kOne));
  check.require<ParamId::nn_k_phi>(to_gain(Tk_phi, 59 - 14, nn.phi_gain));
  check.require<ParamId::nn_sigma_phi>(to_wide_gain(phi_leak, 0, nn.phi_leak));
  // |r| (Q14) gx gv (Q14 each) -> scaled weight (2^-28 V): T gamma 2^-14.
  check.require<ParamId::nn_gamma>(to_gain(Tgamma, -14, nn.weight_gain));
  // The weights' leakage is one scale shared by all of them (control/nn_weights.hpp).
  check.require<ParamId::nn_sigma_w>(derive_weight_leak(weight_leak, nn));
  nn.phi_max = set.get<ParamId::nn_phi_max>() == 0
                   ? nn.estimate_max
                   : control::VoltsWide::from_raw(std::int64_t{set.get<ParamId::nn_phi_max>()} << 32);

  nn.pure_sign = set.get<ParamId::nn_boundary_layer>() == 0;
  nn.inv_boundary = ScaledGain{};
  if (!nn.pure_sign)
    check.require<ParamId::nn_boundary_layer>(
        to_gain(reciprocal(param_real<ParamId::nn_boundary_layer>(set)), 30 - 14, nn.inv_boundary));
}

// The two terms not in the paper (docs/control.md): the Coulomb level and the integral action.
HDDSERVO_PART void derive_nn_learning(const ParamSet& set, control::AdaptiveNnConfig& nn, Checker& check) {
  const Real T = kSamplePeriod_s;
  check.require<ParamId::nn_k_c>(to_gain(T * param_real<ParamId::nn_k_c>(set), 59 - 14, nn.coulomb_gain));
  // c^ is held (gain 0) on a sine tone above nn_coulomb_fmax: its gradient step needs the loop's
  // response from force to r in phase with the force, which fails towards the crossover
  // (docs/control.md). ref_freq is twice the tone; both are Q16.
  const std::int64_t fmax_raw = set.get<ParamId::nn_coulomb_fmax>();
  if (set.get<ParamId::ref_type>() == 1 && fmax_raw > 0 && set.get<ParamId::ref_freq>() > 2 * fmax_raw)
    nn.coulomb_gain = ScaledGain{0, 0};
  check.require<ParamId::nn_coulomb_layer>(
      to_gain(reciprocal(param_real<ParamId::nn_coulomb_layer>(set)), 30 - 14, nn.inv_coulomb_layer));
  check.require<ParamId::nn_k_theta>(to_gain(T * param_real<ParamId::nn_k_theta>(set), 59 - 14, nn.theta_gain));
  check.require<ParamId::nn_theta_gate>(
      to_gain(reciprocal(param_real<ParamId::nn_theta_gate>(set)), 30 - 14, nn.inv_theta_gate));
  nn.theta_per_direction = set.get<ParamId::nn_theta_dirs>() != 0;
  // Seek mode: V_seek = alpha u_max / (m_nom lambda), the approach velocity from which the linear
  // zone's exponential braking (lambda^2 e at its edge) needs alpha of the driver's acceleration.
  // Off (no bound) for alpha = 0, lambda = 0, m_nom = 0 or a V_seek beyond the Q14 range.
  nn.seek_velocity = control::Velocity_um_s::from_raw(fixed::kInt32Max);
  const Real alpha = param_real<ParamId::nn_seek_accel>(set);
  const Real m_nom = param_real<ParamId::nominal_mass>(set);
  const Real lambda = param_real<ParamId::nn_lambda>(set);
  if (!is_zero(alpha) && !is_zero(m_nom) && !is_zero(lambda)) {
    std::int64_t v_raw = 0;
    if (to_integer(alpha * param_real<ParamId::dac_full_scale>(set) * reciprocal(m_nom * lambda), 14, fixed::kInt32Max,
                   v_raw))
      nn.seek_velocity = control::Velocity_um_s::from_raw(static_cast<std::int32_t>(v_raw));
  }
}

HDDSERVO_PART void derive_pid(const ParamSet& set, control::PidConfig& pid, Checker& check) {
  pid.kp = control::Gain_V_per_um::from_raw(set.get<ParamId::pid_kp>());
  pid.kd = control::Gain_V_s_per_um::from_raw(set.get<ParamId::pid_kd>());
  check.require<ParamId::pid_ki>(
      to_gain(kSamplePeriod_s * param_real<ParamId::pid_ki>(set), 59 - 24, pid.integral_gain));
  pid.integrator_limit = control::VoltsWide::from_raw(std::int64_t{set.get<ParamId::pid_integrator_limit>()} << 32);
}

// Benchmark baselines: the PID's gains and limits plus their own terms (pid_ff.hpp, pid_dob.hpp).
HDDSERVO_PART void derive_baselines(const ParamSet& set, const control::PidConfig& pid,
                                    const control::VelocityConfig& velocity, LoopConfig& out, Checker& check) {
  const Real m_nom = param_real<ParamId::nominal_mass>(set);
  control::PidFfConfig& ff = out.pid_ff;
  ff.pid = pid;
  // ddx_d (Q2) -> Q27 V.
  check.require<ParamId::nominal_mass>(to_gain(m_nom, 27 - 2, ff.mass_accel));
  ff.coulomb = control::Volts::from_raw(set.get<ParamId::ff_coulomb>());
  ff.reference_velocity = set.get<ParamId::ff_signal>() == 1;
  const Real inv_phi = reciprocal(param_real<ParamId::ff_boundary_layer>(set));
  ff.inv_layer_of_velocity = ScaledGain{};
  ff.inv_layer_of_pd = ScaledGain{};
  if (ff.reference_velocity) {
    check.require<ParamId::ff_boundary_layer>(
        to_gain(inv_phi, 30 - 14, ff.inv_layer_of_velocity));  // dx_d (Q14) -> Q30
  } else {
    // kp e + kd de (Q27 V) -> r / Phi (Q30): 1 / (kd Phi); needs kd > 0.
    const Real kd = param_real<ParamId::pid_kd>(set);
    if (check.require<ParamId::pid_kd>(!is_zero(kd)))
      check.require<ParamId::ff_boundary_layer>(to_gain(inv_phi * reciprocal(kd), 30 - 27, ff.inv_layer_of_pd));
  }
  control::PidDobConfig& dob = out.pid_dob;
  dob.pid = pid;
  // v_k - v_{k-1} (Q14) -> Q27 V: m_nom / T.
  check.require<ParamId::nominal_mass>(to_gain(m_nom * reciprocal(kSamplePeriod_s), 27 - 14, dob.mass_per_T));
  dob.lp_gain = velocity.filter_gain;
  dob.lp_pole = velocity.filter_pole;
  // q = 1 - exp(-2 pi f_Q T), as the velocity estimator's a.
  constexpr std::int64_t two_pi_T_q40 = fixed::decimal_to_raw(6.28318530717958647692e-4_dec, 40);
  const std::int64_t q_q24 = fixed::shift_right_round(set.get<ParamId::dob_cutoff>() * two_pi_T_q40, 16 + 40 - 24);
  dob.q_gain =
      control::Unit::from_raw((1 << 30) - fixed::exp_neg(fixed::Arg24::from_raw(static_cast<std::int32_t>(q_q24))).raw);
}

// Loop measurement: the amplitude at most half the DAC range (the command keeps the other half);
// injection needs a running controller (with none, d would drive the actuator open loop).
HDDSERVO_PART void derive_injection(const ParamSet& set, control::Volts u_max, LoopConfig& out, Checker& check) {
  out.inject_kind = static_cast<InjectionKind>(set.get<ParamId::inject_kind>());
  InjectionConfig& c = out.injection;
  c.amplitude = control::Volts::from_raw(set.get<ParamId::inject_amplitude>());
  c.phase_step = injection_phase_step(set.get<ParamId::inject_freq>());
  // duration (Q16 s) * 10^4 samples/s: at most 6e6 samples.
  c.samples = static_cast<std::uint32_t>(
      fixed::shift_right_round(std::int64_t{set.get<ParamId::inject_duration>()} * control::kSampleRate_Hz, 16));
  c.prbs_hold = static_cast<std::uint16_t>(set.get<ParamId::inject_prbs_hold>());
  c.chirp_step0 = injection_phase_step(set.get<ParamId::inject_chirp_f0>());
  c.chirp_period = static_cast<std::uint32_t>(set.get<ParamId::inject_chirp_period>());
  // Both steps are below 2^31 (f < 5 kHz): the difference fits 32 bits; rounded to nearest.
  {
    const std::int32_t span = static_cast<std::int32_t>(injection_phase_step(set.get<ParamId::inject_chirp_f1>())) -
                              static_cast<std::int32_t>(c.chirp_step0);
    const auto n = static_cast<std::int32_t>(c.chirp_period);
    c.chirp_rate = (span >= 0 ? span + n / 2 : span - n / 2) / n;
  }
  if (out.inject_kind == InjectionKind::off) return;
  check.require<ParamId::inject_kind>(out.mode != ControllerMode::off);
  check.require<ParamId::inject_amplitude>(c.amplitude.raw <= u_max.raw / 2);
}

}  // namespace

params::SetCheck derive_loop_config(const params::ParamSet& set, LoopConfig& out) {
  if (const params::SetCheck ranges = params::check_ranges(set); !ranges.ok()) return ranges;

  // Derived in place (stage() passes the inactive buffer: no LoopConfig on the stack). Every field
  // is written, whatever the buffer held before.
  Checker check;
  out.mode = static_cast<ControllerMode>(set.get<ParamId::controller>());
  const control::Volts u_max = derive_io(set, out.io, check);
  derive_reference(set, out.reference, check);
  derive_velocity(set, out.velocity);
  derive_rbf(set, out.nn.rbf, check);
  out.nn.u_max = u_max;
  out.nn.estimate_max = control::VoltsWide::from_raw(std::int64_t{u_max.raw} << 32);  // Q27 -> Q59
  derive_nn_estimates(set, out.nn, check);
  derive_nn(set, out.nn, check);
  derive_nn_learning(set, out.nn, check);
  derive_pid(set, out.pid, check);
  out.pid.u_max = u_max;
  derive_baselines(set, out.pid, out.velocity, out, check);
  out.nn_freeze = static_cast<std::uint8_t>(set.get<ParamId::nn_freeze>());
  out.u_max = u_max;
  derive_injection(set, u_max, out, check);

  if (!check.ok) return params::SetCheck{ParamStatus::inconsistent, check.bad_index};
  return params::SetCheck{};
}

}  // namespace hddservo::app

// The one parameter table: every tunable of the servo, with its id, name, unit, Q format and
// limits. The CAN protocol, servoctl, the parameter files of servo-replay and the DBC all read
// this table; nothing else defines a parameter.
//
// Values are int32 raw numbers in the parameter's Q format (value = raw * 2^-frac_bits). The
// limits and defaults are written as decimal literals and converted at compile time.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

#include "fixed/decimal.hpp"

namespace hddservo::params {

using fixed::operator""_dec;

// Stable ids: they are the CAN protocol's parameter numbers. Never renumber; append.
enum class ParamId : std::uint16_t {
  // Loop mode and reference
  controller = 1,  // 0 off (zero current), 1 PID, 2 adaptive NN, 3 PID + feedforward, 4 PID + DOB
  ref_type = 10,   // 0 constant (offset only), 1 sine, 2 square wave
  ref_amplitude = 11,
  ref_freq = 12,
  ref_offset = 13,
  // Adaptive NN law, eqs. (7)-(18)
  nn_lambda = 20,
  nn_k = 21,
  nn_k_sigma = 22,
  nn_k_m = 23,
  nn_k_phi = 24,
  nn_sigma_sigma = 25,
  nn_sigma_m = 26,
  nn_sigma_phi = 27,
  nn_gamma = 28,
  nn_sigma_w = 29,
  nn_boundary_layer = 30,
  nn_phi_max = 31,
  nn_freeze = 32,  // ablations (docs/benchmark.md): estimates held at zero
  nn_k_c = 33,     // friction learning (docs/control.md, issue 11)
  nn_coulomb_layer = 34,
  nn_k_theta = 35,
  nn_theta_gate = 36,
  nn_seek_accel = 37,  // seek mode (docs/control.md, issue 11)
  nn_coulomb_fmax = 38,
  nn_theta_dirs = 39,  // theta^ per approach direction (docs/control.md, issue 11 session 8)
  // RBF network: a grid of nx * nv Gaussian nodes over (x, dx)
  rbf_nx = 40,
  rbf_nv = 41,
  rbf_x_min = 42,
  rbf_x_max = 43,
  rbf_v_min = 44,
  rbf_v_max = 45,
  rbf_width_x = 46,
  rbf_width_v = 47,
  // Velocity estimator
  velocity_cutoff = 50,
  // PID baseline
  pid_kp = 60,
  pid_ki = 61,
  pid_kd = 62,
  pid_integrator_limit = 63,
  // Board scaling (changes only while the loop is stopped)
  ldv_sensitivity = 70,
  dac_full_scale = 71,
  // Benchmark baselines (docs/benchmark.md): PID + feedforward, PID + disturbance observer
  nominal_mass = 80,
  ff_coulomb = 81,
  ff_boundary_layer = 82,
  ff_signal = 83,
  dob_cutoff = 84,
  // Loop measurement (docs/frf.md): a test signal added to the command u
  inject_kind = 90,  // 0 off, 1 sine, 2 PRBS, 3 chirp
  inject_amplitude = 91,
  inject_freq = 92,
  inject_duration = 93,
  inject_prbs_hold = 94,
  inject_chirp_f0 = 95,
  inject_chirp_f1 = 96,
  inject_chirp_period = 97,
};

enum ParamFlags : std::uint8_t {
  kFlagNone = 0,
  kFlagStopToChange = 1,  // board scaling: refused while the controller runs
  kFlagEnum = 2,          // an integer choice, not a quantity
};

struct ParamInfo {
  ParamId id;
  std::string_view name;  // as typed in servoctl and parameter files
  std::string_view unit;  // the user unit of the real value
  std::int8_t frac_bits;  // value = raw * 2^-frac_bits
  std::int32_t min_raw;
  std::int32_t max_raw;
  std::int32_t default_raw;
  std::uint8_t flags;
  std::string_view help;
};

namespace detail {
consteval ParamInfo quantity(ParamId id, std::string_view name, std::string_view unit, int frac_bits,
                             fixed::Decimal min, fixed::Decimal max, fixed::Decimal def, std::string_view help,
                             std::uint8_t flags = kFlagNone) {
  return ParamInfo{id,
                   name,
                   unit,
                   static_cast<std::int8_t>(frac_bits),
                   fixed::q32_raw(min, frac_bits),
                   fixed::q32_raw(max, frac_bits),
                   fixed::q32_raw(def, frac_bits),
                   flags,
                   help};
}
consteval ParamInfo choice(ParamId id, std::string_view name, std::int32_t min, std::int32_t max, std::int32_t def,
                           std::string_view help) {
  return ParamInfo{id, name, "", 0, min, max, def, kFlagEnum, help};
}
}  // namespace detail

// Gains are in the project's units (x in um, u in V, t in s); docs/scaling.md and
// docs/control.md explain each default. The paper's printed gains are discussed there too.
inline constexpr auto kParamTable = std::to_array<ParamInfo>({
    detail::choice(ParamId::controller, "controller", 0, 4, 2,
                   "0 off (zero current), 1 PID, 2 adaptive NN, 3 PID + feedforward (pid_ff), 4 PID + disturbance "
                   "observer (pid_dob)"),
    detail::choice(ParamId::ref_type, "ref_type", 0, 2, 1, "0 constant x_d = offset, 1 sine, 2 square wave"),
    detail::quantity(ParamId::ref_amplitude, "ref_amplitude", "um", 24, 0_dec, 50_dec, 2_dec,
                     "A: sine x_d = offset + A sin(pi f t); square wave between offset and offset + A"),
    detail::quantity(ParamId::ref_freq, "ref_freq", "Hz", 16, 0_dec, 9999_dec, 200_dec,
                     "f as written in the paper: sin(pi f t) is a tone at f/2; the square wave switches every 1/f s"),
    detail::quantity(ParamId::ref_offset, "ref_offset", "um", 24, -50_dec, 50_dec, 0_dec, "reference offset"),

    detail::quantity(ParamId::nn_lambda, "nn_lambda", "1/s", 16, 0_dec, 20000_dec, 1200_dec,
                     "lambda of r = de + lambda e, eq. (7)"),
    detail::quantity(ParamId::nn_k, "nn_k", "V*s/um", 38, 0_dec, 7.8e-3_dec, 4.4e-5_dec,
                     "k of -k r, eq. (13): sets the crossover of the linear part"),
    detail::quantity(ParamId::nn_k_sigma, "nn_k_sigma", "V*s^3/um^3", 50, 0_dec, 1.9e-6_dec, 2.8e-10_dec,
                     "k_sigma of eq. (15)"),
    detail::quantity(ParamId::nn_k_m, "nn_k_m", "V*s^4/um^3", 70, 0_dec, 1.8e-12_dec, 7e-16_dec, "k_m of eq. (16)"),
    detail::quantity(ParamId::nn_k_phi, "nn_k_phi", "V/um", 40, 0_dec, 1.9e-3_dec, 0_dec, "k_phi of eq. (17)"),
    detail::quantity(ParamId::nn_sigma_sigma, "nn_sigma_sigma", "um^2/s^3", 0, 0_dec, 2e9_dec, 3.6e8_dec,
                     "sigma_sigma of eq. (15), leakage"),
    detail::quantity(ParamId::nn_sigma_m, "nn_sigma_m", "um^2/s^4", -20, 0_dec, 2.2e15_dec, 1.4e14_dec,
                     "sigma_m of eq. (16), leakage"),
    detail::quantity(ParamId::nn_sigma_phi, "nn_sigma_phi", "um/(V*s)", 0, 0_dec, 2e9_dec, 1e3_dec,
                     "sigma_phi of eq. (17), leakage"),
    detail::quantity(ParamId::nn_gamma, "nn_gamma", "V*s/um", 24, 0_dec, 127_dec, 1e-3_dec,
                     "Gamma = gamma I of eq. (18)"),
    detail::quantity(ParamId::nn_sigma_w, "nn_sigma_w", "um/(V*s)", 8, 0_dec, 8e6_dec, 5e4_dec,
                     "sigma_w of eq. (18), leakage"),
    detail::quantity(ParamId::nn_boundary_layer, "nn_boundary_layer", "um/s", 14, 0_dec, 1e5_dec, 40_dec,
                     "Phi: sgn(r) is replaced by sat(r / Phi); 0 gives the pure sgn(r) of eq. (13)"),
    detail::quantity(ParamId::nn_phi_max, "nn_phi_max", "V", 27, 0_dec, 15_dec, 0_dec,
                     "phi^ is projected onto [0, phi_max] (not in the paper; 0: the DAC range)"),
    detail::choice(ParamId::nn_freeze, "nn_freeze", 0, 63, 0,
                   "ablation: estimates held at zero, a bit mask: 1 m^, 2 sigma^, 4 phi^, 8 W^, 16 c^, 32 theta^ (63 "
                   "all; 0 none)"),
    detail::quantity(ParamId::nn_k_c, "nn_k_c", "V/um", 40, 0_dec, 1.9e-3_dec, 3e-4_dec,
                     "k_c: the Coulomb level c^ learns by -k_c r psi (not in the paper; 0: off)"),
    detail::quantity(ParamId::nn_coulomb_layer, "nn_coulomb_layer", "um/s", 14, 1_dec, 1e5_dec, 50_dec,
                     "Phi_c: psi = sat(dx_d / Phi_c), the direction of the reference velocity"),
    detail::quantity(ParamId::nn_k_theta, "nn_k_theta", "V/um", 24, 0_dec, 100_dec, 0.08_dec,
                     "k_theta: integral action in r, theta^ learns by k_theta rho r (not in the paper; 0: off)"),
    detail::quantity(ParamId::nn_theta_gate, "nn_theta_gate", "um/s", 14, 1_dec, 1e5_dec, 700_dec,
                     "Phi_theta: rho = 1 - min(1, |dx_r| / Phi_theta) gates the integral action (only while dx_d = 0)"),
    detail::quantity(ParamId::nn_seek_accel, "nn_seek_accel", "1", 16, 0_dec, 1_dec, 0.5_dec,
                     "seek mode: lambda e is limited to alpha u_max / (nominal_mass lambda), alpha = this share of the "
                     "driver's acceleration (0: off)"),
    detail::quantity(ParamId::nn_coulomb_fmax, "nn_coulomb_fmax", "Hz", 16, 0_dec, 5000_dec, 150_dec,
                     "c^ is held while the reference is a sine tone above this (the tone, ref_freq / 2; 0: no limit)"),
    detail::choice(ParamId::nn_theta_dirs, "nn_theta_dirs", 0, 1, 1,
                   "1: one theta^ per direction of the last reference step (the bristles' hold after an approach "
                   "from either side); 0: one theta^"),

    detail::choice(ParamId::rbf_nx, "rbf_nx", 1, 7, 3, "RBF grid nodes along x (1..7)"),
    detail::choice(ParamId::rbf_nv, "rbf_nv", 1, 7, 5, "RBF grid nodes along dx (1..7)"),
    detail::quantity(ParamId::rbf_x_min, "rbf_x_min", "um", 24, -100_dec, 100_dec, -5_dec, "first x centre"),
    detail::quantity(ParamId::rbf_x_max, "rbf_x_max", "um", 24, -100_dec, 100_dec, 5_dec, "last x centre"),
    detail::quantity(ParamId::rbf_v_min, "rbf_v_min", "um/s", 14, -1e5_dec, 1e5_dec, -4000_dec, "first dx centre"),
    detail::quantity(ParamId::rbf_v_max, "rbf_v_max", "um/s", 14, -1e5_dec, 1e5_dec, 4000_dec, "last dx centre"),
    detail::quantity(ParamId::rbf_width_x, "rbf_width_x", "um", 24, 0.01_dec, 100_dec, 2.5_dec,
                     "b_x of s = exp(-((x - c_x)/b_x)^2 - ((dx - c_v)/b_v)^2)"),
    detail::quantity(ParamId::rbf_width_v, "rbf_width_v", "um/s", 14, 1_dec, 1e5_dec, 2000_dec,
                     "b_v (see rbf_width_x)"),

    detail::quantity(ParamId::velocity_cutoff, "velocity_cutoff", "Hz", 16, 10_dec, 4000_dec, 2000_dec,
                     "corner of the first-order low-pass on the position difference"),

    detail::quantity(ParamId::pid_kp, "pid_kp", "V/um", 28, 0_dec, 7.9_dec, 0.02618_dec, "proportional gain"),
    detail::quantity(ParamId::pid_ki, "pid_ki", "V/(um*s)", 17, 0_dec, 16000_dec, 3.115_dec, "integral gain"),
    detail::quantity(ParamId::pid_kd, "pid_kd", "V*s/um", 38, 0_dec, 7.8e-3_dec, 4.4e-5_dec,
                     "derivative gain, on de from the velocity estimator (its low-pass is the derivative filter)"),
    detail::quantity(ParamId::pid_integrator_limit, "pid_integrator_limit", "V", 27, 0_dec, 15_dec, 1_dec,
                     "anti-windup clamp of the integral term"),

    detail::quantity(ParamId::ldv_sensitivity, "ldv_sensitivity", "um/V", 16, 1_dec, 12_dec, 8_dec,
                     "LDV output scaling into the +-10 V 16-bit ADC", kFlagStopToChange),
    detail::quantity(ParamId::dac_full_scale, "dac_full_scale", "V", 24, 0.5_dec, 10_dec, 5_dec,
                     "VCM driver input at DAC full scale (16-bit signed)", kFlagStopToChange),

    detail::quantity(ParamId::nominal_mass, "nominal_mass", "V*s^2/um", 55, 0_dec, 5.9e-8_dec, 2.44093e-8_dec,
                     "m_nom of pid_ff's m_nom ddx_d and of pid_dob's nominal plant (the hdd preset: 1/4.0968e7)"),
    detail::quantity(ParamId::ff_coulomb, "ff_coulomb", "V", 27, 0_dec, 1_dec, 6e-3_dec,
                     "pid_ff: fixed Coulomb feedforward fc_ff sw (a preset prior: between the hdd preset's fc and fs)"),
    detail::quantity(ParamId::ff_boundary_layer, "ff_boundary_layer", "um/s", 14, 1_dec, 1e5_dec, 40_dec,
                     "pid_ff: Phi of sw = sat(. / Phi) (the NN's nn_boundary_layer)"),
    detail::choice(ParamId::ff_signal, "ff_signal", 0, 1, 0,
                   "pid_ff: sw = -sat(r/Phi), r = de + (kp/kd) e (0), or sat(dx_d/Phi) of the reference velocity (1)"),
    detail::quantity(ParamId::dob_cutoff, "dob_cutoff", "Hz", 16, 10_dec, 2000_dec, 150_dec,
                     "pid_dob: corner of the first-order Q filter of the disturbance observer"),
    // Loop measurement
    detail::choice(ParamId::inject_kind, "inject_kind", 0, 3, 0,
                   "test signal d added to the command, u = c + d (docs/frf.md): 0 off, 1 sine, 2 PRBS, 3 chirp; "
                   "each COMMIT with it on starts a run"),
    detail::quantity(ParamId::inject_amplitude, "inject_amplitude", "V", 27, 0_dec, 2.5_dec, 0.05_dec,
                     "amplitude of d: the sine's peak, the PRBS level (at most half the DAC range)"),
    detail::quantity(ParamId::inject_freq, "inject_freq", "Hz", 16, 1_dec, 4999_dec, 100_dec, "frequency of the sine"),
    detail::quantity(ParamId::inject_duration, "inject_duration", "s", 16, 0_dec, 600_dec, 0_dec,
                     "length of a run (0: until a commit without injection)"),
    detail::choice(ParamId::inject_prbs_hold, "inject_prbs_hold", 1, 1000, 1, "samples per PRBS bit"),
    detail::quantity(ParamId::inject_chirp_f0, "inject_chirp_f0", "Hz", 16, 1_dec, 4999_dec, 20_dec,
                     "the chirp's frequency at the start of each period"),
    detail::quantity(ParamId::inject_chirp_f1, "inject_chirp_f1", "Hz", 16, 1_dec, 4999_dec, 3000_dec,
                     "the chirp's frequency at the end of each period (linear in time from f0)"),
    detail::choice(ParamId::inject_chirp_period, "inject_chirp_period", 64, 65535, 4096,
                   "samples per chirp period: the chirp restarts at f0, phase 0, every period (a periodic excitation)"),
});

inline constexpr std::size_t kParamCount = kParamTable.size();

// Position of an id in the table, or nullopt. Not for the 10 kHz step (a linear search).
[[nodiscard]] constexpr std::optional<std::size_t> index_of(ParamId id) {
  for (std::size_t i = 0; i < kParamCount; ++i)
    if (kParamTable[i].id == id) return i;
  return std::nullopt;
}
[[nodiscard]] constexpr std::optional<std::size_t> index_of(std::string_view name) {
  for (std::size_t i = 0; i < kParamCount; ++i)
    if (kParamTable[i].name == name) return i;
  return std::nullopt;
}
[[nodiscard]] constexpr std::optional<std::size_t> index_of_raw_id(std::uint16_t raw_id) {
  return index_of(static_cast<ParamId>(raw_id));
}

// Compile-time index for code that reads a known parameter.
template <ParamId Id>
constexpr std::size_t kIndex = [] {
  constexpr auto i = index_of(Id);
  static_assert(i.has_value(), "parameter id not in the table");
  return *i;
}();

// A complete parameter set, in table order.
struct ParamSet {
  std::array<std::int32_t, kParamCount> raw{};

  template <ParamId Id>
  constexpr std::int32_t get() const {
    return raw[kIndex<Id>];
  }
  template <ParamId Id>
  constexpr void set(std::int32_t value) {
    raw[kIndex<Id>] = value;
  }
  constexpr bool operator==(const ParamSet&) const = default;
};

constexpr ParamSet default_params() {
  ParamSet set{};
  for (std::size_t i = 0; i < kParamCount; ++i) set.raw[i] = kParamTable[i].default_raw;
  return set;
}

// Reason codes for a refused parameter access; shared with the CAN protocol's acknowledgements.
enum class [[nodiscard]] ParamStatus : std::uint8_t{
    ok = 0,           unknown_id = 1, out_of_range = 2, read_only = 3, wrong_state = 4, locked = 5, malformed = 6,
    inconsistent = 7,  // each value in range, but the set as a whole is not usable (see the detail)
};

constexpr std::string_view to_string(ParamStatus s) {
  switch (s) {
    case ParamStatus::ok:
      return "ok";
    case ParamStatus::unknown_id:
      return "unknown parameter id";
    case ParamStatus::out_of_range:
      return "value outside [min, max]";
    case ParamStatus::read_only:
      return "read-only parameter";
    case ParamStatus::wrong_state:
      return "not allowed in the current state";
    case ParamStatus::locked:
      return "drive is locked";
    case ParamStatus::malformed:
      return "malformed request";
    case ParamStatus::inconsistent:
      return "parameter set is inconsistent";
  }
  return "unknown status";
}

constexpr ParamStatus check_range(std::size_t index, std::int32_t raw) {
  if (index >= kParamCount) return ParamStatus::unknown_id;
  const ParamInfo& info = kParamTable[index];
  return (raw < info.min_raw || raw > info.max_raw) ? ParamStatus::out_of_range : ParamStatus::ok;
}

// The verdict on a whole parameter set: ok, or why not and the first parameter at fault.
struct [[nodiscard]] SetCheck {
  ParamStatus status = ParamStatus::ok;
  std::size_t bad_index = 0;  // table index; meaningful when status is not ok
  constexpr bool ok() const { return status == ParamStatus::ok; }
};

// Every value in range (out_of_range and the first offending index otherwise).
constexpr SetCheck check_ranges(const ParamSet& set) {
  for (std::size_t i = 0; i < kParamCount; ++i) {
    if (check_range(i, set.raw[i]) != ParamStatus::ok) return SetCheck{ParamStatus::out_of_range, i};
  }
  return SetCheck{};
}

}  // namespace hddservo::params

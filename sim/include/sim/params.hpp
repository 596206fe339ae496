// Plant parameters and the TOML plant file that carries them.
//
// Units (fixed project-wide): position um, velocity um/s, time s, control input and every force
// (friction h, disturbance d) in V, i.e. in the force units of the VCM driver input u, so that
//   m * ddx + h + d = u,   with 1/m in um/(V s^2)  (G_P = 4.0968e7 / s^2 of eq. 36 gives 1/m).
// The "classic" preset of Remark 2 uses the paper's own dimensionless numbers in the same slots.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace hddservo::sim {

struct RigidBodyParams {
  double inverse_mass_um_per_V_s2 = 0.0;  // 1/m; G_P = (1/m) / s^2
  double initial_position_um = 0.0;
  double initial_velocity_um_s = 0.0;
};

// LuGre friction of the pivot bearing, eqs. (2)-(6):
//   h = sigma0 z + sigma1 dz + sigma2 dx,  dz = dx - alpha(x, dx) |dx| z,
//   alpha = sigma0 / g(dx),  g(dx) = fc + (fs - fc) exp(-(dx/dxs)^2)          (eq. 4)
struct FrictionParams {
  bool enabled = false;
  double sigma0_V_per_um = 0.0;    // bristle stiffness
  double sigma1_V_s_per_um = 0.0;  // bristle damping
  double sigma2_V_s_per_um = 0.0;  // viscous friction
  double fc_V = 0.0;               // Coulomb friction
  double fs_V = 0.0;               // static (stiction) friction, fs >= fc
  double dxs_um_s = 0.0;           // Stribeck velocity
  double initial_z_um = 0.0;       // bristle deflection at t = 0
  // A friction change mid-run (a drive warming up, a bearing wearing): from the first sample at
  // t >= change_at_s on, fc and fs are multiplied by change_factor (z keeps its value, clamped to
  // the new fs/sigma0). change_at_s < 0: no change. TOML: friction.change_at_s, friction.change_factor
  // (both optional).
  double change_at_s = -1.0;
  double change_factor = 1.0;
  // Optional general alpha(x, dx) of eq. (6) (Remark 1). Empty: eq. (4) from the numbers above.
  // Must return a finite positive value (Assumption 3); the plant throws otherwise.
  std::function<double(double x_um, double v_um_s)> alpha_override;
};

// One resonance G_R(s) = (num[0] s^2 + num[1] s + num[2]) / (den[0] s^2 + den[1] s + den[2]).
struct ModeParams {
  std::string name;
  std::array<double, 3> numerator{};
  std::array<double, 3> denominator{};
};

// The modes act on the output: head position y = G_R1 ... G_Rn applied to the rigid position x.
struct ModesParams {
  bool enabled = false;
  std::vector<ModeParams> modes;
};
inline constexpr std::size_t kMaxModes = 6;

// Force disturbance d(t) of eq. (1): band-limited white noise (2nd-order Butterworth low-pass of
// Gaussian white noise generated at the loop rate), linear between samples.
struct ForceDisturbanceParams {
  bool enabled = false;
  double rms_V = 0.0;
  double bandwidth_Hz = 0.0;
  std::uint64_t seed = 1;
};

// Repeatable runout: sum_i A_i sin(2 pi h_i (rpm/60) t + phase_i), added to the measured position.
struct RunoutParams {
  bool enabled = false;
  double spindle_rpm = 7200.0;
  std::vector<int> harmonics;  // multiples of the rotation frequency (1, 2, 3 -> 120/240/360 Hz)
  std::vector<double> amplitudes_um;
  std::vector<double> phases_deg;
};

// LDV (um per volt) into a signed ADC over +-adc_full_scale_V.
struct SensorParams {
  double ldv_um_per_V = 8.0;
  double adc_full_scale_V = 10.0;
  int adc_bits = 16;
  bool quantize = true;  // off: measured_position_um() is the analog value (counts still saturate)
  bool noise_enabled = false;
  double noise_rms_um = 0.0;  // LDV noise before quantization
  std::uint64_t noise_seed = 2;
};

// Signed DAC over +-full_scale_V driving the VCM driver (which saturates at the DAC range).
struct DacParams {
  int bits = 16;
  double full_scale_V = 5.0;
  bool quantize = true;  // off: Dac::apply_V only saturates
};

struct NumericsParams {
  // Longest internal step. The linear parts are exact for any step (matrix exponential); the
  // substep exists for the friction coupling. Friction off -> one step per sample period.
  double max_substep_s = 25e-6;
};

struct PlantParams {
  std::string name;
  std::string source;  // file it came from (for messages), empty when built in code
  RigidBodyParams rigid;
  FrictionParams friction;
  ModesParams modes;
  ForceDisturbanceParams force_disturbance;
  RunoutParams runout;
  SensorParams sensor;
  DacParams dac;
  NumericsParams numerics;

  double mass_V_s2_per_um() const { return 1.0 / rigid.inverse_mass_um_per_V_s2; }
};

// Reads and validates a plant file. Throws std::runtime_error naming the file and the parameter
// for a missing, unknown, mistyped, non-finite or non-physical entry.
PlantParams load_plant_file(const std::filesystem::path& file);

// Same checks for parameters built or edited in code; `where` names them in messages.
// Throws std::runtime_error.
void validate(const PlantParams& params, const std::string& where = "plant parameters");

// The shipped presets (sim/presets/NAME.toml) are compiled into the library, so a tool finds them
// wherever its binary is copied. Throws std::runtime_error for an unknown name (listing them).
PlantParams load_preset(const std::string& name);
std::vector<std::string> preset_names();  // classic, hdd

// What every --plant takes: a preset name ("hdd"), or a plant file (a path containing '/', or a
// name ending in .toml). Throws std::runtime_error naming what is wrong.
PlantParams load_plant(const std::string& preset_or_file);
bool names_a_file(const std::string& plant);

}  // namespace hddservo::sim

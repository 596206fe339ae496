#include "loop/bench.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "hostlib/param_file.hpp"
#include "hostlib/param_units.hpp"
#include "loop/trajectory.hpp"
#include "sim/disturbance.hpp"
#include "sim/population.hpp"

namespace hddservo::loop {
namespace {

std::vector<BenchScenario> make_scenarios() {
  std::vector<BenchScenario> s;
  // The paper's four, on the preset as shipped (runout on), bands as in scripts/report.
  s.push_back({"sine100", BenchKind::sine, true, 2.0, 100, 0, 0, "x_d = 2 sin(100 pi t) um (50 Hz), preset"});
  s.push_back({"sine200", BenchKind::sine, true, 2.0, 200, 0, 0, "x_d = 2 sin(200 pi t) um (100 Hz), preset"});
  s.push_back(
      {"step0.5", BenchKind::step, true, 0.5, 100, 0, 0.050, "0.5 um square wave, 10 ms levels, preset, +-50 nm"});
  s.push_back({"step5", BenchKind::step, true, 5.0, 100, 0, 0.250, "5 um square wave, 10 ms levels, preset, +-250 nm"});
  // Sine grid, LDV view: amplitude 0.1 / 1 / 10 um x tone 10 / 30 / 100 / 300 Hz.
  for (double a : {0.1, 1.0, 10.0})
    for (double f : {10.0, 30.0, 100.0, 300.0})
      s.push_back({fmt::format("grid_a{}_f{}", a, f), BenchKind::sine, false, a, 2 * f, 0, 0,
                   fmt::format("x_d = {} sin(2 pi {} t) um, LDV view", a, f)});
  // Track following: hold x_d = 0 under runout, force noise and LDV noise.
  s.push_back(
      {"track", BenchKind::hold, true, 0, 0, 0, 0, "hold a track: RRO 50/20/10 nm + NRRO (force noise) + LDV noise"});
  // Long levels (50 ms), LDV view: 2 % settling (floor 15 nm, the disturbance floor), static offset.
  s.push_back(
      {"settle0.5", BenchKind::step, false, 0.5, 20, 0, 0.015, "0.5 um steps, 50 ms levels, LDV view, +-15 nm (3 %)"});
  s.push_back(
      {"settle5", BenchKind::step, false, 5.0, 20, 0, 0.100, "5 um steps, 50 ms levels, LDV view, +-100 nm (2 %)"});
  // Seeks, LDV view, driver range +-0.5 V (the lowest dac_full_scale; so that tens of um saturate
  // it), 50 ms levels, settled within +-10 % of the track pitch.
  for (double a : {5.0, 10.0, 25.0, 50.0})
    s.push_back({fmt::format("seek{}", a), BenchKind::seek, false, a, 20, 0.5, 0.1 * kTrackPitch_um,
                 fmt::format("{} um seeks, 50 ms levels, driver +-0.5 V, LDV view, +-17 nm", a)});
  return s;
}

}  // namespace

const std::vector<BenchScenario>& bench_scenarios() {
  static const std::vector<BenchScenario> scenarios = make_scenarios();
  return scenarios;
}

const BenchScenario& find_bench_scenario(const std::string& name) {
  std::string names;
  for (const auto& s : bench_scenarios()) {
    if (s.name == name) return s;
    names += (names.empty() ? "" : ", ") + s.name;
  }
  throw std::invalid_argument(fmt::format("unknown scenario '{}' (one of: {})", name, names));
}

sim::PlantParams bench_plant(const sim::PlantParams& nominal, const BenchCase& c) {
  const BenchScenario& s = find_bench_scenario(c.scenario);
  sim::PlantParams p = nominal;
  if (c.drive < 0 || c.drive > c.population_size)
    throw std::invalid_argument(fmt::format("drive {} is not 0 (nominal) or 1..{}", c.drive, c.population_size));
  if (c.drive > 0)
    p = sim::make_drive(
        nominal, sim::drive_population(c.population_seed, c.population_size)[static_cast<std::size_t>(c.drive - 1)]);
  sim::set_disturbance_seed(p, c.seed);
  if (!s.runout) p.runout.enabled = false;
  if (s.dac_full_scale_V > 0) p.dac.full_scale_V = s.dac_full_scale_V;
  return p;
}

params::ParamSet bench_params(const BenchCase& c, const params::ParamSet& base) {
  const BenchScenario& s = find_bench_scenario(c.scenario);
  using params::ParamId;
  std::string text = fmt::format("controller = \"{}\"\n", c.controller);
  const int ref_type = s.kind == BenchKind::sine ? 1 : (s.kind == BenchKind::hold ? 0 : 2);
  text += fmt::format("ref_type = {}\nref_amplitude = {}\nref_freq = {}\n", ref_type, s.amplitude_um, s.ref_freq_Hz);
  // Square waves run between offset and offset + A: centred on the track at 0.
  text += fmt::format("ref_offset = {}\n", ref_type == 2 ? -s.amplitude_um / 2 : 0.0);
  if (s.dac_full_scale_V > 0) text += fmt::format("dac_full_scale = {}\n", s.dac_full_scale_V);
  for (const auto& o : c.overrides) {
    const auto eq = o.find('=');
    if (eq == std::string::npos) throw std::invalid_argument(fmt::format("override '{}': expected NAME=VALUE", o));
    text += o.substr(0, eq) + " = " + o.substr(eq + 1) + "\n";
  }
  return hostlib::parse_param_text(text, "benchmark case", base);
}

WindowMetrics run_bench_case(const sim::PlantParams& nominal, const BenchCase& c, std::vector<FirmwareSample>* trace) {
  if (!(c.window_s > 0) || !(c.duration_s >= c.window_s))
    throw std::invalid_argument(
        fmt::format("window {} s must be > 0 and within the duration {} s", c.window_s, c.duration_s));
  const BenchScenario& s = find_bench_scenario(c.scenario);
  const sim::PlantParams plant = bench_plant(nominal, c);
  const params::ParamSet set = bench_params(c, params::default_params());
  const auto samples = static_cast<std::uint32_t>(std::llround(c.duration_s * 1e4));
  // The plant is recorded for the head's true position (head_overshoot_nm_worst).
  InProcessRun run = run_in_process(plant, set, samples, true, Recording{true, true});
  WindowOptions o;
  o.window_s = c.window_s;
  o.settle_band_um = s.settle_band_um > 0 ? s.settle_band_um : 0.05;
  o.track_pitch_um = kTrackPitch_um;
  o.u_max_V =
      hostlib::to_user(params::kIndex<params::ParamId::dac_full_scale>, set.get<params::ParamId::dac_full_scale>()) *
      32767.0 / 32768.0;
  // The head on the track without the sensor: y plus the runout the sensor adds at each sample.
  std::vector<double> head_um(run.plant.size());
  sim::Runout runout(plant.runout);
  for (std::size_t k = 0; k < head_um.size(); ++k)
    head_um[k] = run.plant[k].y_um + runout.position_at_sample_um(k, 1e-4);
  const WindowMetrics m = compute_window_metrics(run.firmware, o, &head_um);
  if (trace != nullptr) *trace = std::move(run.firmware);
  return m;
}

std::string bench_csv_header() {
  return "window_s,rms_error_um,peak_error_um,mean_error_nm,pes_3sigma_nm,pes_3sigma_pct_track,rms_command_mV,peak_"
         "command_mV,"
         "command_hf_rms_mV,saturated_pct,steps,steps_not_settled,overshoot_pct_mean,overshoot_pct_worst,overshoot_nm_"
         "worst,"
         "settling_ms_mean,settling_ms_worst,static_offset_nm_mean,static_offset_nm_worst,transient_rms_error_um,"
         "final_m_hat,final_sigma_hat,final_phi_hat,final_w_hat_norm,max_abs_m_hat,max_abs_sigma_hat,max_abs_phi_hat,"
         "max_w_hat_norm,"
         "final_c_hat,final_theta_hat,max_abs_c_hat,max_abs_theta_hat,head_overshoot_nm_worst";
}

std::string bench_csv_row(const WindowMetrics& m) {
  return fmt::format(
      "{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{"
      ":.6g},{:.6g},{:.6g},"
      "{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}",
      m.window_s, m.rms_error_um, m.peak_error_um, m.mean_error_nm, m.pes_3sigma_nm, m.pes_3sigma_pct_track,
      m.rms_command_mV, m.peak_command_mV, m.command_hf_rms_mV, m.saturated_pct, m.steps, m.steps_not_settled,
      m.overshoot_pct_mean, m.overshoot_pct_worst, m.overshoot_nm_worst, m.settling_ms_mean, m.settling_ms_worst,
      m.static_offset_nm_mean, m.static_offset_nm_worst, m.transient_rms_error_um, m.final_m_hat, m.final_sigma_hat,
      m.final_phi_hat, m.final_w_hat_norm, m.max_abs_m_hat, m.max_abs_sigma_hat, m.max_abs_phi_hat, m.max_w_hat_norm,
      m.final_c_hat, m.final_theta_hat, m.max_abs_c_hat, m.max_abs_theta_hat, m.head_overshoot_nm_worst);
}

}  // namespace hddservo::loop

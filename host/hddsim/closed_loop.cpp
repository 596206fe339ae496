// hddsim closed-loop: the firmware core (the same fixed-point ServoLoop as the MCU images and
// servo-fw) in the loop with the plant, in one process, deterministic. Writes the firmware's and
// the plant's view of every sample and prints the metrics.
//   hddsim closed-loop --plant hdd --controller nn --scenario sine200 [--duration-s 1.5]
//                      [--params gains.toml] [--set nn_k=5e-5] [--out fw.csv] [--plant-out plant.csv]
// Columns of both CSVs: docs/csv.md.
// With --inject sine: the loop measurement instead (docs/frf.md), a stepped sine injected at the
// firmware's injection point, L, S, T, P, crossover and margins, beside the analytic loop:
//   hddsim closed-loop --plant hdd --controller pid --inject sine --no-friction [--inject-amplitude-v 0.05]
//                      [--fmin-hz 20 --fmax-hz 3000 --points 30] --frf-out frf.csv [--png bode.png]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.hpp"
#include "hostlib/cli.hpp"
#include "hostlib/output_file.hpp"
#include "hostlib/param_file.hpp"
#include "loop/inject_run.hpp"
#include "loop/loop_frf.hpp"
#include "loop/margins.hpp"
#include "loop/metrics.hpp"
#include "loop/trajectory.hpp"
#include "params/scenarios.hpp"
#include "sim/params.hpp"

namespace hddsim {
namespace {

struct ClosedLoopOptions {
  std::string plant = "hdd", controller = "nn", scenario = "sine200", params_file, out, plant_out;
  std::vector<std::string> overrides;
  double duration_s = 1.5, transient_s = 0.5, settle_band = 0.05;
  bool no_delay = false;
  bool transient_given = false;
  // --inject
  std::string inject, frf_out, png;
  std::vector<double> inject_amplitudes_V;
  double knee_Hz = 670, amplitude_max_V = 2.0, fmin_Hz = 20, fmax_Hz = 3000, settle_s = 0.05, measure_s = 0.2;
  int points = 30, refine = 4;
  int chirp_period = 4096, chirp_periods = 16;
  bool no_friction = false, freeze_adaptation = false;
};

std::string margins_text(double fc, double pm, double gm, double gm_f, double ms, double ms_f) {
  return fmt::format(
      "crossover {:.2f} Hz, PM {:.2f} deg, GM {:.2f} dB at {:.1f} Hz, peak |S| {:.3f} ({:.2f} dB) at {:.1f} Hz", fc, pm,
      gm, gm_f, ms, 20 * std::log10(ms), ms_f);
}

int run_injection(const ClosedLoopOptions& o, hddservo::sim::PlantParams plant, const hddservo::params::ParamSet& set) {
  using namespace hddservo;
  if (o.inject != "sine" && o.inject != "chirp")
    throw std::invalid_argument(fmt::format("--inject: '{}' is not measured in-process (sine, chirp)", o.inject));
  if (o.fmax_Hz < o.fmin_Hz)
    throw std::invalid_argument(fmt::format("--fmax-hz {} is below --fmin-hz {}", o.fmax_Hz, o.fmin_Hz));
  if (o.no_friction) plant.friction.enabled = false;
  const std::vector<double> amplitudes =
      o.inject_amplitudes_V.empty() ? std::vector<double>{0.1} : o.inject_amplitudes_V;
  const std::string friction = plant.friction.enabled ? "" : " (friction off)";
  std::vector<std::pair<std::string, std::vector<loop::FrfPoint>>> sweeps;
  std::string csv;
  for (double amplitude : amplitudes) {
    loop::InjectOptions io;
    io.amplitude_V = amplitude;
    io.knee_Hz = o.knee_Hz;
    io.amplitude_max_V = o.amplitude_max_V;
    io.settle_s = o.settle_s;
    io.measure_s = o.measure_s;
    io.computational_delay = !o.no_delay;
    io.adaptation = !o.freeze_adaptation;
    loop::SimulatedFrf rig(plant, set, io);
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<loop::FrfPoint> pts =
        o.inject == "chirp"
            ? rig.measure_chirp(o.fmin_Hz, o.fmax_Hz, o.chirp_period, o.chirp_periods)
            : loop::stepped_sine(
                  loop::log_frequencies(o.fmin_Hz, o.fmax_Hz, o.points), [&](double f) { return rig.measure(f); },
                  o.refine,
                  [](const loop::FrfPoint& p) {
                    fmt::print(
                        "  {:8.2f} Hz  |L| {:7.2f} dB {:8.2f} deg  |S| {:7.2f} dB  |P| {:7.2f} dB  coherence {:.4f}\n",
                        p.f_Hz, 20 * std::log10(std::abs(p.L)), std::arg(p.L) * 180 / std::numbers::pi,
                        20 * std::log10(std::abs(p.S)), 20 * std::log10(std::abs(p.P)), p.coherence());
                  });
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const loop::FrfMargins mm = loop::frf_margins(pts);
    fmt::print("closed-loop --inject {}: {} points, {:.2f} s simulated in {:.2f} s wall; {} loop on {}{}, d {} V\n",
               o.inject, pts.size(), rig.samples_run() * 1e-4, wall_s, o.controller, plant.name, friction, amplitude);
    fmt::print("  measured: {}\n", margins_text(mm.crossover_Hz, mm.phase_margin_deg, mm.gain_margin_dB,
                                                mm.gain_margin_Hz, mm.peak_sensitivity, mm.peak_sensitivity_Hz));
    csv +=
        loop::frf_csv(pts, fmt::format("hddsim closed-loop --inject sine: {} on {}{}, d = {} V (x (f/{} Hz)^2 above, "
                                       "<= {} V)",
                                       o.controller, plant.name, friction, amplitude, o.knee_Hz, o.amplitude_max_V));
    sweeps.emplace_back(fmt::format("d {} V", amplitude), pts);
  }
  std::vector<loop::FrfPoint> model;
  try {
    const loop::LoopModel lm = loop::loop_model(plant, set);
    const loop::Margins am = loop::compute_margins(lm);
    fmt::print("  analytic (friction off): {}\n",
               margins_text(am.crossover_Hz, am.phase_margin_deg, am.gain_margin_dB, am.gain_margin_Hz,
                            am.peak_sensitivity, am.peak_sensitivity_Hz));
    for (double f : loop::log_frequencies(o.fmin_Hz, o.fmax_Hz, 400)) model.push_back(loop::model_point(lm, f));
  } catch (const std::invalid_argument&) {
    // a controller without a linear model (off): no analytic curves
  }
  const std::string title =
      fmt::format("hddsim closed-loop --inject sine: {} on {}{}", o.controller, plant.name, friction);
  if (!o.frf_out.empty()) hostlib::write_file_atomically(o.frf_out, csv);
  if (!o.png.empty()) loop::write_bode_png_series(o.png, title, sweeps, model);
  return 0;
}

int run_closed_loop(ClosedLoopOptions o) {
  using namespace hddservo;
  // The default 0.5 s stands whenever the run is longer; a shorter run is judged after its first third.
  if (!o.transient_given && o.transient_s >= o.duration_s) o.transient_s = o.duration_s / 3;
  if (o.transient_s >= o.duration_s)
    throw std::invalid_argument(
        fmt::format("--transient-s {} is not inside the run (--duration-s {}): the metrics would have no samples",
                    o.transient_s, o.duration_s));
  const sim::PlantParams plant = sim::load_plant(o.plant);
  params::ParamSet set = params::default_params();
  if (!o.params_file.empty()) set = hostlib::load_param_file(o.params_file, set);
  const auto scenario = params::scenario_from_name(o.scenario);
  if (!scenario)
    throw std::invalid_argument(fmt::format("--scenario: unknown '{}' (sine100, sine200, step0.5, step5)", o.scenario));
  params::apply_scenario(set, *scenario);
  std::string text = fmt::format("controller = \"{}\"\n", o.controller);
  for (const auto& s : o.overrides) {
    const auto eq = s.find('=');
    if (eq == std::string::npos) throw std::invalid_argument(fmt::format("--set {}: expected NAME=VALUE", s));
    text += s.substr(0, eq) + " = " + s.substr(eq + 1) + "\n";
  }
  set = hostlib::parse_param_text(text, "command line", set);
  if (!o.inject.empty()) return run_injection(o, plant, set);
  const auto samples = static_cast<std::uint32_t>(std::llround(o.duration_s * 1e4));
  const auto t0 = std::chrono::steady_clock::now();
  const loop::InProcessRun run = loop::run_in_process(plant, set, samples, !o.no_delay);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!o.out.empty()) hostlib::write_file_atomically(o.out, loop::firmware_csv(run.firmware));
  if (!o.plant_out.empty()) hostlib::write_file_atomically(o.plant_out, loop::plant_csv(run.plant));
  loop::MetricOptions mo;
  mo.transient_s = o.transient_s;
  mo.settle_band = o.settle_band;
  const loop::Metrics m = loop::compute_metrics(run.firmware, mo);
  fmt::print("closed-loop: {} samples in {:.3f} s wall: {:.0f} samples/s, {:.0f}x real time (recording every sample)\n",
             samples, wall_s, samples / wall_s, o.duration_s / wall_s);
  fmt::print(
      "closed-loop {} {} on {}, {:.3f} s: RMS error {:.4f} um, peak {:.4f} um (t >= {:.2f} s); RMS command {:.4f} V, "
      "peak {:.3f} V\n",
      o.controller, o.scenario, plant.name, o.duration_s, m.rms_error_um, m.peak_error_um, o.transient_s,
      m.rms_command_V, m.peak_command_V);
  if (m.steps)
    fmt::print(
        "  {} steps: overshoot {:.1f}% mean, {:.1f}% worst; settling (+-{:.1f}% band) {:.2f} ms mean, {:.2f} ms worst, "
        "{} not settled\n",
        m.steps, m.overshoot_pct_mean, m.overshoot_pct_worst, 100 * mo.settle_band, m.settling_ms_mean,
        m.settling_ms_worst, m.steps_not_settled);
  if (m.steps)
    fmt::print("  static offset (mean error over the last {:.1f} ms of each level): {:.1f} nm mean, {:.1f} nm worst\n",
               1e3 * mo.static_window_s, 1e3 * m.static_offset_um_mean, 1e3 * m.static_offset_um_worst);
  if (o.controller == "nn")
    fmt::print(
        "  final estimates: m_hat {:.4g} V s^2/um, sigma_hat {:.4g} V s/um, phi_hat {:.4g} V, |W_hat| {:.4g} V (peaks "
        "{:.4g}, {:.4g}, {:.4g}, {:.4g})\n",
        m.final_m_hat, m.final_sigma_hat, m.final_phi_hat, m.final_w_hat_norm, m.max_abs_m_hat, m.max_abs_sigma_hat,
        m.max_abs_phi_hat, m.max_w_hat_norm);
  return 0;
}

}  // namespace

void add_closed_loop_command(CLI::App& app, Action& action) {
  auto options = std::make_shared<ClosedLoopOptions>();
  CLI::App* sub = app.add_subcommand("closed-loop",
                                     "the fixed-point ServoLoop in the loop with the plant, in-process, deterministic");
  using namespace hddservo::hostlib;
  add_plant_option(*sub, options->plant);
  sub->add_option("--controller", options->controller, "off | pid | nn | pid_ff | pid_dob")
      ->check(CLI::IsMember({"off", "pid", "nn", "pid_ff", "pid_dob"}));
  sub->add_option("--scenario", options->scenario, "sine100 | sine200 | step0.5 | step5")
      ->check(CLI::IsMember({"sine100", "sine200", "step0.5", "step5"}));
  sub->add_option("--duration-s", options->duration_s, "simulated time")->check(in_range(1e-4, 3600, "s"));
  sub->add_option("--transient-s", options->transient_s,
                  "metrics use t >= this (inside the run; default: 0.5 s, or a third of a run not longer than that)")
      ->check(in_range(0, 3600, "s"))
      ->each([options](const std::string&) { options->transient_given = true; });
  sub->add_option("--settle-band", options->settle_band, "settling band as a fraction of the step")
      ->check(in_range(1e-6, 1.0));
  sub->add_option("--params", options->params_file, "parameter file (TOML, user units)")->check(CLI::ExistingFile);
  sub->add_option("--set", options->overrides, "NAME=VALUE in user units (repeatable)");
  sub->add_option("--out", options->out, "firmware view of every sample (CSV, servo-report reads it)")
      ->check(output_file());
  sub->add_option("--plant-out", options->plant_out, "plant view of every sample (CSV, exact: hashes compare runs)")
      ->check(output_file());
  sub->add_flag("--no-delay", options->no_delay, "no one-sample computational delay");
  sub->add_option("--inject", options->inject,
                  "loop measurement instead of the scenario (docs/frf.md): sine (stepped) or chirp (periodic)")
      ->check(CLI::IsMember({"sine", "chirp"}));
  sub->add_option("--inject-amplitude-v", options->inject_amplitudes_V,
                  "--inject: amplitude of d up to the knee (default 0.1; several, comma-separated: one sweep each)")
      ->delimiter(',')
      ->check(in_range(1e-6, 2.5, "V"));
  sub->add_option("--inject-knee-hz", options->knee_Hz,
                  "--inject: above this, the amplitude grows as (f / knee)^2 (0: constant)")
      ->check(in_range(0, 5000, "Hz"));
  sub->add_option("--inject-max-v", options->amplitude_max_V, "--inject: the shaped amplitude's limit")
      ->check(in_range(1e-6, 2.5, "V"));
  sub->add_option("--fmin-hz", options->fmin_Hz, "--inject: lowest frequency")->check(in_range(1, 4999, "Hz"));
  sub->add_option("--fmax-hz", options->fmax_Hz, "--inject: highest frequency")->check(in_range(1, 4999, "Hz"));
  sub->add_option("--points", options->points, "--inject: log-spaced frequencies")->check(in_range(1, 10000));
  sub->add_option("--refine", options->refine, "--inject: bisections around each crossover / -180 deg crossing")
      ->check(in_range(0, 20));
  sub->add_option("--settle-s", options->settle_s, "--inject: settling after each frequency step")
      ->check(in_range(0, 60, "s"));
  sub->add_option("--measure-s", options->measure_s, "--inject: analysed window per frequency")
      ->check(in_range(1e-3, 60, "s"));
  sub->add_option("--chirp-period-samples", options->chirp_period,
                  "--inject chirp: samples per period of the sweep fmin -> fmax (DFT bins 1 / (period T))")
      ->check(in_range(64, 65535));
  sub->add_option("--chirp-periods", options->chirp_periods, "--inject chirp: periods averaged (after one settling)")
      ->check(in_range(1, 1000));
  sub->add_flag("--no-friction", options->no_friction, "--inject: the LuGre friction off");
  sub->add_flag("--freeze-adaptation", options->freeze_adaptation,
                "--inject: the NN law's estimates held at zero (its linear part: the analytic model's)");
  sub->add_option("--frf-out", options->frf_out, "--inject: L, S, T, P per frequency (CSV, docs/frf.md)")
      ->check(output_file());
  sub->add_option("--png", options->png, "--inject: Bode plot of L, S, T, P with the analytic loop (gnuplot)")
      ->check(output_file());
  sub->callback([options, &action] { action = [options] { return run_closed_loop(*options); }; });
}

}  // namespace hddsim

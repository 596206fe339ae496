// hddsim closed-loop: the firmware core (the same fixed-point ServoLoop as the MCU images and
// servo-fw) in the loop with the plant, in one process, deterministic. Writes the firmware's and
// the plant's view of every sample and prints the metrics.
//   hddsim closed-loop --plant hdd --controller nn --scenario sine200 [--duration-s 1.5]
//                      [--params gains.toml] [--set nn_k=5e-5] [--out fw.csv] [--plant-out plant.csv]
// Columns of both CSVs: docs/csv.md.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.hpp"
#include "hostlib/cli.hpp"
#include "hostlib/output_file.hpp"
#include "hostlib/param_file.hpp"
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
};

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
  sub->callback([options, &action] { action = [options] { return run_closed_loop(*options); }; });
}

}  // namespace hddsim

// servo-replay: recorded drive data through the firmware core, offline.
//
//   servo-replay --input samples.csv --out signals.csv [--params gains.toml] [--set nn_k=5e-5]
//                [--controller pid|nn|off] [--scenario sine200] [--twin]
//   servo-replay --list-params        the parameter table (units, ranges, defaults) without a drive
//
// The input has an `adc_counts` column (raw LDV ADC samples, one per 100 us, within the 16-bit
// range) or an `x_um` column (positions, converted with the set's LDV sensitivity). The output is
// the firmware record (docs/csv.md): the DAC command and every internal signal per sample, which
// servo-report reads. Exit status: hostlib/cli.hpp (0 ok, 2 bad input).
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "hostlib/cli.hpp"
#include "hostlib/csv.hpp"
#include "hostlib/output_file.hpp"
#include "hostlib/param_file.hpp"
#include "hostlib/param_units.hpp"
#include "replay.hpp"

int main(int argc, char** argv) {
  using namespace hddservo;
  CLI::App app{"servo-replay: run recorded ADC samples through the fixed-point ServoLoop"};
  hostlib::setup_cli(app);
  std::string input_path, output_path, params_path, controller, scenario;
  std::vector<std::string> overrides;
  bool with_twin = false;
  app.add_flag_callback(
      "--list-params",
      [] {
        fmt::print("{}", replay::parameter_table());
        throw CLI::Success();
      },
      "print the parameter table (name, unit, default, range) and exit");
  app.add_option("--input", input_path, "CSV with an adc_counts or an x_um column")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--out", output_path, "CSV to write (written atomically)")->required()->check(hostlib::output_file());
  app.add_option("--params", params_path, "parameter file (TOML, user units); defaults otherwise")
      ->check(CLI::ExistingFile);
  app.add_option("--set", overrides, "NAME=VALUE in user units, applied after --params (repeatable)");
  app.add_option("--controller", controller,
                 "off | pid | nn (overrides the parameter file; default: the file's, else nn)")
      ->check(CLI::IsMember({"off", "pid", "nn"}));
  app.add_option("--scenario", scenario,
                 "sine100 | sine200 | step0.5 | step5: sets the reference (default: the file's)")
      ->check(CLI::IsMember({"sine100", "sine200", "step0.5", "step5"}));
  app.add_flag("--twin", with_twin, "also run the double-precision twin and add its command and estimates");
  if (const auto status = hostlib::parse_cli(app, argc, argv)) return *status;

  try {
    params::ParamSet set = params::default_params();
    if (!params_path.empty()) set = hostlib::load_param_file(params_path, set);
    if (!scenario.empty()) set = hostlib::apply_scenario_name(set, scenario);
    if (!controller.empty()) overrides.insert(overrides.begin(), "controller=" + controller);
    set = hostlib::apply_settings(set, overrides);

    const hostlib::CsvTable input = hostlib::read_csv(input_path);
    const auto counts = replay::adc_counts_from(input, set);
    const replay::ReplayResult result = replay::run_replay(set, counts, replay::ReplayOptions{with_twin});
    hostlib::write_file_atomically(output_path, replay::to_csv(result));
    fmt::print(stderr, "servo-replay: {} samples ({:.4f} s), rms e {:.5f} um, {} at an ADC rail -> {}\n", counts.size(),
               static_cast<double>(counts.size()) * 1e-4, result.rms_error_um, result.over_range_samples, output_path);
    if (with_twin)
      fmt::print(stderr, "servo-replay: largest |u - u_twin| {:.3g} V (DAC LSB {:.3g} V)\n",
                 result.max_twin_difference_V,
                 hostlib::to_user(*params::index_of(params::ParamId::dac_full_scale),
                                  set.get<params::ParamId::dac_full_scale>()) /
                     32768);
  } catch (...) {
    return hostlib::exit_code_for_current_exception("servo-replay");
  }
  return 0;
}

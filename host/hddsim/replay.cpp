// hddsim replay: per-sample input held over each period -> per-sample plant and sensor outputs.
#include <fmt/format.h>

#include <memory>
#include <string>

#include "commands.hpp"
#include "hostlib/cli.hpp"
#include "hostlib/csv.hpp"
#include "hostlib/output_file.hpp"
#include "sim/params.hpp"
#include "sim/plant.hpp"
#include "sim/sensor.hpp"

namespace hddsim {
namespace {

struct ReplayOptions {
  std::string plant = "hdd", input_file, output_file;
  double period_s = 1e-4;
  bool no_friction = false, no_disturbances = false, no_dac = false;
};

int run_replay(const ReplayOptions& options) {
  using namespace hddservo::sim;
  PlantParams params = load_plant(options.plant);
  if (options.no_friction) params.friction.enabled = false;
  if (options.no_disturbances) {
    params.force_disturbance.enabled = false;
    params.runout.enabled = false;
    params.sensor.noise_enabled = false;
  }
  // All input rows are checked before anything is simulated or written.
  const std::vector<double> u = hddservo::hostlib::read_csv(options.input_file).values("u_V");

  Plant plant(params, options.period_s);
  Sensor sensor(params);
  Dac dac(params.dac);
  hddservo::hostlib::AtomicFile out(options.output_file);
  std::ostream& csv = out.stream();
  csv << "# hddsim replay: plant " << options.plant << " (" << params.name << "), input " << options.input_file
      << ", period " << options.period_s << " s\n"
      << "# row k: the sample taken at t_k = k T (before u_k acts), then u_k held over [t_k, t_k + T]\n"
      << "k,t_s,u_V,applied_V,dac_saturated,y_um,x_um,v_um_s,z_um,friction_V,"
         "disturbance_V,runout_um,adc_counts,measured_um,over_range\n";
  std::uint64_t over_range = 0, saturated = 0;
  for (std::size_t k = 0; k < u.size(); ++k) {
    const std::int16_t counts = sensor.sample_counts(plant);
    const double applied = options.no_dac ? u[k] : dac.apply_V(u[k]);
    const bool dac_saturated = !options.no_dac && dac.saturated();
    over_range += sensor.over_range();
    saturated += dac_saturated;
    csv << k << ',' << plant.time_s() << ',' << u[k] << ',' << applied << ',' << dac_saturated << ','
        << plant.position_um() << ',' << plant.rigid_position_um() << ',' << plant.velocity_um_s() << ','
        << plant.bristle_z() << ',' << plant.friction_V() << ',' << plant.disturbance_V() << ',' << sensor.runout_um()
        << ',' << counts << ',' << sensor.measured_position_um() << ',' << sensor.over_range() << '\n';
    plant.advance(applied);
  }
  out.commit();
  fmt::print("replay: {} samples -> {} (ADC over-range {}, DAC saturated {})\n", u.size(), options.output_file,
             over_range, saturated);
  return 0;
}

}  // namespace

void add_replay_command(CLI::App& app, Action& action) {
  auto options = std::make_shared<ReplayOptions>();
  CLI::App* cmd =
      app.add_subcommand("replay", "Replay a per-sample input u_V (held over each period) through the drive");
  add_plant_option(*cmd, options->plant);
  cmd->add_option("--input", options->input_file, "CSV with a header containing u_V, one row per sample")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", options->output_file, "Output CSV (written completely or not at all)")
      ->required()
      ->check(hddservo::hostlib::output_file());
  cmd->add_option("--period-s", options->period_s, "Sample period")->check(hddservo::hostlib::in_range(1e-7, 1.0, "s"));
  cmd->add_flag("--no-friction", options->no_friction, "Switch the LuGre friction off");
  cmd->add_flag("--no-disturbances", options->no_disturbances, "Switch force disturbance, runout and LDV noise off");
  cmd->add_flag("--no-dac", options->no_dac, "Apply u_V as given (no DAC quantization or saturation)");
  cmd->callback([options, &action] { action = [options] { return run_replay(*options); }; });
}

}  // namespace hddsim

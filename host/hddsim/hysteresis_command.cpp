// hddsim hysteresis: Fig. 3 - friction against velocity and displacement under a slow sine.
#include <fmt/format.h>

#include <memory>
#include <sstream>
#include <string>

#include "commands.hpp"
#include "hostlib/cli.hpp"
#include "hostlib/output_file.hpp"
#include "io.hpp"
#include "sim/hysteresis.hpp"
#include "sim/params.hpp"

namespace hddsim {
namespace {

struct HysteresisCommandOptions {
  std::string plant = "classic", output_file, png_file;
  double amplitude_V = 0.013, frequency_Hz = 90.0;
  int cycles = 1, settle_cycles = 30;
};

void write_png(const HysteresisCommandOptions& options, const std::string& plant_name) {
  hddservo::hostlib::AtomicFile png(options.png_file);
  std::ostringstream script;
  std::ostringstream title;
  title << "LuGre hysteresis, plant '" << plant_name << "', u = " << options.amplitude_V << " sin(2 pi "
        << options.frequency_Hz << " t)";
  script << "set terminal pngcairo size 1200,520 font 'Sans,11'\n"
         << "set output " << gnuplot_quote(png.temporary_path().string()) << "\n"
         << "set datafile separator ','\nset datafile commentschars '#'\n"
         << "set multiplot layout 1,2 title " << gnuplot_quote(title.str()) << "\n"
         << "set grid\nunset key\nset format x '%.2g'\nset format y '%.2g'\n"
         << "set xlabel 'velocity dx/dt (um/s)'\nset ylabel 'friction force h (V)'\n"
         << "plot " << gnuplot_quote(options.output_file) << " skip 1 using 4:6 with lines lw 2 lc rgb '#1f5fa8'\n"
         << "set xlabel 'displacement x (um)'\n"
         << "plot " << gnuplot_quote(options.output_file) << " skip 1 using 3:6 with lines lw 2 lc rgb '#b8401a'\n"
         << "unset multiplot\n";
  run_gnuplot(script.str());
  png.commit_external();
}

int run_hysteresis_command(const HysteresisCommandOptions& options) {
  using namespace hddservo::sim;
  const PlantParams params = load_plant(options.plant);
  HysteresisOptions h;
  h.amplitude_V = options.amplitude_V;
  h.frequency_Hz = options.frequency_Hz;
  h.record_cycles = options.cycles;
  h.settle_cycles = options.settle_cycles;
  const HysteresisResult result = run_hysteresis(params, h);

  hddservo::hostlib::AtomicFile out(options.output_file);
  std::ostream& csv = out.stream();
  csv << "# hddsim hysteresis: plant " << options.plant << " (" << params.name << "), u = " << options.amplitude_V
      << " sin(2 pi " << options.frequency_Hz << " t), after " << options.settle_cycles << " periods; loop area "
      << result.loop_area_V_um << " V um per period, largest branch gap " << result.max_branch_gap_V << " V\n"
      << "t_s,u_V,x_um,v_um_s,z_um,friction_V\n";
  for (const HysteresisSample& s : result.samples)
    csv << s.t_s << ',' << s.u_V << ',' << s.x_um << ',' << s.v_um_s << ',' << s.z_um << ',' << s.friction_V << '\n';
  out.commit();
  fmt::print(
      "hysteresis: {} samples -> {}\n  friction range {:.6g} V, velocity range {:.6g} um/s\n"
      "  loop area (energy per period) {:.6g} V um, largest gap between the branches {:.6g} V\n",
      result.samples.size(), options.output_file, result.friction_range_V, result.velocity_range_um_s,
      result.loop_area_V_um, result.max_branch_gap_V);
  if (!options.png_file.empty()) {
    write_png(options, params.name);
    fmt::print("hysteresis: plot -> {}\n", options.png_file);
  }
  return 0;
}

}  // namespace

void add_hysteresis_command(CLI::App& app, Action& action) {
  auto options = std::make_shared<HysteresisCommandOptions>();
  CLI::App* cmd =
      app.add_subcommand("hysteresis", "Fig. 3: friction force against velocity and displacement under a sine input");
  using namespace hddservo::hostlib;
  add_plant_option(*cmd, options->plant);
  cmd->add_option("--out", options->output_file, "Output CSV")->required()->check(output_file());
  cmd->add_option("--png", options->png_file, "Also plot both loops to this PNG (gnuplot)")->check(output_file());
  cmd->add_option("--amplitude-v", options->amplitude_V, "Input amplitude (Remark 2: 0.013 V)")
      ->check(in_range(1e-9, 10.0, "V"));
  cmd->add_option("--freq-hz", options->frequency_Hz, "Input frequency (Remark 2: 180 pi rad/s = 90 Hz)")
      ->check(in_range(1e-3, 1e5, "Hz"));
  cmd->add_option("--cycles", options->cycles, "Periods recorded")->check(in_range(1, 1000));
  cmd->add_option("--settle-cycles", options->settle_cycles, "Periods skipped first (start-up transient)")
      ->check(in_range(0, 100000));
  cmd->callback([options, &action] { action = [options] { return run_hysteresis_command(*options); }; });
}

}  // namespace hddsim

// hddsim frf: stepped-sine frequency response in continuous time (sim/frf.hpp), CSV and PNG.
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "commands.hpp"
#include "hostlib/cli.hpp"
#include "hostlib/output_file.hpp"
#include "io.hpp"
#include "sim/frf.hpp"
#include "sim/params.hpp"

namespace hddsim {
namespace {

struct FrfCommandOptions {
  std::string plant = "hdd", output_file, png_file;
  std::vector<double> amplitudes_V;
  double fmin_Hz = 10.0, fmax_Hz = 20000.0;
  int points = 50;
  int points_per_cycle = 256;
  double tolerance = 2e-4;
  bool no_friction = false;
};

std::string millivolts(double volts) {
  std::ostringstream out;
  out << volts * 1e3 << " mV";
  return out.str();
}

void write_png(const FrfCommandOptions& options, const std::string& plant_name,
               const std::vector<std::vector<hddservo::sim::FrfPoint>>& sweeps) {
  // Data for gnuplot: one block per amplitude.
  char data_path[] = "/tmp/hddsim-frf-XXXXXX";
  const int fd = ::mkstemp(data_path);
  if (fd < 0) throw std::runtime_error("frf: cannot create a temporary data file");
  ::close(fd);
  {
    std::ofstream data(data_path);
    data.precision(10);
    for (const auto& sweep : sweeps) {
      for (const auto& p : sweep)
        data << p.frequency_Hz << ' ' << p.gain_dB << ' ' << p.phase_deg << ' ' << p.identified_gain_dB << ' '
             << p.identified_phase_deg << ' ' << p.double_integrator_gain_dB << '\n';
      data << "\n\n";
    }
  }
  hddservo::hostlib::AtomicFile png(options.png_file);
  std::ostringstream script;
  script << "set terminal pngcairo size 1100,850 font 'Sans,11'\n"
         << "set output " << gnuplot_quote(png.temporary_path().string()) << "\n"
         << "set multiplot layout 2,1 title "
         << gnuplot_quote("Stepped-sine FRF, head position / VCM input, plant '" + plant_name + "'" +
                          (options.no_friction ? " (friction off)" : ""))
         << "\n"
         << "set logscale x\nset grid xtics mxtics ytics\nset key outside right top\n"
         << "set xrange [" << options.fmin_Hz << ":" << options.fmax_Hz << "]\n"
         << "set ylabel 'gain (dB re 1 um/V)'\nset format x '%g'\n"
         << "plot ";
  for (std::size_t i = 0; i < sweeps.size(); ++i)
    script << gnuplot_quote(data_path) << " index " << i << " using 1:2 with linespoints pt 7 ps 0.6 lw 1.5 title "
           << gnuplot_quote("measured, " + millivolts(options.amplitudes_V[i])) << ", ";
  script << gnuplot_quote(data_path)
         << " index 0 using 1:4 with lines lw 1.5 dt 2 lc rgb 'black' title 'G_P G_{R1..4} (eqs. 36-40)', "
         << gnuplot_quote(data_path) << " index 0 using 1:6 with lines lw 1 dt 3 lc rgb 'gray40' title 'G_P alone'\n"
         << "set xlabel 'frequency (Hz)'\nset ylabel 'phase (deg)'\n"
         << "plot ";
  for (std::size_t i = 0; i < sweeps.size(); ++i)
    script << gnuplot_quote(data_path) << " index " << i << " using 1:3 with linespoints pt 7 ps 0.6 lw 1.5 title "
           << gnuplot_quote("measured, " + millivolts(options.amplitudes_V[i])) << ", ";
  script << gnuplot_quote(data_path)
         << " index 0 using 1:5 with lines lw 1.5 dt 2 lc rgb 'black' title 'G_P G_{R1..4}'\n"
         << "unset multiplot\n";
  try {
    run_gnuplot(script.str());
  } catch (...) {
    ::unlink(data_path);
    throw;
  }
  ::unlink(data_path);
  png.commit_external();
}

int run_frf(const FrfCommandOptions& options) {
  using namespace hddservo::sim;
  if (options.fmax_Hz < options.fmin_Hz)
    throw std::invalid_argument(
        fmt::format("frf: --fmax-hz {} is below --fmin-hz {}", options.fmax_Hz, options.fmin_Hz));
  PlantParams params = load_plant(options.plant);
  if (options.no_friction) params.friction.enabled = false;
  const std::vector<double> frequencies = log_spaced(options.fmin_Hz, options.fmax_Hz, options.points);

  std::vector<std::vector<FrfPoint>> sweeps;
  for (double amplitude : options.amplitudes_V) {
    FrfOptions frf;
    frf.amplitude_V = amplitude;
    frf.points_per_cycle = options.points_per_cycle;
    frf.tolerance = options.tolerance;
    sweeps.push_back(measure_frf(params, frequencies, frf));
  }

  hddservo::hostlib::AtomicFile out(options.output_file);
  std::ostream& csv = out.stream();
  csv << "# hddsim frf: plant " << options.plant << " (" << params.name << ")"
      << (options.no_friction ? ", friction off" : "") << "; continuous-time stepped sine, " << options.points_per_cycle
      << " steps per period, head position / input\n"
      << "amplitude_V,frequency_Hz,gain_dB,phase_deg,identified_gain_dB,identified_phase_deg,double_integrator_gain_dB,"
         "gain_error_dB,phase_error_deg,re_um_per_V,im_um_per_V,peak_um,drift_um_s,window_change,windows,settled\n";
  int unsettled = 0;
  for (const auto& sweep : sweeps) {
    for (const FrfPoint& p : sweep) {
      double phase_error = p.phase_deg - p.identified_phase_deg;
      phase_error -= 360.0 * std::round(phase_error / 360.0);
      csv << p.amplitude_V << ',' << p.frequency_Hz << ',' << p.gain_dB << ',' << p.phase_deg << ','
          << p.identified_gain_dB << ',' << p.identified_phase_deg << ',' << p.double_integrator_gain_dB << ','
          << (p.gain_dB - p.identified_gain_dB) << ',' << phase_error << ',' << p.response_um_per_V.real() << ','
          << p.response_um_per_V.imag() << ',' << p.peak_position_um << ',' << p.drift_um_s << ',' << p.window_change
          << ',' << p.windows << ',' << p.settled << '\n';
      unsettled += !p.settled;
    }
  }
  out.commit();
  fmt::print(
      "frf: {} frequencies x {} amplitude(s) -> {}{}\n", frequencies.size(), options.amplitudes_V.size(),
      options.output_file,
      unsettled > 0 ? fmt::format(" ({} point(s) did not settle within tolerance; see 'settled')", unsettled) : "");
  if (!options.png_file.empty()) {
    write_png(options, params.name, sweeps);
    fmt::print("frf: plot -> {}\n", options.png_file);
  }
  return 0;
}

}  // namespace

void add_frf_command(CLI::App& app, Action& action) {
  auto options = std::make_shared<FrfCommandOptions>();
  CLI::App* cmd = app.add_subcommand("frf", "Stepped-sine frequency response in continuous time (Figs. 5-6)");
  using namespace hddservo::hostlib;
  add_plant_option(*cmd, options->plant);
  cmd->add_option("--amplitude-v", options->amplitudes_V, "Input amplitude(s) (repeat or comma-separate for several)")
      ->required()
      ->delimiter(',')
      ->check(in_range(1e-9, 10.0, "V"));
  cmd->add_option("--fmin-hz", options->fmin_Hz, "Lowest frequency")->check(in_range(1e-3, 1e6, "Hz"));
  cmd->add_option("--fmax-hz", options->fmax_Hz, "Highest frequency")->check(in_range(1e-3, 1e6, "Hz"));
  cmd->add_option("--points", options->points, "Number of log-spaced frequencies")->check(in_range(1, 100000));
  cmd->add_option("--steps-per-period", options->points_per_cycle, "Integration steps per period of the drive")
      ->check(in_range(16, 100000));
  cmd->add_option("--tolerance", options->tolerance, "Relative change between two windows counted as settled")
      ->check(in_range(1e-12, 1.0));
  cmd->add_flag("--no-friction", options->no_friction,
                "Switch the LuGre friction off (compare with the analytic model)");
  cmd->add_option("--out", options->output_file, "Output CSV")->required()->check(output_file());
  cmd->add_option("--png", options->png_file, "Also plot gain and phase to this PNG (gnuplot)")->check(output_file());
  cmd->callback([options, &action] { action = [options] { return run_frf(*options); }; });
}

}  // namespace hddsim

// servo-report: metrics and plots of closed-loop runs: the firmware record (docs/csv.md) that
// servo-fw --out, hddsim closed-loop --out and servo-replay --out write.
//
//   servo-report --run PID=fw_pid.csv --run "adaptive NN=fw_nn.csv" --out-dir report/ [--title T]
//
// Prints the metrics table (Markdown) and writes report/metrics.md, report/tracking.png
// (tracking error), report/command.png (control input) and report/estimates.png (the adaptive
// law's estimates) with gnuplot. Exit status: hostlib/cli.hpp (0 ok, 2 bad input: file and line
// named, a transient not inside a run, gnuplot failing).
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "hostlib/cli.hpp"
#include "hostlib/output_file.hpp"
#include "loop/metrics.hpp"
#include "loop/trajectory.hpp"

namespace {
using namespace hddservo;

struct Run {
  std::string label;
  std::string path;
  std::vector<loop::FirmwareSample> samples;
  loop::Metrics metrics;
};

std::string metrics_table(const std::vector<Run>& runs, const loop::MetricOptions& o) {
  std::string t = fmt::format(
      "| controller | RMS error (um) | peak error (um) | steps | overshoot mean / worst (%) | settling mean / worst "
      "(ms, +-{:.0f}% band) | "
      "RMS / peak command (V) | final m_hat (V s^2/um) | final sigma_hat (V s/um) | final phi_hat (V) | final "
      "abs(W_hat) (V) |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|\n",
      100 * o.settle_band);
  for (const auto& r : runs) {
    const auto& m = r.metrics;
    const std::string steps = m.steps ? fmt::format("{}", m.steps) : "-";
    const std::string os = m.steps ? fmt::format("{:.1f} / {:.1f}", m.overshoot_pct_mean, m.overshoot_pct_worst) : "-";
    const std::string st =
        m.steps ? fmt::format("{:.2f} / {:.2f}{}", m.settling_ms_mean, m.settling_ms_worst,
                              m.steps_not_settled ? fmt::format(" ({} not settled)", m.steps_not_settled) : "")
                : "-";
    t += fmt::format("| {} | {:.4f} | {:.4f} | {} | {} | {} | {:.4f} / {:.3f} | {:.3g} | {:.3g} | {:.3g} | {:.3g} |\n",
                     r.label, m.rms_error_um, m.peak_error_um, steps, os, st, m.rms_command_V, m.peak_command_V,
                     m.final_m_hat, m.final_sigma_hat, m.final_phi_hat, m.final_w_hat_norm);
  }
  return t;
}

// One data file per run for gnuplot: t, e, u, x, x_d, m_hat, sigma_hat, phi_hat, |W_hat|.
void write_plot_data(const Run& r, const std::filesystem::path& file) {
  std::string out = "# t_s e_um u_V x_um x_d_um m_hat_V_s2_per_um sigma_hat_V_s_per_um phi_hat_V w_hat_norm_V\n";
  for (const auto& f : r.samples) {
    const auto& s = f.record;
    out += fmt::format("{:.4f} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g}\n", s.index * 1e-4,
                       std::ldexp(s.e.raw, -24), std::ldexp(s.u.raw, -27), std::ldexp(s.x.raw, -24),
                       std::ldexp(s.ref.x_d.raw, -24), f.m_hat, f.sigma_hat, f.phi_hat, f.w_hat_norm);
  }
  hostlib::write_file_atomically(file, out);
}

std::string plot_lines(const std::vector<Run>& runs, const std::filesystem::path& dir, int column) {
  std::string s;
  for (std::size_t i = 0; i < runs.size(); ++i)
    s += fmt::format("{}'{}' using 1:{} with lines lw 1.2 title '{}'", i ? ", " : "",
                     (dir / fmt::format("run{}.dat", i)).string(), column, runs[i].label);
  return s;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"servo-report: metrics table and plots of closed-loop runs"};
  hostlib::setup_cli(app);
  std::vector<std::string> run_args;
  std::string out_dir = "report", title = "closed loop";
  loop::MetricOptions options;
  bool no_plots = false;
  app.add_option("--run", run_args, "LABEL=FILE.csv (firmware record), repeatable")->required();
  app.add_option("--out-dir", out_dir, "where metrics.md and the PNGs go (created if missing)");
  app.add_option("--title", title, "plot title");
  auto* transient =
      app.add_option("--transient-s", options.transient_s,
                     "metrics use t >= this (inside every run; default: 0.5 s, or a third of the shortest run)")
          ->check(hostlib::in_range(0, 3600, "s"));
  app.add_option("--settle-band", options.settle_band, "settling band as a fraction of the step")
      ->check(hostlib::in_range(1e-6, 1.0));
  app.add_flag("--no-plots", no_plots, "metrics only");
  if (const auto status = hostlib::parse_cli(app, argc, argv)) return *status;

  std::vector<Run> runs;
  try {
    for (const auto& a : run_args) {
      const auto eq = a.find('=');
      if (eq == std::string::npos || eq == 0)
        throw std::invalid_argument(fmt::format("--run {}: expected LABEL=FILE", a));
      Run r{a.substr(0, eq), a.substr(eq + 1), {}, {}};
      r.samples = loop::read_firmware_csv(r.path);
      // The default transient shrinks with a short run; one given must lie inside every run.
      if (transient->count() == 0)
        options.transient_s = std::min(options.transient_s, static_cast<double>(r.samples.size()) * 1e-4 / 3);
      runs.push_back(std::move(r));
    }
    for (auto& r : runs) {
      try {
        r.metrics = loop::compute_metrics(r.samples, options);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(fmt::format("{}: --transient-s: {}", r.path, e.what()));
      }
    }
    std::filesystem::create_directories(out_dir);
    const std::string table = metrics_table(runs, options);
    fmt::print("{}", table);
    hostlib::write_file_atomically(
        std::filesystem::path(out_dir) / "metrics.md",
        fmt::format("# {}\n\nMetrics over t >= {} s.\n\n{}", title, options.transient_s, table));
    if (no_plots) return 0;
    const std::filesystem::path dir = std::filesystem::absolute(out_dir);
    for (std::size_t i = 0; i < runs.size(); ++i) write_plot_data(runs[i], dir / fmt::format("run{}.dat", i));
    const double t_end = runs.front().samples.back().record.index * 1e-4;
    const double t_zoom = std::max(0.0, t_end - 0.05);  // the last 50 ms: individual periods visible
    std::string gp = fmt::format(
        "set terminal pngcairo size 1100,650 font 'DejaVu Sans,11' noenhanced\nset grid\nset key outside right "
        "top\nset xlabel 'time (s)'\n"
        "set output '{0}/tracking.png'\nset multiplot layout 2,1 title '{1}: tracking error e = x - x_d'\n"
        "set ylabel 'e (um)'\nplot {2}\nset xrange [{3}:{4}]\nset title 'last 50 ms'\nplot {2}\nunset multiplot\nset "
        "xrange [*:*]\nunset title\n"
        "set output '{0}/command.png'\nset multiplot layout 2,1 title '{1}: control input u (VCM driver)'\n"
        "set ylabel 'u (V)'\nplot {5}\nset xrange [{3}:{4}]\nset title 'last 50 ms'\nplot {5}\nunset multiplot\nset "
        "xrange [*:*]\nunset title\n"
        "set output '{0}/estimates.png'\nset multiplot layout 2,2 title '{1}: adaptive estimates'\nset xtics 0.25\nset "
        "format y '%.2g'\n"
        "set ylabel 'm_hat (V s^2/um)'\nplot {6}\nset ylabel 'sigma_hat (V s/um)'\nplot {7}\nset ylabel 'phi_hat "
        "(V)'\nplot {8}\n"
        "set ylabel '|W_hat| (V)'\nplot {9}\nunset multiplot\n",
        dir.string(), title, plot_lines(runs, dir, 2), t_zoom, t_end, plot_lines(runs, dir, 3),
        plot_lines(runs, dir, 6), plot_lines(runs, dir, 7), plot_lines(runs, dir, 8), plot_lines(runs, dir, 9));
    hostlib::write_file_atomically(dir / "plots.gp", gp);
    const std::string cmd = fmt::format("gnuplot '{}'", (dir / "plots.gp").string());
    if (std::system(cmd.c_str()) != 0)
      throw std::runtime_error("gnuplot failed (is gnuplot-nox installed? scripts/setup installs it)");
  } catch (...) {
    return hostlib::exit_code_for_current_exception("servo-report");
  }
  return 0;
}

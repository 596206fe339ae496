// hddsim bench-case: one benchmark task (drive, controller, scenario, disturbance seed), one CSV
// row of metrics on stdout (docs/benchmark.md; scripts/benchmark runs the task list).
//   hddsim bench-case --controller pid --scenario track [--drive 17 --population-seed 1] [--seed 3]
//                     [--duration-s 20 --window-s 10] [--set pid_kp=0.03] [--header] [--run-hash]
//   hddsim bench-case --batch < cases.txt     (one case's options per line; scripts/campaign)
//   hddsim bench-case --list-scenarios
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "hostlib/csv.hpp"
#include "hostlib/output_file.hpp"

#include "loop/bench.hpp"
#include "loop/margins.hpp"
#include "loop/trajectory.hpp"
#include "sim/params.hpp"

namespace hddsim {
namespace {

struct BenchCaseOptions {
  std::string plant = "hdd", trace;
  hddservo::loop::BenchCase c;
  bool header = false, list = false, run_hash = false, batch = false;
};

// The row of one case (with the run hash when asked), no newline.
std::string bench_case_row(const BenchCaseOptions& o) {
  using namespace hddservo;
  const sim::PlantParams nominal = o.plant.find('/') == std::string::npos && o.plant.find(".toml") == std::string::npos
                                       ? sim::load_preset(o.plant)
                                       : sim::load_plant_file(o.plant);
  std::vector<loop::FirmwareSample> trace;
  const bool keep = !o.trace.empty() || o.run_hash;
  const loop::WindowMetrics m = loop::run_bench_case(nominal, o.c, keep ? &trace : nullptr);
  if (!o.trace.empty()) hostlib::write_file_atomically(o.trace, loop::firmware_csv(trace));
  if (o.run_hash) return fmt::format("{},{:016x}", loop::bench_csv_row(m), loop::firmware_trace_hash(trace));
  return loop::bench_csv_row(m);
}

void add_case_options(CLI::App* sub, BenchCaseOptions& o) {
  sub->add_option("--plant", o.plant, "nominal plant: file (TOML) or preset name");
  sub->add_option("--drive", o.c.drive, "0: the nominal drive; i: drive i of the population")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--population-seed", o.c.population_seed, "seed of the drive population");
  sub->add_option("--population-size", o.c.population_size, "drives in the population")->check(CLI::PositiveNumber);
  sub->add_option("--controller", o.c.controller, "controller (off, pid, nn, ...)");
  sub->add_option("--scenario", o.c.scenario, "benchmark scenario (--list-scenarios)");
  sub->add_option("--seed", o.c.seed, "disturbance seed (0: the plant file's)");
  sub->add_option("--duration-s", o.c.duration_s, "simulated time")->check(CLI::PositiveNumber);
  sub->add_option("--window-s", o.c.window_s, "metrics over the last window-s of the run")->check(CLI::PositiveNumber);
  sub->add_option("--set", o.c.overrides, "NAME=VALUE in user units (repeatable)");
  sub->add_option("--trace", o.trace, "also write the firmware view of every sample (CSV, as closed-loop --out)");
  sub->add_flag("--run-hash", o.run_hash,
                "add a column run_hash: a hash of every sample as the firmware has it (equal hashes: the same run)");
}

// --batch: one case per line of stdin (the options above, separated by spaces), one answer per
// line on stdout: "ok ROW" or "error MESSAGE". Each case is run as by its own process (nothing
// is carried from one case to the next: the plant, parameters and seeds are built per case), so
// a campaign pays the process start once per batch (docs/campaigns.md).
int run_bench_batch() {
  std::string line;
  while (std::getline(std::cin, line)) {
    std::vector<std::string> tokens;
    std::istringstream words(line);
    for (std::string w; words >> w;) tokens.push_back(w);
    if (tokens.empty()) continue;
    BenchCaseOptions o;
    CLI::App app{"bench-case batch line"};
    add_case_options(&app, o);
    std::string answer;
    try {
      std::reverse(tokens.begin(), tokens.end());  // CLI11 takes the arguments last first
      app.parse(tokens);
      answer = "ok " + bench_case_row(o);
    } catch (const CLI::ParseError& e) {
      answer = fmt::format("error {}", e.what());
    } catch (const std::exception& e) {
      answer = fmt::format("error {}", e.what());
    }
    std::replace(answer.begin(), answer.end(), '\n', ' ');
    fmt::print("{}\n", answer);
    std::fflush(stdout);
  }
  return 0;
}

int run_bench_case(const BenchCaseOptions& o) {
  using namespace hddservo;
  if (o.list) {
    for (const auto& s : loop::bench_scenarios()) fmt::print("{}\t{}\n", s.name, s.description);
    return 0;
  }
  if (o.batch) return run_bench_batch();
  const std::string row = bench_case_row(o);
  if (o.header) fmt::print("{}{}\n", loop::bench_csv_header(), o.run_hash ? ",run_hash" : "");
  fmt::print("{}\n", row);
  return 0;
}

}  // namespace

void add_bench_case_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<BenchCaseOptions>();
  CLI::App* sub = app.add_subcommand("bench-case", "one benchmark task: one CSV row of metrics (docs/benchmark.md)");
  add_case_options(sub, *o);
  sub->add_flag("--header", o->header, "print the CSV header first");
  sub->add_flag("--list-scenarios", o->list, "list the scenarios and exit");
  sub->add_flag("--batch", o->batch,
                "read one case per line of stdin (these options), answer one line each: ok ROW or error MESSAGE");
  sub->callback([o, &action] { action = [o] { return run_bench_case(*o); }; });
}

}  // namespace hddsim

// hddsim bench-margins: the margins of one controller's loop on the nominal drive with friction
// off (loop/margins.hpp), one CSV row; the Bode data and the sine-injection check on request.
//   hddsim bench-margins --controller pid [--set ...] [--nn-point m_hat,sigma_hat,bound_V]
//                        [--bode bode.csv] [--check check.csv] [--header]
namespace hddsim {
namespace {

struct BenchMarginsOptions {
  std::string plant = "hdd", controller = "pid", bode, check;
  std::vector<std::string> overrides;
  std::vector<double> nn_point;
  bool header = false;
};

int run_bench_margins(const BenchMarginsOptions& o) {
  using namespace hddservo;
  const sim::PlantParams nominal = o.plant.find('/') == std::string::npos && o.plant.find(".toml") == std::string::npos
                                       ? sim::load_preset(o.plant)
                                       : sim::load_plant_file(o.plant);
  loop::BenchCase c;
  c.controller = o.controller;
  c.scenario = "track";
  c.overrides = o.overrides;
  const params::ParamSet set = loop::bench_params(c);
  loop::NnOperatingPoint nn;
  if (!o.nn_point.empty()) {
    if (o.nn_point.size() != 3) throw std::runtime_error("--nn-point: expected m_hat,sigma_hat,bound_V");
    nn = loop::NnOperatingPoint{o.nn_point[0], o.nn_point[1], o.nn_point[2]};
  }
  const loop::LoopModel model = loop::loop_model(nominal, set, nn);
  const loop::Margins m = loop::compute_margins(model);
  if (o.header)
    fmt::print(
        "crossover_Hz,phase_margin_deg,gain_margin_dB,gain_margin_Hz,peak_sensitivity,peak_sensitivity_dB,"
        "peak_sensitivity_Hz,stable,spectral_radius,meets_targets\n");
  fmt::print("{:.4g},{:.4g},{:.4g},{:.4g},{:.4g},{:.4g},{:.4g},{:d},{:.6f},{:d}\n", m.crossover_Hz, m.phase_margin_deg,
             m.gain_margin_dB, m.gain_margin_Hz, m.peak_sensitivity, 20 * std::log10(m.peak_sensitivity),
             m.peak_sensitivity_Hz, static_cast<int>(m.stable), m.spectral_radius, static_cast<int>(loop::meets(m)));
  if (!o.bode.empty()) {
    std::string text = "f_Hz,loop_gain_dB,loop_phase_deg,sensitivity_dB,plant_gain_dB,controller_gain_dB\n";
    for (int i = 0; i < 400; ++i) {
      const double f = 10.0 * std::pow(4999.0 / 10.0, i / 399.0);
      const auto L = loop::loop_gain(model, f);
      text += fmt::format("{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n", f, 20 * std::log10(std::abs(L)),
                          std::arg(L) * 180 / std::numbers::pi, -20 * std::log10(std::abs(1.0 + L)),
                          20 * std::log10(std::abs(loop::plant_response(model, f))),
                          20 * std::log10(std::abs(loop::controller_response(model, f))));
    }
    hostlib::write_file_atomically(o.bode, text);
  }
  if (!o.check.empty()) {
    std::string text = "f_Hz,model_gain_dB,model_phase_deg,measured_gain_dB,measured_phase_deg\n";
    for (double f : {50.0, 300.0, 1000.0, 3000.0}) {
      const auto r = loop::measure_loop_gain(nominal, set, f, 0.02 * std::max(1.0, (f / 300) * (f / 300)));
      const auto L = loop::loop_gain(model, r.f_Hz);
      text += fmt::format("{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n", r.f_Hz, 20 * std::log10(std::abs(L)),
                          std::arg(L) * 180 / std::numbers::pi, 20 * std::log10(std::abs(r.loop_gain)),
                          std::arg(r.loop_gain) * 180 / std::numbers::pi);
    }
    hostlib::write_file_atomically(o.check, text);
  }
  return 0;
}

}  // namespace

void add_bench_margins_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<BenchMarginsOptions>();
  CLI::App* sub = app.add_subcommand(
      "bench-margins", "crossover, PM, GM, Ms of a controller's loop on the nominal drive (friction off)");
  sub->add_option("--plant", o->plant, "nominal plant: file (TOML) or preset name");
  sub->add_option("--controller", o->controller, "controller (pid, nn, ...)");
  sub->add_option("--set", o->overrides, "NAME=VALUE in user units (repeatable)");
  sub->add_option("--nn-point", o->nn_point, "NN operating point m_hat,sigma_hat,bound_V (inside the boundary layer)")
      ->delimiter(',');
  sub->add_option("--bode", o->bode, "write L, S, P, C over 10 Hz - 5 kHz (CSV)");
  sub->add_option("--check", o->check,
                  "write the model against a simulated sine injection at 50, 300, 1000, 3000 Hz (CSV)");
  sub->add_flag("--header", o->header, "print the CSV header first");
  sub->callback([o, &action] { action = [o] { return run_bench_margins(*o); }; });
}

}  // namespace hddsim

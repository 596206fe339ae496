// ns per 100 us loop sample of the drive simulator (Release build). Not a test: speed is
// reported, never asserted. Run: build/host-release/sim/hddservo_sim_bench
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <benchmark/benchmark.h>

#include "sim/params.hpp"
#include "sim/plant.hpp"
#include "sim/sensor.hpp"

namespace {

using hddservo::sim::Dac;
using hddservo::sim::Plant;
using hddservo::sim::PlantParams;
using hddservo::sim::Sensor;

// One loop sample as the closed loop does it: ADC sample, a command, DAC, hold over the period.
void run_loop(benchmark::State& state, const PlantParams& params) {
  Plant plant(params, 1e-4);
  Sensor sensor(params);
  Dac dac(params.dac);
  // A stand-in controller: PD on the measured position (about 300 Hz crossover, the range
  // DESIGN.md gives for this loop) tracking a 2 um, 100 Hz sine (a table, so the harness costs
  // next to nothing): the plant slides, sticks and reverses as in Figs. 9-11.
  constexpr double kp_V_per_um = 0.0274, kd_V_s_per_um = 4.4e-5, period_s = 1e-4;
  std::vector<double> reference_um(100);
  for (std::size_t k = 0; k < reference_um.size(); ++k)
    reference_um[k] = 2.0 * std::sin(2.0 * 3.141592653589793 * static_cast<double>(k) / 100.0);
  std::size_t k = 0;
  double previous_error_um = 0.0;
  double peak_um = 0.0;
  for (auto _ : state) {
    const std::int16_t counts = sensor.sample_counts(plant);
    const double error_um = reference_um[k] - counts * sensor.um_per_count();
    const double u_V = kp_V_per_um * error_um + kd_V_s_per_um * (error_um - previous_error_um) / period_s;
    previous_error_um = error_um;
    k = (k + 1) % reference_um.size();
    plant.advance(dac.volts_from_counts(dac.counts_from_volts(u_V)));
    peak_um = std::max(peak_um, std::abs(plant.position_um()));
    benchmark::DoNotOptimize(counts);
  }
  state.counters["peak_um"] = peak_um;
  state.counters["dac_saturations"] = static_cast<double>(dac.saturation_count());
  state.counters["substeps"] = plant.substeps_per_sample();
  state.counters["fine_fraction"] =
      static_cast<double>(plant.fine_sample_count()) / static_cast<double>(plant.sample_count());
  state.counters["ns_per_sample"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                       benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["x_realtime"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * 1e-4, benchmark::Counter::kIsRate);
}

void BM_HddEverythingOn(benchmark::State& state) { run_loop(state, hddservo::sim::load_preset("hdd")); }

void BM_HddFrictionOff(benchmark::State& state) {
  PlantParams p = hddservo::sim::load_preset("hdd");
  p.friction.enabled = false;
  run_loop(state, p);
}

void BM_HddDisturbancesOff(benchmark::State& state) {
  PlantParams p = hddservo::sim::load_preset("hdd");
  p.force_disturbance.enabled = false;
  p.runout.enabled = false;
  p.sensor.noise_enabled = false;
  run_loop(state, p);
}

void BM_PlantAdvanceOnly(benchmark::State& state) {
  Plant plant(hddservo::sim::load_preset("hdd"), 1e-4);
  std::vector<double> u(100);
  for (std::size_t k = 0; k < u.size(); ++k)
    u[k] = 0.02 * std::sin(2.0 * 3.141592653589793 * static_cast<double>(k) / 100.0);
  std::size_t k = 0;
  for (auto _ : state) {
    plant.advance(u[k]);
    k = (k + 1) % u.size();
    benchmark::DoNotOptimize(plant.position_um());
  }
  state.counters["ns_per_sample"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                       benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

}  // namespace

BENCHMARK(BM_HddEverythingOn);
BENCHMARK(BM_HddFrictionOff);
BENCHMARK(BM_HddDisturbancesOff);
BENCHMARK(BM_PlantAdvanceOnly);
BENCHMARK_MAIN();

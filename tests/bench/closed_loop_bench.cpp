// Real-time factor of the in-process closed loop (hddsim closed-loop's engine, loop::run_in_process):
// the fixed-point ServoLoop and the hdd preset (friction, modes, force disturbance, runout, LDV
// noise: everything on) for the paper's four scenarios, PID and adaptive NN. Not a test: speed is
// measured and reported (README), never asserted.
//   cmake --preset host-release && cmake --build --preset host-release --target closed_loop_bench
//   build/host-release/tests/bench/closed_loop_bench
// x_realtime = simulated seconds per second of CPU time (one core).
#include <benchmark/benchmark.h>

#include <string>

#include "loop/trajectory.hpp"
#include "params/scenarios.hpp"
#include "sim/params.hpp"

namespace {
using namespace hddservo;

constexpr std::uint32_t kSamples = 5000;  // 0.5 s of simulated time per iteration

void BM_ClosedLoop(benchmark::State& state) {
  const sim::PlantParams plant = sim::load_preset("hdd");
  auto set = params::default_params();
  const auto scenario = static_cast<params::Scenario>(state.range(1));
  params::apply_scenario(set, scenario);
  set.set<params::ParamId::controller>(static_cast<std::int32_t>(state.range(0)));
  const bool record = state.range(2) != 0;
  for (auto _ : state) {
    const loop::InProcessRun run = loop::run_in_process(plant, set, kSamples, true, loop::Recording{record, record});
    benchmark::DoNotOptimize(run.firmware.size());
  }
  const double samples = static_cast<double>(state.iterations()) * kSamples;
  state.counters["ns_per_sample"] =
      benchmark::Counter(samples, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["x_realtime"] = benchmark::Counter(samples * 1e-4, benchmark::Counter::kIsRate);
  state.SetLabel(std::string(state.range(0) == 1 ? "PID " : "adaptive NN ") +
                 std::string(params::scenario_info(scenario).name) +
                 (record ? ", recording every sample" : ", no recording"));
}
// Args: controller (1 PID, 2 NN), scenario (0 sine100, 1 sine200, 2 step0.5, 3 step5), record.
BENCHMARK(BM_ClosedLoop)
    ->ArgsProduct({{1, 2}, {0, 1, 2, 3}, {1}})
    ->ArgsProduct({{1, 2}, {1}, {0}})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

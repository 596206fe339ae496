// ns per ServoLoop::step on the host, per controller and RBF grid size.
//   cmake --preset host-release && cmake --build --preset host-release --target servo_step_bench
//   build/host-release/tests/bench/servo_step_bench
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <memory>

#include "app/servo_loop.hpp"
#include "params/scenarios.hpp"

namespace {
using namespace hddservo;

// A 1 kHz-ish wobble of a few hundred counts: every branch of the law stays exercised.
std::array<std::int32_t, 4096> make_counts() {
  std::array<std::int32_t, 4096> c{};
  for (std::size_t i = 0; i < c.size(); ++i)
    c[i] = static_cast<std::int32_t>(std::lround(600 * std::sin(0.05 * static_cast<double>(i))));
  return c;
}

void BM_ServoLoopStep(benchmark::State& state) {
  static const auto counts = make_counts();
  auto loop = std::make_unique<app::ServoLoop>();
  auto set = params::default_params();
  params::apply_scenario(set, params::Scenario::sine200);
  set.set<params::ParamId::controller>(static_cast<std::int32_t>(state.range(0)));
  set.set<params::ParamId::rbf_nx>(static_cast<std::int32_t>(state.range(1)));
  set.set<params::ParamId::rbf_nv>(static_cast<std::int32_t>(state.range(1)));
  if (!loop->stage(set).ok()) state.SkipWithError("parameter set refused");
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(loop->step(counts[i++ & 4095]));
  }
  state.SetLabel(state.range(0) == 1 ? "PID"
                                     : "adaptive NN " + std::to_string(state.range(1) * state.range(1)) + " nodes");
}
BENCHMARK(BM_ServoLoopStep)->Args({1, 5})->Args({2, 3})->Args({2, 5})->Args({2, 7});

}  // namespace

BENCHMARK_MAIN();

// One benchmark task: (drive, controller, scenario, disturbance seed) -> one row of metrics
// (docs/benchmark.md). The scenarios are the paper's four plus the ones a servo engineer uses:
// a sine grid, track following, long steps (2 % settling, static offset) and seeks that
// saturate the driver. `hddsim bench-case` runs one task; scripts/benchmark runs the list.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "loop/metrics.hpp"
#include "params/param_table.hpp"
#include "sim/params.hpp"

namespace hddservo::loop {

inline constexpr double kTrackPitch_um = 0.170;  // 3.5-in drive of 2006, ~150 ktpi (docs/benchmark.md)

enum class BenchKind { sine, hold, step, seek };

struct BenchScenario {
  std::string name;
  BenchKind kind = BenchKind::sine;
  bool runout = true;       // false: the LDV view (no track, no repeatable runout)
  double amplitude_um = 0;  // sine amplitude or step / seek length
  double ref_freq_Hz = 0;   // the firmware's ref_freq (sine: a tone at ref_freq/2; square: a level every 1/ref_freq)
  double dac_full_scale_V = 0;  // 0: the drive's; otherwise the driver range of both plant and firmware
  double settle_band_um = 0;    // step / seek settling band (absolute)
  std::string description;
};

const std::vector<BenchScenario>& bench_scenarios();
// Throws std::invalid_argument listing the names when unknown.
const BenchScenario& find_bench_scenario(const std::string& name);

struct BenchCase {
  int drive = 0;  // 0: nominal; i >= 1: drive i of the population
  std::uint64_t population_seed = 1;
  int population_size = 100;
  std::string controller = "nn";  // a `controller` value as a parameter file takes it
  std::string scenario = "sine200";
  std::uint64_t seed = 0;  // disturbance seed (sim::set_disturbance_seed)
  double duration_s = 20.0;
  double window_s = 10.0;              // metrics over the last window_s
  std::vector<std::string> overrides;  // NAME=VALUE in user units, applied last
};

// The plant and the parameter set a case runs with (tests and margins use them too).
sim::PlantParams bench_plant(const sim::PlantParams& nominal, const BenchCase& c);
params::ParamSet bench_params(const BenchCase& c, const params::ParamSet& base = params::default_params());

// With trace, the firmware's view of every sample is kept there as well.
WindowMetrics run_bench_case(const sim::PlantParams& nominal, const BenchCase& c,
                             std::vector<FirmwareSample>* trace = nullptr);

// One CSV line (no newline) per case, fixed columns and formats, so that two runs of the same
// case give the same bytes.
std::string bench_csv_header();
std::string bench_csv_row(const WindowMetrics& m);

}  // namespace hddservo::loop

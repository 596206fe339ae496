// servo-replay's engine: ADC samples through ServoLoop (the firmware core, bit for bit), with the
// double-precision twin alongside when asked; every internal signal of every sample comes out, in
// the firmware record's columns (docs/csv.md), so servo-report reads the result.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hostlib/csv.hpp"
#include "loop/trajectory.hpp"
#include "params/param_table.hpp"

namespace hddservo::replay {

struct ReplayOptions {
  bool with_twin = false;
};

struct TwinColumns {
  double u_V = 0, sigma_hat = 0, m_hat = 0, phi_hat = 0;
};

struct ReplayResult {
  std::vector<loop::FirmwareSample> samples;
  std::vector<TwinColumns> twin;  // with_twin only, one per sample
  std::size_t over_range_samples = 0;
  double rms_error_um = 0;
  double max_twin_difference_V = 0;  // with_twin only
};

// ADC counts from the input table: an `adc_counts` column (integers within the 16-bit ADC's
// range), or an `x_um` column converted with the set's LDV sensitivity (beyond the sensor's range
// it reads a rail, as the ADC would). Throws hostlib::CsvError naming file and line.
std::vector<std::int32_t> adc_counts_from(const hostlib::CsvTable& input, const params::ParamSet& set);

ReplayResult run_replay(const params::ParamSet& set, const std::vector<std::int32_t>& counts,
                        const ReplayOptions& options);

std::string to_csv(const ReplayResult& result);

// The parameter table as servo-replay --list-params prints it: name, unit, default, range, help.
std::string parameter_table();

}  // namespace hddservo::replay

// A closed-loop run, sample by sample, as the two sides see it: the plant (true state, the ADC
// counts it sent, the DAC code it got back) and the firmware (its SampleRecord and estimates).
// In-process runs have both; a HIL run has the plant side in hil-plant and the firmware side in
// servo-fw. The CSV forms are exact (doubles with 17 significant digits), so two runs are
// identical exactly when their files hash the same.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "app/servo_loop.hpp"
#include "params/param_table.hpp"
#include "sim/params.hpp"

namespace hddservo::loop {

struct PlantSample {
  std::uint32_t k = 0;
  std::int16_t adc_counts = 0;  // sent for sample k
  std::int16_t dac_code = 0;    // received for sample k
  double y_um = 0;              // head position at t_k (with modes), before runout and noise
  double x_um = 0, v_um_s = 0;  // rigid body
  double z_um = 0, friction_V = 0;
  double applied_V = 0;  // what the driver held over period k
};

struct FirmwareSample {
  app::SampleRecord record;
  double sigma_hat = 0, m_hat = 0, phi_hat = 0, w_hat_norm = 0;
  double pid_integrator_V = 0;
  double c_hat = 0, theta_hat = 0;  // the NN law's Coulomb level and integral action (V)
  double friction_term_V = 0;       // the law's friction compensation: c^ psi - theta^ - (W^ . S + phi^) sw
};

FirmwareSample firmware_sample(const app::ServoLoop& loop, std::int32_t nodes);

// Column names: docs/csv.md (one vocabulary for every tool's CSV).
std::string plant_csv(const std::vector<PlantSample>& rows);
std::string firmware_csv(const std::vector<FirmwareSample>& rows);
// The firmware record's header and one row without the newline (servo-replay adds columns).
std::string firmware_csv_header();
std::string firmware_csv_row(const FirmwareSample& f);
// Reads firmware_csv() output back (servo-fw --out, hddsim closed-loop); throws hostlib::CsvError
// naming the file and line.
std::vector<FirmwareSample> read_firmware_csv(const std::string& path);

// A 64-bit hash (FNV-1a's step on 64-bit words) of every sample's integers as the firmware has them (ADC counts, x, v, x_d,
// dx_d, e, r, u in their Q formats, DAC code, mode, faults, the estimates' bit patterns): two runs
// hash the same exactly when their closed loops are bit for bit the same (scripts/campaign's
// per-task result hash, docs/campaigns.md).
std::uint64_t firmware_trace_hash(const std::vector<FirmwareSample>& rows);

struct InProcessRun {
  std::vector<PlantSample> plant;
  std::vector<FirmwareSample> firmware;
};

// The firmware core and the drive in one process, deterministic: ServoLoop (fixed point, the very
// code of the MCU images) in the loop with the plant for `samples` samples.
InProcessRun run_in_process(const sim::PlantParams& plant_params, const params::ParamSet& set, std::uint32_t samples,
                            bool computational_delay = true);

// What run_in_process keeps of every sample. Recording costs time (about a third of a sample's cost
// with both on, tests/bench/closed_loop_bench); the trajectory itself does not depend on it.
struct Recording {
  bool plant = true;
  bool firmware = true;
};
InProcessRun run_in_process(const sim::PlantParams& plant_params, const params::ParamSet& set, std::uint32_t samples,
                            bool computational_delay, Recording recording);

}  // namespace hddservo::loop

#include "sim/hysteresis.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "sim/plant.hpp"

namespace hddservo::sim {
namespace {

struct BranchPoint {
  double v, h;
};

// h on a branch (a run of samples with monotonic velocity) at velocity v, by linear interpolation.
bool interpolate(const std::vector<BranchPoint>& branch, double v, double* h) {
  for (std::size_t i = 1; i < branch.size(); ++i) {
    const double v0 = branch[i - 1].v, v1 = branch[i].v;
    if ((v0 - v) * (v1 - v) <= 0.0 && v0 != v1) {
      const double s = (v - v0) / (v1 - v0);
      *h = branch[i - 1].h + s * (branch[i].h - branch[i - 1].h);
      return true;
    }
  }
  return false;
}

}  // namespace

HysteresisResult run_hysteresis(const PlantParams& params_in, const HysteresisOptions& options) {
  if (!(options.frequency_Hz > 0.0) || !std::isfinite(options.amplitude_V) || options.points_per_cycle < 16 ||
      options.record_cycles < 1 || options.settle_cycles < 0)
    throw std::invalid_argument("hysteresis: need frequency > 0, finite amplitude, >= 16 points per cycle, >= 1 cycle");
  PlantParams params = params_in;
  params.force_disturbance.enabled = false;  // the figure is of the deterministic model
  const int ppc = options.points_per_cycle;
  const double dt = 1.0 / (options.frequency_Hz * ppc);
  Plant plant(params, dt);

  auto drive = [&](long k) {
    return options.amplitude_V * std::sin(2.0 * std::numbers::pi * static_cast<double>(k % ppc) / ppc);
  };
  long k = 0;
  for (; k < static_cast<long>(options.settle_cycles) * ppc; ++k) plant.advance_ramp(drive(k), drive(k + 1));

  HysteresisResult result;
  const long record = static_cast<long>(options.record_cycles) * ppc;
  result.samples.reserve(static_cast<std::size_t>(record + 1));
  for (long i = 0; i <= record; ++i, ++k) {
    result.samples.push_back({plant.time_s(), drive(k), plant.rigid_position_um(), plant.velocity_um_s(),
                              plant.bristle_z(), plant.friction_V()});
    if (i < record) plant.advance_ramp(drive(k), drive(k + 1));
  }

  // Loop area: trapezoidal sum of h dx around the closed loop(s).
  double area = 0.0;
  for (std::size_t i = 1; i < result.samples.size(); ++i) {
    const auto& a = result.samples[i - 1];
    const auto& b = result.samples[i];
    area += 0.5 * (a.friction_V + b.friction_V) * (b.x_um - a.x_um);
  }
  result.loop_area_V_um = area / options.record_cycles;

  // Branches of the h-v curve: one period walked from its velocity minimum to its maximum
  // (the accelerating branch) and back (the decelerating one).
  std::vector<BranchPoint> rising, falling;
  const std::size_t period = static_cast<std::size_t>(ppc);
  std::size_t i_min = 0, i_max = 0;
  double h_min = 1e300, h_max = -1e300;
  for (std::size_t i = 0; i < period; ++i) {
    const auto& s = result.samples[i];
    if (s.v_um_s < result.samples[i_min].v_um_s) i_min = i;
    if (s.v_um_s > result.samples[i_max].v_um_s) i_max = i;
    h_min = std::min(h_min, s.friction_V);
    h_max = std::max(h_max, s.friction_V);
  }
  const double v_min = result.samples[i_min].v_um_s;
  const double v_max = result.samples[i_max].v_um_s;
  const std::size_t to_max = (i_max + period - i_min) % period;
  for (std::size_t step = 0; step <= period; ++step) {
    const auto& s = result.samples[(i_min + step) % period];
    if (step <= to_max) rising.push_back({s.v_um_s, s.friction_V});
    if (step >= to_max) falling.push_back({s.v_um_s, s.friction_V});
  }
  result.friction_range_V = h_max - h_min;
  result.velocity_range_um_s = v_max - v_min;
  const double centre = 0.5 * (v_max + v_min);
  const double half = 0.45 * (v_max - v_min);
  for (int i = 0; i <= 100; ++i) {
    const double v = centre - half + 2.0 * half * i / 100.0;
    double h_rise = 0, h_fall = 0;
    if (interpolate(rising, v, &h_rise) && interpolate(falling, v, &h_fall))
      result.max_branch_gap_V = std::max(result.max_branch_gap_V, std::abs(h_rise - h_fall));
  }
  return result;
}

}  // namespace hddservo::sim

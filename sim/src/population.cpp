#include "sim/population.hpp"

#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "sim/random.hpp"

namespace hddservo::sim {
namespace {

constexpr int kFactors = 4 + static_cast<int>(kMaxModes);

double map_factor(const FactorRange& r, double u) {
  if (r.log_uniform) return std::exp(std::log(r.min) + u * (std::log(r.max) - std::log(r.min)));
  return r.min + u * (r.max - r.min);
}

// Uniform integer in [0, n) without modulo bias.
std::uint64_t below(Random& random, std::uint64_t n) {
  const std::uint64_t limit = ~std::uint64_t{0} - (~std::uint64_t{0} % n);
  std::uint64_t x = 0;
  do x = random.next_u64();
  while (x >= limit);
  return x % n;
}

// A mode with its frequencies scaled by f: s -> s/f, i.e. the s^1 coefficients times f and the
// s^0 ones times f^2 (numerator and denominator alike): damping ratio and DC gain unchanged.
ModeParams scale_mode(ModeParams mode, double f) {
  mode.numerator[1] *= f;
  mode.numerator[2] *= f * f;
  mode.denominator[1] *= f;
  mode.denominator[2] *= f * f;
  return mode;
}

}  // namespace

std::vector<DriveVariant> drive_population(std::uint64_t seed, int count, const PopulationRanges& ranges) {
  if (count < 1) throw std::invalid_argument("drive_population: count must be >= 1, got " + std::to_string(count));
  Random random(seed ^ 0x6472697665706f70ULL);  // "drivepop": the population's stream, apart from the disturbances'
  const auto n = static_cast<std::size_t>(count);
  // u[factor][drive] in [0, 1): one value per stratum [j/N, (j+1)/N), strata shuffled per factor.
  std::vector<std::vector<double>> u(kFactors, std::vector<double>(n));
  for (int f = 0; f < kFactors; ++f) {
    std::vector<std::size_t> stratum(n);
    std::iota(stratum.begin(), stratum.end(), std::size_t{0});
    for (std::size_t i = n; i > 1; --i) std::swap(stratum[i - 1], stratum[below(random, i)]);
    for (std::size_t i = 0; i < n; ++i)
      u[static_cast<std::size_t>(f)][i] =
          (static_cast<double>(stratum[i]) + (random.uniform_open0() - 0x1.0p-53)) / static_cast<double>(n);
  }
  std::vector<DriveVariant> drives(n);
  for (std::size_t i = 0; i < n; ++i) {
    DriveVariant& d = drives[i];
    d.index = static_cast<int>(i) + 1;
    d.friction = map_factor(ranges.friction, u[0][i]);
    d.sigma0 = map_factor(ranges.sigma0, u[1][i]);
    d.stribeck = map_factor(ranges.stribeck, u[2][i]);
    d.mass = map_factor(ranges.mass, u[3][i]);
    for (std::size_t m = 0; m < kMaxModes; ++m) d.mode_frequency[m] = map_factor(ranges.mode_frequency, u[4 + m][i]);
  }
  return drives;
}

PlantParams make_drive(const PlantParams& nominal, const DriveVariant& v) {
  PlantParams p = nominal;
  p.name = nominal.name + (v.index == 0 ? "" : " drive " + std::to_string(v.index));
  p.rigid.inverse_mass_um_per_V_s2 = nominal.rigid.inverse_mass_um_per_V_s2 / v.mass;
  FrictionParams& f = p.friction;
  if (v.friction <= 0.0) {
    f.enabled = false;  // fc = fs = 0 is not a LuGre model (alpha = sigma0 / g would be infinite)
  } else {
    f.fc_V *= v.friction;
    f.fs_V *= v.friction;
  }
  f.sigma0_V_per_um *= v.sigma0;
  f.sigma1_V_s_per_um *= std::sqrt(v.sigma0 * v.mass);
  f.dxs_um_s *= v.stribeck;
  f.initial_z_um = 0.0;
  for (std::size_t m = 0; m < p.modes.modes.size(); ++m)
    p.modes.modes[m] = scale_mode(p.modes.modes[m], v.mode_frequency[m]);
  validate(p, "drive " + std::to_string(v.index) + " of the population");
  return p;
}

void set_disturbance_seed(PlantParams& p, std::uint64_t seed) {
  if (seed == 0) return;
  Random random(seed ^ 0x6469737475726221ULL);
  p.force_disturbance.seed = random.next_u64();
  p.sensor.noise_seed = random.next_u64();
  for (double& phase : p.runout.phases_deg) phase = 360.0 * (random.uniform_open0() - 0x1.0p-53);
}

}  // namespace hddservo::sim

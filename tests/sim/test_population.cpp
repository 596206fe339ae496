// The benchmark's drive population: reproducible per seed, every factor within its stated range,
// the Latin hypercube's strata each hit once, and the factors applied to the right parameters.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include "sim/population.hpp"

namespace hddservo::sim {
namespace {

bool same(const DriveVariant& a, const DriveVariant& b) {
  return a.index == b.index && a.friction == b.friction && a.sigma0 == b.sigma0 && a.stribeck == b.stribeck &&
         a.mass == b.mass && a.mode_frequency == b.mode_frequency;
}

TEST(Population, SameSeedGivesIdenticalDrivesAndOtherSeedsDiffer) {
  const auto a = drive_population(17, 100);
  const auto b = drive_population(17, 100);
  const auto c = drive_population(18, 100);
  ASSERT_EQ(a.size(), 100u);
  int differing = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(same(a[i], b[i])) << "drive " << i + 1;
    EXPECT_EQ(a[i].index, static_cast<int>(i) + 1);
    differing += !same(a[i], c[i]);
  }
  EXPECT_EQ(differing, 100);
  // The parameters of the plants built from them too (what a task actually runs).
  const PlantParams nominal = load_preset("hdd");
  const PlantParams p = make_drive(nominal, a[41]), q = make_drive(nominal, b[41]);
  EXPECT_EQ(p.friction.fc_V, q.friction.fc_V);
  EXPECT_EQ(p.rigid.inverse_mass_um_per_V_s2, q.rigid.inverse_mass_um_per_V_s2);
  EXPECT_EQ(p.modes.modes[2].denominator, q.modes.modes[2].denominator);
}

TEST(Population, EveryFactorWithinItsRangeAndEveryStratumHitOnce) {
  constexpr int n = 100;
  const auto drives = drive_population(1, n);
  const PopulationRanges& r = kPopulationRanges;
  // The stratum of a factor value, from the inverse of its map to [0, 1).
  const auto stratum = [&](const FactorRange& range, double value) {
    const double u = range.log_uniform ? std::log(value / range.min) / std::log(range.max / range.min)
                                       : (value - range.min) / (range.max - range.min);
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
    return static_cast<int>(std::floor(u * n));
  };
  std::set<int> friction, sigma0, stribeck, mass, mode0;
  for (const auto& d : drives) {
    EXPECT_GE(d.friction, 0.0);
    EXPECT_LT(d.friction, 3.0);
    EXPECT_GE(d.sigma0, 0.7);
    EXPECT_LT(d.sigma0, 1.3);
    EXPECT_GE(d.stribeck, 1.0 / 3.0 * (1 - 1e-12));
    EXPECT_LT(d.stribeck, 3.0);
    EXPECT_GE(d.mass, 0.8);
    EXPECT_LT(d.mass, 1.2);
    for (double f : d.mode_frequency) {
      EXPECT_GE(f, 0.95);
      EXPECT_LT(f, 1.05);
    }
    friction.insert(stratum(r.friction, d.friction));
    sigma0.insert(stratum(r.sigma0, d.sigma0));
    stribeck.insert(stratum(r.stribeck, d.stribeck));
    mass.insert(stratum(r.mass, d.mass));
    mode0.insert(stratum(r.mode_frequency, d.mode_frequency[0]));
  }
  // Latin hypercube: the 100 values of each factor lie in 100 different strata.
  EXPECT_EQ(friction.size(), 100u);
  EXPECT_EQ(sigma0.size(), 100u);
  EXPECT_EQ(stribeck.size(), 100u);
  EXPECT_EQ(mass.size(), 100u);
  EXPECT_EQ(mode0.size(), 100u);
  EXPECT_THROW(drive_population(1, 0), std::invalid_argument);
}

TEST(Population, FactorsApplyToTheirParameters) {
  const PlantParams nominal = load_preset("hdd");
  DriveVariant v;
  v.index = 7;
  v.friction = 2.0;
  v.sigma0 = 1.2;
  v.stribeck = 0.5;
  v.mass = 0.9;
  v.mode_frequency = {1.04, 0.96, 1.0, 1.01, 1.0, 1.0};
  const PlantParams p = make_drive(nominal, v);
  EXPECT_DOUBLE_EQ(p.friction.fc_V, 2.0 * nominal.friction.fc_V);
  EXPECT_DOUBLE_EQ(p.friction.fs_V, 2.0 * nominal.friction.fs_V);
  EXPECT_DOUBLE_EQ(p.friction.sigma0_V_per_um, 1.2 * nominal.friction.sigma0_V_per_um);
  EXPECT_DOUBLE_EQ(p.friction.dxs_um_s, 0.5 * nominal.friction.dxs_um_s);
  EXPECT_DOUBLE_EQ(p.mass_V_s2_per_um(), 0.9 * nominal.mass_V_s2_per_um());
  // sigma1 / sqrt(sigma0 m) (the presliding damping) is the nominal one.
  const auto damping = [](const PlantParams& q) {
    return q.friction.sigma1_V_s_per_um / std::sqrt(q.friction.sigma0_V_per_um * q.mass_V_s2_per_um());
  };
  EXPECT_NEAR(damping(p), damping(nominal), 1e-12 * damping(nominal));
  ASSERT_EQ(p.modes.modes.size(), 4u);
  for (std::size_t m = 0; m < 4; ++m) {
    const auto& a = nominal.modes.modes[m];
    const auto& b = p.modes.modes[m];
    const double f = v.mode_frequency[m];
    // Natural frequency sqrt(den2/den0) times f; damping ratio den1 / (2 sqrt(den0 den2)) and DC gain num2/den2 kept.
    EXPECT_NEAR(std::sqrt(b.denominator[2] / b.denominator[0]), f * std::sqrt(a.denominator[2] / a.denominator[0]),
                1e-6);
    EXPECT_NEAR(b.denominator[1] / std::sqrt(b.denominator[2]), a.denominator[1] / std::sqrt(a.denominator[2]), 1e-9);
    EXPECT_NEAR(b.numerator[2] / b.denominator[2], a.numerator[2] / a.denominator[2], 1e-12);
  }
  // Friction factor 0: friction off (fc = 0 is not a LuGre model).
  v.friction = 0.0;
  EXPECT_FALSE(make_drive(nominal, v).friction.enabled);
  // The nominal variant is the nominal plant.
  const PlantParams same = make_drive(nominal, DriveVariant{});
  EXPECT_EQ(same.friction.fc_V, nominal.friction.fc_V);
  EXPECT_EQ(same.rigid.inverse_mass_um_per_V_s2, nominal.rigid.inverse_mass_um_per_V_s2);
  EXPECT_EQ(same.modes.modes[0].denominator, nominal.modes.modes[0].denominator);
}

TEST(Population, DisturbanceSeeds) {
  const PlantParams nominal = load_preset("hdd");
  PlantParams zero = nominal, one = nominal, one_again = nominal, two = nominal;
  set_disturbance_seed(zero, 0);
  set_disturbance_seed(one, 1);
  set_disturbance_seed(one_again, 1);
  set_disturbance_seed(two, 2);
  EXPECT_EQ(zero.force_disturbance.seed, nominal.force_disturbance.seed);
  EXPECT_EQ(zero.sensor.noise_seed, nominal.sensor.noise_seed);
  EXPECT_EQ(zero.runout.phases_deg, nominal.runout.phases_deg);
  EXPECT_EQ(one.force_disturbance.seed, one_again.force_disturbance.seed);
  EXPECT_EQ(one.runout.phases_deg, one_again.runout.phases_deg);
  EXPECT_NE(one.force_disturbance.seed, two.force_disturbance.seed);
  EXPECT_NE(one.sensor.noise_seed, two.sensor.noise_seed);
  EXPECT_NE(one.force_disturbance.seed, one.sensor.noise_seed);
  for (double phase : two.runout.phases_deg) {
    EXPECT_GE(phase, 0.0);
    EXPECT_LT(phase, 360.0);
  }
}

}  // namespace
}  // namespace hddservo::sim

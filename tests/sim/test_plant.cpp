// The plant's physics and its guards: free motion, presliding spring, Coulomb sliding, the
// Lemma 1 bound, rest without sgn(0) artefacts, non-finite inputs, determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <limits>
#include <stdexcept>

#include "sim/plant.hpp"
#include "test_util.hpp"

namespace hddservo::sim {
namespace {

TEST(Plant, FrictionFreeBodyFollowsTheDoubleIntegratorExactly) {
  PlantParams p = test::quiet_hdd();
  p.friction.enabled = false;
  p.modes.enabled = false;
  Plant plant(p, 1e-4);
  const double u = 0.01;
  for (int k = 0; k < 100; ++k) plant.advance(u);
  const double t = plant.time_s();
  EXPECT_DOUBLE_EQ(t, 0.01);
  const double expected = 0.5 * u * p.rigid.inverse_mass_um_per_V_s2 * t * t;
  EXPECT_NEAR(plant.rigid_position_um() / expected, 1.0, 1e-12);
  EXPECT_NEAR(plant.velocity_um_s() / (u * p.rigid.inverse_mass_um_per_V_s2 * t), 1.0, 1e-12);
}

TEST(Plant, ModesPassASlowMotionUnchangedToTheHead) {
  PlantParams p = test::quiet_hdd();
  p.friction.enabled = false;
  Plant plant(p, 1e-4);
  for (int k = 0; k < 200; ++k) plant.advance(1e-4);
  // Unit DC gain: at 20 ms the head lags the pivot only by the modes' tiny group delay.
  const double lag_um = plant.velocity_um_s() * 1e-5;  // well above the modes' delay (~1e-5 s)
  EXPECT_NEAR(plant.position_um(), plant.rigid_position_um(), std::abs(lag_um));
  EXPECT_NE(plant.position_um(), plant.rigid_position_um());
}

TEST(Plant, SmallForceIsHeldByThePresslidingSpring) {
  // |u| < fc: the bristles hold it and the body comes to rest with h = sigma0 z = u (the spring
  // behind the flat low-frequency FRF of Fig. 5). x ends a little beyond z: the overshoot of the
  // step slips the bristles a bit (the nonlinear alpha|v|z term), as LuGre presliding does.
  const PlantParams p = test::quiet_hdd();
  Plant plant(p, 1e-4);
  const double u = 0.002;
  for (int k = 0; k < 2000; ++k) plant.advance(u);
  const double z_rest = u / p.friction.sigma0_V_per_um;
  EXPECT_NEAR(plant.bristle_z(), z_rest, 1e-3 * z_rest);
  EXPECT_NEAR(plant.friction_V(), u, 1e-3 * u);
  EXPECT_LT(std::abs(plant.velocity_um_s()), 1e-3);
  EXPECT_GE(plant.rigid_position_um(), z_rest);
  EXPECT_LT(plant.rigid_position_um(), 2.0 * z_rest);
}

TEST(Plant, LargeForceSlidesAgainstCoulombFriction) {
  const PlantParams p = test::quiet_hdd();
  Plant plant(p, 1e-4);
  const double u = 0.05;
  for (int k = 0; k < 50; ++k) plant.advance(u);
  // Sliding fast (v >> dxs): h -> fc + sigma2 v, so the acceleration is (u - fc - sigma2 v)/m.
  const double v0 = plant.velocity_um_s();
  EXPECT_GT(v0, 6 * p.friction.dxs_um_s);
  EXPECT_NEAR(plant.friction_V(), p.friction.fc_V + p.friction.sigma2_V_s_per_um * v0, 1e-4);
  plant.advance(u);
  const double v1 = plant.velocity_um_s();
  const double expected_accel =
      (u - p.friction.fc_V - p.friction.sigma2_V_s_per_um * 0.5 * (v0 + v1)) * p.rigid.inverse_mass_um_per_V_s2;
  EXPECT_NEAR((v1 - v0) / 1e-4 / expected_accel, 1.0, 1e-3);
}

TEST(Plant, BristlesStayWithinTheLemma1Bound) {
  const PlantParams p = test::quiet_hdd();
  Plant plant(p, 1e-4);
  const double bound = p.friction.fs_V / p.friction.sigma0_V_per_um;
  double largest = 0.0;
  for (int k = 0; k < 4000; ++k) {
    plant.advance((k / 250) % 2 ? -0.08 : 0.08);  // hard bang-bang: stick, slip, reversal
    largest = std::max(largest, std::abs(plant.bristle_z()));
  }
  EXPECT_LE(largest, bound * (1 + 1e-9));
  EXPECT_GT(largest, 0.5 * bound);
}

TEST(Plant, StiffClassicSlidingStaysStableForAnyStep) {
  // Remark 2's bristles are stiff when sliding (alpha |v| dt >> 1 at 0.1 ms): explicit schemes
  // diverge there; the exponential update must not.
  PlantParams p = load_preset("classic");
  p.numerics.max_substep_s = 1e-3;  // one huge step per sample on purpose
  Plant plant(p, 1e-3);
  for (int k = 0; k < 2000; ++k) {
    plant.advance(k % 200 < 100 ? 3.0 : -3.0);  // well above fs = 1.5
    ASSERT_LE(std::abs(plant.bristle_z()), p.friction.fs_V / p.friction.sigma0_V_per_um * (1 + 1e-9)) << k;
  }
  EXPECT_TRUE(std::isfinite(plant.rigid_position_um()));
}

TEST(Plant, RestStaysExactlyAtRest) {
  // v = 0, z = 0, u = 0: nothing moves (no sgn(0) artefacts).
  Plant plant(test::quiet_hdd(), 1e-4);
  for (int k = 0; k < 100; ++k) plant.advance(0.0);
  EXPECT_EQ(plant.rigid_position_um(), 0.0);
  EXPECT_EQ(plant.velocity_um_s(), 0.0);
  EXPECT_EQ(plant.bristle_z(), 0.0);
  EXPECT_EQ(plant.friction_V(), 0.0);
}

TEST(Plant, NonFiniteInputIsRefused) {
  Plant plant(test::quiet_hdd(), 1e-4);
  EXPECT_THROW(plant.advance(std::numeric_limits<double>::quiet_NaN()), std::domain_error);
  EXPECT_THROW(plant.advance(std::numeric_limits<double>::infinity()), std::domain_error);
  EXPECT_THROW(plant.advance_ramp(0.0, std::numeric_limits<double>::quiet_NaN()), std::domain_error);
  EXPECT_THROW(plant.set_external_disturbance_V(std::numeric_limits<double>::infinity()), std::domain_error);
  EXPECT_EQ(plant.sample_count(), 0u);  // nothing was integrated
  EXPECT_THROW(Plant(test::quiet_hdd(), 0.0), std::invalid_argument);
  EXPECT_THROW(Plant(test::quiet_hdd(), std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
}

TEST(Plant, BadAlphaOverrideIsReported) {
  PlantParams p = test::quiet_hdd();
  p.friction.alpha_override = [](double, double) { return -1.0; };
  EXPECT_THROW(
      {
        Plant plant(p, 1e-4);
        plant.advance(0.01);
      },
      std::domain_error);
}

TEST(Plant, AlphaOverrideEqualToEq4GivesTheSameMotion) {
  PlantParams p = test::quiet_hdd();
  const auto f = p.friction;
  PlantParams q = p;
  q.friction.alpha_override = [f](double, double v) {
    return f.sigma0_V_per_um / (f.fc_V + (f.fs_V - f.fc_V) * std::exp(-(v / f.dxs_um_s) * (v / f.dxs_um_s)));
  };
  Plant a(p, 1e-4), b(q, 1e-4);
  for (int k = 0; k < 300; ++k) {
    const double u = 0.02 * std::sin(2 * std::numbers::pi * 100 * k * 1e-4);
    a.advance(u);
    b.advance(u);
  }
  EXPECT_NEAR(a.position_um(), b.position_um(), 1e-9 * std::max(1.0, std::abs(a.position_um())));
}

TEST(Plant, SameSeedSameRunDifferentSeedDifferentRun) {
  PlantParams p = load_preset("hdd");  // force disturbance on
  Plant a(p, 1e-4), b(p, 1e-4);
  p.force_disturbance.seed += 1;
  Plant c(p, 1e-4);
  for (int k = 0; k < 500; ++k) {
    a.advance(0.0);
    b.advance(0.0);
    c.advance(0.0);
  }
  EXPECT_EQ(a.position_um(), b.position_um());
  EXPECT_NE(a.position_um(), c.position_um());
  EXPECT_NE(a.position_um(), 0.0);
}

TEST(Plant, ExternalDisturbanceActsLikeANegativeInput) {
  // m ddx + h + d = u. d is linear within a sample, so a step set now ramps in over the next
  // sample: the same as an input ramped with advance_ramp.
  PlantParams p = test::quiet_hdd();
  Plant a(p, 1e-4), b(p, 1e-4);
  b.set_external_disturbance_V(-0.03);
  a.advance_ramp(0.0, 0.03);
  b.advance(0.0);
  for (int k = 0; k < 100; ++k) {
    a.advance(0.03);
    b.advance(0.0);
  }
  EXPECT_NEAR(a.position_um(), b.position_um(), 1e-9 * std::abs(a.position_um()));
  EXPECT_DOUBLE_EQ(b.disturbance_V(), -0.03);
}

}  // namespace
}  // namespace hddservo::sim

namespace hddservo::sim {
namespace {

// friction.change_at_s / change_factor: fc and fs scale from the first sample at t >= change_at_s
// on. Sliding well above the Stribeck velocity the friction is fc + sigma2 v: fc before, 2 fc after.
TEST(Plant, FrictionChangeMidRunScalesCoulombFrictionFromItsSample) {
  PlantParams p = test::quiet_hdd();
  p.modes.enabled = false;
  p.friction.change_at_s = 0.02;
  p.friction.change_factor = 2.0;
  Plant plant(p, 1e-4);
  const double u = 0.05;
  const auto coulomb_part = [&] { return plant.friction_V() - p.friction.sigma2_V_s_per_um * plant.velocity_um_s(); };
  for (int k = 0; k < 199; ++k) plant.advance(u);
  EXPECT_GT(plant.velocity_um_s(), 20 * p.friction.dxs_um_s);  // well past the Stribeck dip
  EXPECT_NEAR(coulomb_part(), p.friction.fc_V, 1e-3 * p.friction.fc_V) << "sample 199: not yet";
  plant.advance(u);  // sample 199 -> 200 still runs with the old friction
  plant.advance(u);  // the first period from t = 0.02 s
  for (int k = 0; k < 50; ++k) plant.advance(u);
  EXPECT_NEAR(coulomb_part(), 2.0 * p.friction.fc_V, 2e-3 * p.friction.fc_V);
}

TEST(Plant, FrictionChangeIsReadFromTheFileAndChecked) {
  std::string text = test::read_text(std::filesystem::path(HDDSERVO_PRESET_SOURCE_DIR) / "hdd.toml");
  const std::string key = "initial_z = 0.0               # um\n";
  ASSERT_NE(text.find(key), std::string::npos);
  text.replace(text.find(key), key.size(), key + "change_at_s = 1.0\nchange_factor = 2.0\n");
  const PlantParams p = load_plant_file(test::write_temp("friction_change.toml", text));
  EXPECT_EQ(p.friction.change_at_s, 1.0);
  EXPECT_EQ(p.friction.change_factor, 2.0);
  PlantParams bad = p;
  bad.friction.change_factor = 0.0;
  EXPECT_THROW(validate(bad, "test"), std::runtime_error);
}

}  // namespace
}  // namespace hddservo::sim

// The linear parts: the state-space realization reproduces eqs. (36)-(40), the discretization is
// exact.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <complex>

#include "sim/linear_model.hpp"
#include "sim/params.hpp"

namespace hddservo::sim {
namespace {

TEST(LinearModel, RealizationMatchesTransferFunctions) {
  const PlantParams p = load_preset("hdd");
  const ContinuousModel model = continuous_model(p, 0.0);
  ASSERT_EQ(model.A.rows(), 10);
  for (double f : {10.0, 300.0, 5500.0, 6500.0, 7860.0, 15000.0, 20000.0}) {
    const std::complex<double> s(0.0, 2 * std::numbers::pi * f);
    const Eigen::MatrixXcd M = s * Eigen::MatrixXcd::Identity(10, 10) - model.A.cast<std::complex<double>>();
    const std::complex<double> h =
        (model.C.cast<std::complex<double>>() * M.fullPivLu().solve(model.B.cast<std::complex<double>>()))(0);
    const std::complex<double> expected = identified_response(p, f);
    EXPECT_NEAR(std::abs(h / expected - 1.0), 0.0, 1e-9) << f << " Hz";
  }
  // Every mode has unit DC gain, so a constant x shows up unchanged at the head.
  EXPECT_NEAR(std::abs(mode_chain_response(p, 1e-3)), 1.0, 1e-9);
}

TEST(LinearModel, DiscretizationOfTheDoubleIntegratorIsExact) {
  PlantParams p = load_preset("hdd");
  p.modes.enabled = false;
  const ContinuousModel model = continuous_model(p, 0.0);
  const double dt = 1e-4;
  const double inverse_m = p.rigid.inverse_mass_um_per_V_s2;
  const DiscreteModel d = discretize(model, dt);
  EXPECT_NEAR(d.Phi(0, 0), 1.0, 1e-14);
  EXPECT_NEAR(d.Phi(0, 1), dt, 1e-18);
  EXPECT_NEAR(d.Phi(1, 1), 1.0, 1e-14);
  EXPECT_NEAR(d.Gamma(0) / (dt * dt / 2 * inverse_m), 1.0, 1e-12);
  EXPECT_NEAR(d.Gamma(1) / (dt * inverse_m), 1.0, 1e-12);
  // A ramp input g = g_mid + slope (t/dt - 1/2): x gains -slope dt^2 / (12 m), v nothing.
  EXPECT_NEAR(d.Gamma_slope(0) / (-dt * dt / 12 * inverse_m), 1.0, 1e-10);
  EXPECT_NEAR(d.Gamma_slope(1) / (dt * inverse_m), 0.0, 1e-10);
}

}  // namespace
}  // namespace hddservo::sim

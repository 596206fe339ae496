// The scaled 32-bit weights of the adaptive NN law (control/nn_weights.hpp, adaptive_nn.hpp):
// the shared leakage scale, its inverse, the halving, the increments and the saturation, each
// against the real-valued law W^ <- (1 - a) W^ + T gamma |r| S.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "app/loop_config.hpp"
#include "control/adaptive_nn.hpp"
#include "params/param_table.hpp"

namespace {
using namespace hddservo;
using control::AdaptiveNnController;
using params::ParamId;

// gamma and sigma_w are rounded to their parameter formats (Q24, Q8) and given back as stored.
app::LoopConfig config_with(double& gamma, double& sigma_w) {
  auto set = params::default_params();
  set.set<ParamId::controller>(2);
  set.set<ParamId::nn_gamma>(static_cast<std::int32_t>(std::lround(std::ldexp(gamma, 24))));
  set.set<ParamId::nn_sigma_w>(static_cast<std::int32_t>(std::lround(std::ldexp(sigma_w, 8))));
  gamma = std::ldexp(set.get<ParamId::nn_gamma>(), -24);
  sigma_w = std::ldexp(set.get<ParamId::nn_sigma_w>(), -8);
  app::LoopConfig cfg;
  const params::SetCheck check = app::derive_loop_config(set, cfg);
  EXPECT_EQ(check.status, params::ParamStatus::ok) << params::kParamTable[check.bad_index].name;
  return cfg;
}

double weight_V(const AdaptiveNnController& nn, std::size_t i) {
  return std::ldexp(static_cast<double>(nn.estimates().w_hat(i).raw), -59);
}

// The invariants of the representation after every sample: c in [1/2, 1), 1/c to the nearest LSB.
void expect_scale_invariants(const control::AdaptiveNnEstimates& e) {
  ASSERT_GE(e.w_scale, 1u << 31);
  const double exact = std::ldexp(1.0, 61) / e.w_scale;
  ASSERT_LE(std::abs(e.w_scale_inv - exact), 0.5 + 1e-6)
      << "1/c is not the nearest LSB: c " << e.w_scale << " g " << e.w_scale_inv << " exact " << exact;
}

// A sample at rest on the reference with |r| = 0: only the leakage acts.
control::ControlInput at_rest() { return control::ControlInput{}; }

TEST(NnWeights, LeakageAloneDecaysEveryWeightLikeTheRealLawAndEndsAtExactlyZero) {
  double gamma = 1e-3, sigma_w = 5e4;  // a = 5e-3: a halving every ~139 samples
  const double T = 1e-4;
  const auto cfg = config_with(gamma, sigma_w);
  AdaptiveNnController nn;
  auto& e = nn.estimates();
  const std::int32_t start[] = {control::kWeightMax, 1 << 20, 12345, 7, 1};
  for (std::size_t i = 0; i < 5; ++i) e.w_scaled[i] = start[i];
  double w0[5];
  for (std::size_t i = 0; i < 5; ++i) w0[i] = weight_V(nn, i);
  const double a = T * gamma * sigma_w;
  int halvings = 0;
  for (int k = 1; k <= 2000; ++k) {
    const std::uint32_t before = e.w_scale;
    nn.step(at_rest(), cfg.nn, true);
    expect_scale_invariants(e);
    if (e.w_scale > before) ++halvings;
    // The largest weight follows (1 - a)^k to the rounding of c (2^-31 relative per sample at
    // most) and of V at the halvings (1 LSB = 2^-28 V each).
    const double expected = w0[0] * std::pow(1 - a, k);
    ASSERT_NEAR(weight_V(nn, 0), expected, k * std::ldexp(w0[0], -31) + halvings * std::ldexp(1.0, -28))
        << "sample " << k;
  }
  EXPECT_GE(halvings, 13);  // 2000 a / ln 2 = 14.4
  EXPECT_LE(halvings, 15);
  // A weight of one LSB is gone after its first halving, 7 LSB after three, 12345 after 14: no
  // dead zone (a per-weight leakage rounded to nearest would hold |V| < 1 / (2 a) = 100 LSB).
  EXPECT_EQ(e.w_scaled[4], 0);
  EXPECT_EQ(e.w_scaled[3], 0);
  EXPECT_EQ(e.w_scaled[2], 0);
  EXPECT_EQ(e.w_scaled[1], (1 << 20) >> halvings);
}

TEST(NnWeights, ScaleInverseStaysTheNearestLsbAtTheExtremesOfTheLeakage) {
  // a = 0.99 (several halvings per sample), 0.7 (the paper's printed gamma = 1, sigma_w = 7e3),
  // 0.4999, and a tiny a (8.6e-9).
  for (auto [gamma, sigma_w] :
       {std::pair{1.0, 9900.0}, std::pair{1.0, 7000.0}, std::pair{1.0, 4999.0}, std::pair{1e-3, 8.6e-2}}) {
    const auto cfg = config_with(gamma, sigma_w);
    ASSERT_NE(cfg.nn.weight_decay, 0u);
    AdaptiveNnController nn;
    for (int k = 0; k < 5000; ++k) {
      nn.step(at_rest(), cfg.nn, true);
      expect_scale_invariants(nn.estimates());
    }
  }
}

TEST(NnWeights, LeakageAboveOneHalfHalvesSeveralTimesPerSampleAndStillFollowsTheRealLaw) {
  double gamma = 1.0, sigma_w = 9900;  // a = 0.99: c (1 - a) needs 6-7 doublings per sample
  const auto cfg = config_with(gamma, sigma_w);
  const double a = 1e-4 * gamma * sigma_w;
  AdaptiveNnController nn;
  auto& e = nn.estimates();
  e.w_scaled[0] = control::kWeightMax;
  const double w0 = weight_V(nn, 0);
  for (int k = 1; k <= 3; ++k) {
    nn.step(at_rest(), cfg.nn, true);
    expect_scale_invariants(e);
    EXPECT_NEAR(weight_V(nn, 0), w0 * std::pow(1 - a, k), 1e-6 * w0 * std::pow(1 - a, k) + k * std::ldexp(1.0, -28))
        << k;
  }
  for (int k = 0; k < 10; ++k) nn.step(at_rest(), cfg.nn, true);
  EXPECT_EQ(e.w_scaled[0], 0);  // 2 V (0.01)^13 is far below one LSB
}

TEST(NnWeights, LeakageOfOneOrMorePerSampleIsRejectedAtCommit) {
  auto set = params::default_params();
  set.set<ParamId::nn_gamma>(1 << 24);       // gamma = 1
  set.set<ParamId::nn_sigma_w>(10000 << 8);  // a = 1e-4 * 1 * 1e4 = 1: no contraction
  app::LoopConfig cfg;
  const params::SetCheck check = app::derive_loop_config(set, cfg);
  EXPECT_EQ(check.status, params::ParamStatus::inconsistent);
  EXPECT_EQ(params::kParamTable[check.bad_index].id, ParamId::nn_sigma_w);
}

TEST(NnWeights, OneIncrementMatchesTGammaAbsRTimesTheNodeOutput) {
  const double T = 1e-4;
  double gamma = 1e-3, sigma_w = 5e4;
  const auto cfg = config_with(gamma, sigma_w);
  // Moving at 40 um/s off the reference: r = 40 um/s (lambda e = 0), S from the grid.
  control::ControlInput in;
  in.v = control::Velocity_um_s::from_raw(40 << 14);
  AdaptiveNnController nn;
  nn.step(in, cfg.nn, true);
  const auto S = nn.rbf_outputs(cfg.nn.rbf);
  const double r = 40.0;
  double worst = 0;
  for (int n = 0; n < cfg.nn.rbf.node_count(); ++n) {
    const double s = std::ldexp(S[static_cast<std::size_t>(n)].raw, -30);
    const double expected = T * gamma * r * s;  // from W^ = 0: no leakage term
    const double got = weight_V(nn, static_cast<std::size_t>(n));
    // Q14 Gaussians (2^-15 of S), 17-bit mantissas (2^-16 each), 1 LSB of V (c 2^-28 V).
    worst = std::max(worst, std::abs(got - expected));
    EXPECT_NEAR(got, expected, 4e-5 * T * gamma * r + std::ldexp(1.0, -28)) << "node " << n << " S " << s;
  }
  EXPECT_GT(worst, 0.0);  // the quantisation is there, and bounded
}

TEST(NnWeights, WeightsSaturateAtTheTopOfTheirRangeAndTheDotProductIsExactThere) {
  double gamma = 100, sigma_w = 0;  // no leakage, huge increments: saturates in a few samples
  const auto cfg = config_with(gamma, sigma_w);
  EXPECT_EQ(cfg.nn.weight_decay, 0u);
  control::ControlInput in;
  in.x_d = control::Position_um::from_raw(-(1 << 24));  // e = 1 um
  in.v = control::Velocity_um_s::from_raw(1000 << 14);
  AdaptiveNnController nn;
  for (int k = 0; k < 50; ++k) nn.step(in, cfg.nn, true);
  const auto& e = nn.estimates();
  const auto S = nn.rbf_outputs(cfg.nn.rbf);
  int saturated = 0;
  double ws_expected = 0;
  for (int n = 0; n < cfg.nn.rbf.node_count(); ++n) {
    EXPECT_LE(e.w_scaled[static_cast<std::size_t>(n)], control::kWeightMax);
    EXPECT_GE(e.w_scaled[static_cast<std::size_t>(n)], 0);
    if (e.w_scaled[static_cast<std::size_t>(n)] == control::kWeightMax) ++saturated;
    ws_expected += weight_V(nn, static_cast<std::size_t>(n)) * std::ldexp(S[static_cast<std::size_t>(n)].raw, -30);
  }
  EXPECT_GT(saturated, 0);
  EXPECT_NEAR(std::ldexp(e.w_scale, -32), 0.5, 1e-12);  // no leakage: the scale never moved
  // Frozen: the friction term is (W^ . S + phi^) sw with the weights as they are (the Q14
  // Gaussians of the pass: 2^-15 of S per node).
  nn.step(in, cfg.nn, false);
  const double phi = std::ldexp(static_cast<double>(e.phi_hat.raw), -59);
  const double friction = std::ldexp(nn.signals().friction_term.raw, -27);
  EXPECT_NEAR(friction, ws_expected + phi, 1e-4 * (ws_expected + phi));
}

}  // namespace

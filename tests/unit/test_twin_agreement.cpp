// Fixed point against the double-precision twin, in closed loop on a plain double integrator
// (1/m = 4.0968e7 um/(V s^2), exact ZOH, one-sample computational delay, 16-bit ADC and DAC).
// The fixed-point ServoLoop drives the plant; the twin is fed the very same ADC samples, so any
// difference is the arithmetic's, not a diverged trajectory's.
//
// Must hold, for both controllers and all four paper scenarios:
//  - the command within 1 LSB of the 16-bit DAC (5 V / 32768) of the twin's for >= 99.9% of samples;
//  - every adaptive estimate within 1% of the twin's for t >= 1 s, relative to the twin's peak |value|.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "app/servo_loop.hpp"
#include "params/scenarios.hpp"
#include "double_integrator.hpp"
#include "twin_loop.hpp"

namespace {
using namespace hddservo;
using params::ParamId;
using fixed::operator""_dec;

constexpr double kDacVoltsPerCount = 5.0 / 32768.0;

template <int F, class D>
double real(fixed::Q64<F, D> q) {
  return std::ldexp(static_cast<double>(q.raw), -F);
}

struct Agreement {
  double fraction_within_1lsb = 0;
  double worst_estimate_rel_error = 0;
  std::string worst_estimate;
  double worst_weight_rel_error = 0;      // relative to the peak of max_i |W^_i|
  double worst_weight_own_rel_error = 0;  // relative to each weight's own peak (reported)
  double worst_weight_abs_error_V = 0;
  double rms_error_um = 0;
};

Agreement run(int controller, params::Scenario scenario, double duration_s) {
  auto set = params::default_params();
  params::apply_scenario(set, scenario);
  set.set<ParamId::controller>(controller);
  app::ServoLoop loop;
  EXPECT_EQ(loop.stage(set).status, params::ParamStatus::ok);
  twin::TwinLoop twin(set);
  testing_support::DoubleIntegrator plant;

  const int samples = static_cast<int>(duration_s / testing_support::kT);
  const int settle_from = static_cast<int>(1.0 / testing_support::kT);
  const int nodes = set.get<ParamId::rbf_nx>() * set.get<ParamId::rbf_nv>();
  // Histories of every estimate: [0] sigma, [1] m, [2] phi, [3] c, [4] theta, [5..] W_i.
  constexpr std::size_t kW = 5;
  std::vector<std::vector<double>> fx(kW + nodes), tw(kW + nodes);
  int within = 0;
  double sum_e2 = 0;
  double u_held = 0;
  for (int k = 0; k < samples; ++k) {
    const std::int32_t counts = plant.adc_counts();
    const std::int16_t dac = loop.step(counts);
    const twin::TwinSample t = twin.step(counts);
    const double u_fixed = std::ldexp(static_cast<double>(loop.last().u.raw), -27);
    if (std::abs(u_fixed - t.u_V) <= kDacVoltsPerCount && std::abs(dac - t.dac_counts) <= 1.0) ++within;
    sum_e2 += t.e * t.e;
    if (controller == 2) {
      const auto& e = loop.nn().estimates();
      const auto& w = twin.estimates();
      fx[0].push_back(real(e.sigma_hat));
      tw[0].push_back(w.sigma_hat);
      fx[1].push_back(real(e.m_hat));
      tw[1].push_back(w.m_hat);
      fx[2].push_back(real(e.phi_hat));
      tw[2].push_back(w.phi_hat);
      fx[3].push_back(real(e.c_hat));
      tw[3].push_back(w.c_hat);
      fx[4].push_back(real(e.theta_hat));
      tw[4].push_back(w.theta_hat);
      for (int n = 0; n < nodes; ++n) {
        fx[kW + n].push_back(real(e.w_hat(static_cast<std::size_t>(n))));
        tw[kW + n].push_back(w.w_hat[static_cast<std::size_t>(n)]);
      }
    }
    plant.advance(u_held);  // the command of sample k is applied from the next period on
    u_held = dac * kDacVoltsPerCount;
  }
  Agreement a;
  a.fraction_within_1lsb = static_cast<double>(within) / samples;
  a.rms_error_um = std::sqrt(sum_e2 / samples);
  if (controller == 2) {
    // sigma^, m^, phi^ relative to their own peaks; W^ is one estimate, a vector: every component's
    // error relative to the peak of max_i |W^_i| (the 32-bit weights resolve ~1e-8 V, so a weight
    // that never exceeds 1e-6 V is not resolved to 1% of itself, and does not need to be: it is
    // 1e-2 DAC LSB). The component-wise figure is reported, not asserted.
    double w_peak = 0;
    for (std::size_t i = kW; i < tw.size(); ++i)
      for (double v : tw[i]) w_peak = std::max(w_peak, std::abs(v));
    for (std::size_t i = 0; i < fx.size(); ++i) {
      double peak = 0;
      for (double v : tw[i]) peak = std::max(peak, std::abs(v));
      double worst = 0;
      for (int k = settle_from; k < samples; ++k)
        worst = std::max(worst, std::abs(fx[i][static_cast<std::size_t>(k)] - tw[i][static_cast<std::size_t>(k)]));
      const double own = peak > 0 ? worst / peak : worst;
      const double rel = i < kW ? own : (w_peak > 0 ? worst / w_peak : worst);
      if (i >= kW) a.worst_weight_own_rel_error = std::max(a.worst_weight_own_rel_error, own);
      if (i >= kW) a.worst_weight_abs_error_V = std::max(a.worst_weight_abs_error_V, worst);
      if (std::getenv("TWIN_DIAG"))
        std::printf("  estimate %zu: peak %.3e, worst error %.3e (%.2e of its own peak)\n", i, peak, worst, own);
      if (rel >= a.worst_estimate_rel_error) {
        a.worst_estimate_rel_error = rel;
        a.worst_estimate = i == 0   ? "sigma_hat"
                           : i == 1 ? "m_hat"
                           : i == 2 ? "phi_hat"
                           : i == 3 ? "c_hat"
                           : i == 4 ? "theta_hat"
                                    : "W_hat[" + std::to_string(i - kW) + "]";
      }
      if (i >= kW) a.worst_weight_rel_error = std::max(a.worst_weight_rel_error, rel);
      // phi^ is off by default (k_phi = 0); c^ learns from the reference velocity (psi = 0 on steps);
      // theta^ only while the reference holds still (never on a sine: its turnarounds have ddx_d != 0).
      const bool sine = set.get<ParamId::ref_type>() == 1;
      const bool moves = i == 2 ? set.get<ParamId::nn_k_phi>() != 0 : (i == 3 ? sine : (i == 4 ? !sine : true));
      if (moves) {
        EXPECT_GT(peak, 0.0) << "estimate " << i << " never moved: adaptation stalled";
      }
    }
  }
  return a;
}

class TwinAgreement : public ::testing::TestWithParam<std::tuple<int, params::Scenario>> {};

TEST_P(TwinAgreement, CommandWithinOneDacLsbAndEstimatesWithinOnePercent) {
  const auto [controller, scenario] = GetParam();
  const Agreement a = run(controller, scenario, 1.5);
  RecordProperty("fraction_within_1lsb", std::to_string(a.fraction_within_1lsb));
  RecordProperty("worst_estimate_rel_error", std::to_string(a.worst_estimate_rel_error));
  std::printf("controller %d %-8s: %.5f%% of samples within 1 DAC LSB, worst estimate %s %.2e, rms e %.4f um",
              controller, std::string(params::scenario_info(scenario).name).c_str(), 100 * a.fraction_within_1lsb,
              a.worst_estimate.c_str(), a.worst_estimate_rel_error, a.rms_error_um);
  if (controller == 2)
    std::printf("; W^ worst %.2e of max|W^|, %.2e V, %.2e of its own peak", a.worst_weight_rel_error,
                a.worst_weight_abs_error_V, a.worst_weight_own_rel_error);
  std::printf("\n");
  EXPECT_GE(a.fraction_within_1lsb, 0.999);
  EXPECT_LE(a.worst_estimate_rel_error, 0.01) << a.worst_estimate;
  // The weights' quantisation (Q14 Gaussians, 2^-28 V) gives ~2e-5 here: a tenth of a percent
  // catches a broken leakage scale or increment long before the 1% bound.
  EXPECT_LE(a.worst_weight_rel_error, 1e-3);
}

INSTANTIATE_TEST_SUITE_P(AllScenarios, TwinAgreement,
                         ::testing::Combine(::testing::Values(1, 2),
                                            ::testing::Values(params::Scenario::sine100, params::Scenario::sine200,
                                                              params::Scenario::step0_5, params::Scenario::step5)),
                         [](const auto& test_info) {
                           std::string name = std::string(std::get<0>(test_info.param) == 1 ? "pid_" : "nn_") +
                                              std::string(params::scenario_info(std::get<1>(test_info.param)).name);
                           std::replace(name.begin(), name.end(), '.', '_');
                           return name;
                         });

}  // namespace

namespace {

// phi^ with and without its projection bound (docs/control.md, departure from eq. 17): with the
// bound it reaches nn_phi_max and never exceeds it, in the fixed point and in the twin; without
// (nn_phi_max = 0, the paper's law) the same run takes it above that value, so the bound acts.
double peak_phi_hat(std::int32_t phi_max_raw, double* twin_peak) {
  auto set = params::default_params();
  params::apply_scenario(set, params::Scenario::step5);
  set.set<ParamId::controller>(2);
  set.set<ParamId::nn_phi_max>(phi_max_raw);
  set.set<ParamId::nn_k_phi>(params::kParamTable[params::kIndex<ParamId::nn_k_phi>].max_raw /
                             2);  // ~1e-3 V/um (off by default)
  app::ServoLoop loop;
  EXPECT_EQ(loop.stage(set).status, params::ParamStatus::ok);
  twin::TwinLoop twin(set);
  testing_support::DoubleIntegrator plant;
  double peak = 0, u_held = 0;
  *twin_peak = 0;
  for (int k = 0; k < 5000; ++k) {
    const std::int32_t counts = plant.adc_counts();
    const std::int16_t dac = loop.step(counts);
    twin.step(counts);
    peak = std::max(peak, real(loop.nn().estimates().phi_hat));
    *twin_peak = std::max(*twin_peak, twin.estimates().phi_hat);
    plant.advance(u_held);
    u_held = dac * kDacVoltsPerCount;
  }
  return peak;
}

TEST(PhiHatProjection, ReachesTheBoundAndNeverExceedsItWithoutTheBoundItWouldGoHigher) {
  const std::int32_t bound_raw = fixed::q32_raw(6e-3_dec, 27);  // a bound below the law's free equilibrium
  const double bound = std::ldexp(static_cast<double>(bound_raw), -27);
  double twin_peak = 0;
  const double peak = peak_phi_hat(bound_raw, &twin_peak);
  EXPECT_EQ(peak, bound);  // Q27 << 32 is exact in Q59 and in double
  EXPECT_EQ(twin_peak, bound);
  const double free_peak = peak_phi_hat(0, &twin_peak);  // 0: only the DAC range bounds it
  EXPECT_GT(free_peak, 1.5 * bound);
  EXPECT_NEAR(free_peak, twin_peak, 0.01 * twin_peak);
}

}  // namespace

// The parameter table's invariants, and validation: out-of-range and inconsistent sets are
// refused with a reason code and the parameter named, and nothing is half-applied.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "app/servo_loop.hpp"
#include "params/param_table.hpp"
#include "params/scenarios.hpp"

namespace {
using namespace hddservo;
using params::ParamId;
using params::ParamStatus;

TEST(ParamTable, IdsAndNamesAreUniqueAndDefaultsInRange) {
  std::set<std::uint16_t> ids;
  std::set<std::string_view> names;
  for (const auto& p : params::kParamTable) {
    EXPECT_TRUE(ids.insert(static_cast<std::uint16_t>(p.id)).second) << p.name;
    EXPECT_TRUE(names.insert(p.name).second) << p.name;
    EXPECT_LE(p.min_raw, p.default_raw) << p.name;
    EXPECT_LE(p.default_raw, p.max_raw) << p.name;
    EXPECT_FALSE(p.help.empty()) << p.name;
  }
}

TEST(ParamTable, DefaultsAndEveryScenarioDerive) {
  app::LoopConfig config;
  auto set = params::default_params();
  const params::SetCheck defaults = app::derive_loop_config(set, config);
  ASSERT_EQ(defaults.status, ParamStatus::ok) << params::kParamTable[defaults.bad_index].name;
  for (const auto& s : params::kScenarios) {
    params::apply_scenario(set, s.scenario);
    for (int mode = 0; mode <= 4; ++mode) {
      set.set<ParamId::controller>(mode);
      EXPECT_EQ(app::derive_loop_config(set, config).status, ParamStatus::ok) << s.name;
    }
  }
}

TEST(ParamTable, DefaultsReadBackInUserUnits) {
  const auto set = params::default_params();
  auto value = [&](ParamId id) {
    const auto i = *params::index_of(id);
    return std::ldexp(static_cast<double>(set.raw[i]), -params::kParamTable[i].frac_bits);
  };
  EXPECT_DOUBLE_EQ(value(ParamId::nn_lambda), 1200.0);
  EXPECT_NEAR(value(ParamId::nn_k), 4.4e-5, 4.4e-5 * 1e-6);
  EXPECT_NEAR(value(ParamId::nn_k_m), 7e-16, 7e-16 * 1e-5);
  EXPECT_NEAR(value(ParamId::nn_sigma_m), 1.4e14, 1.4e14 * 1e-6);
  EXPECT_DOUBLE_EQ(value(ParamId::nn_sigma_w), 5e4);
  EXPECT_DOUBLE_EQ(value(ParamId::nn_sigma_phi), 1e3);
  EXPECT_DOUBLE_EQ(value(ParamId::nn_boundary_layer), 40.0);
  EXPECT_EQ(value(ParamId::nn_phi_max), 0.0);  // the DAC range (docs/control.md)
  EXPECT_EQ(value(ParamId::nn_k_phi), 0.0);
  EXPECT_NEAR(value(ParamId::nn_k_c), 3e-4, 3e-4 * 1e-6);
  EXPECT_DOUBLE_EQ(value(ParamId::nn_coulomb_layer), 50.0);
  EXPECT_NEAR(value(ParamId::nn_k_theta), 0.08, 0.08 * 1e-6);
  EXPECT_DOUBLE_EQ(value(ParamId::nn_theta_gate), 700.0);
}

TEST(ServoLoopParams, OutOfRangeIsRejectedAndActiveSetUnchanged) {
  app::ServoLoop loop;
  const auto before = loop.params();
  auto set = before;
  const auto i = *params::index_of(ParamId::nn_lambda);
  set.raw[i] = params::kParamTable[i].max_raw + 1;
  const params::SetCheck check = loop.stage(set);
  EXPECT_EQ(check.status, ParamStatus::out_of_range);
  EXPECT_EQ(check.bad_index, i);
  EXPECT_FALSE(loop.commit_pending());
  loop.step(0);
  EXPECT_EQ(loop.params(), before);
  EXPECT_EQ(loop.generation(), 0u);
}

TEST(ServoLoopParams, InconsistentSetsNameTheParameter) {
  app::ServoLoop loop;
  {
    auto set = loop.params();               // leakage T gamma sigma_w >= 1 would not contract
    set.set<ParamId::nn_gamma>(100 << 24);  // T gamma sigma_w = 1e-4 * 100 * 7000 = 70
    set.set<ParamId::nn_sigma_w>(7000 << 8);
    const params::SetCheck check = loop.stage(set);
    EXPECT_EQ(check.status, ParamStatus::inconsistent);
    EXPECT_EQ(params::kParamTable[check.bad_index].id, ParamId::nn_sigma_w);
  }
  {
    auto set = loop.params();  // empty x span for a 5-node axis
    set.set<ParamId::rbf_x_max>(set.get<ParamId::rbf_x_min>());
    const params::SetCheck check = loop.stage(set);
    EXPECT_EQ(check.status, ParamStatus::inconsistent);
    EXPECT_EQ(params::kParamTable[check.bad_index].id, ParamId::rbf_x_max);
  }
  {
    auto set = loop.params();  // 50 um at 9999 Hz: acceleration beyond the Q2 range
    set.set<ParamId::ref_amplitude>(50 << 24);
    set.set<ParamId::ref_freq>(9999 << 16);
    const params::SetCheck check = loop.stage(set);
    EXPECT_EQ(check.status, ParamStatus::inconsistent);
    EXPECT_EQ(params::kParamTable[check.bad_index].id, ParamId::ref_freq);
  }
  EXPECT_FALSE(loop.commit_pending());
  EXPECT_EQ(loop.params(), params::default_params());
}

TEST(ServoLoopParams, CommitLandsOnTheNextSampleBoundary) {
  app::ServoLoop loop;
  for (int k = 0; k < 5; ++k) loop.step(0);
  auto set = loop.params();
  set.set<ParamId::controller>(1);
  ASSERT_EQ(loop.stage(set).status, ParamStatus::ok);
  EXPECT_TRUE(loop.commit_pending());
  EXPECT_EQ(loop.last().generation, 0u);
  // A second stage before the swap is refused: the published set is never overwritten mid-flight.
  EXPECT_EQ(loop.stage(params::default_params()).status, ParamStatus::wrong_state);
  loop.step(0);
  EXPECT_FALSE(loop.commit_pending());
  EXPECT_EQ(loop.last().generation, 1u);
  EXPECT_EQ(loop.last().mode, app::ControllerMode::pid);
  EXPECT_EQ(loop.last().index, 5u);
  EXPECT_EQ(loop.params(), set);
}

}  // namespace

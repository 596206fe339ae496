// ServoLoop at the edges: ADC rails, DAC saturation, controller off.
#include <gtest/gtest.h>

#include <cmath>

#include "app/servo_loop.hpp"
#include "params/scenarios.hpp"

namespace {
using namespace hddservo;
using params::ParamId;

void configure(app::ServoLoop& loop, int controller, params::Scenario scenario) {
  auto set = params::default_params();
  params::apply_scenario(set, scenario);
  set.set<ParamId::controller>(controller);
  ASSERT_EQ(loop.stage(set).status, params::ParamStatus::ok);
}

TEST(ServoLoop, FullScaleAndOverRangeAdcSaturateNeverWrap) {
  for (int controller : {1, 2}) {
    app::ServoLoop loop;
    configure(loop, controller, params::Scenario::sine200);
    loop.step(0);
    EXPECT_EQ(loop.last().faults, app::kFaultNone);
    // Far above the rail: x saturates at +80 um (8 um/V * 10 V), the command pushes down, hard.
    for (std::int32_t counts : {32767, 40000, 1 << 30, INT32_MAX}) {
      const std::int16_t dac = loop.step(counts);
      EXPECT_NEAR(std::ldexp(loop.last().x.raw, -24), 80.0 * 32767 / 32768, 1e-6) << counts;
      EXPECT_LT(dac, 0) << counts;
      EXPECT_TRUE(loop.last().faults & app::kFaultAdcOverRange);
    }
    for (std::int32_t counts : {-32768, -40000, INT32_MIN}) {
      const std::int16_t dac = loop.step(counts);
      EXPECT_DOUBLE_EQ(std::ldexp(loop.last().x.raw, -24), -80.0) << counts;
      EXPECT_GT(dac, 0) << counts;
    }
    // The fault stays latched until cleared.
    loop.step(0);
    EXPECT_TRUE(loop.last().faults & app::kFaultAdcOverRange);
    loop.clear_faults();
    loop.step(0);
    EXPECT_EQ(loop.last().faults, app::kFaultNone);
  }
}

TEST(ServoLoop, CommandSaturatesAtTheDacRange) {
  app::ServoLoop loop;
  configure(loop, 1, params::Scenario::step5);
  loop.step(0);  // takes the configured set
  auto set = loop.params();
  set.set<ParamId::pid_kp>(1 << 28);  // 1 V/um: 55 um of error asks for 55 V
  ASSERT_EQ(loop.stage(set).status, params::ParamStatus::ok);
  // Held at +60 um: the command sits on the negative rail, sample after sample, never wraps.
  for (int k = 0; k < 50; ++k) {
    EXPECT_EQ(loop.step(24576), -32767) << k;  // u saturates at -full scale * 32767/32768
    EXPECT_EQ(loop.last().u, -loop.active_config().pid.u_max);
  }
  for (int k = 0; k < 50; ++k) EXPECT_EQ(loop.step(-24576), 32767) << k;
  // Saturated and the error pushing further: the anti-windup holds the integrator.
  EXPECT_TRUE(loop.pid().signals().integrator_held);
}

TEST(ServoLoop, OffGivesZeroCurrent) {
  app::ServoLoop loop;
  configure(loop, 0, params::Scenario::sine100);
  for (std::int32_t counts : {0, 1000, -32768, 32767}) EXPECT_EQ(loop.step(counts), 0);
}

TEST(ServoLoop, ModeChangeResetsTheIncomingController) {
  app::ServoLoop loop;
  configure(loop, 2, params::Scenario::sine200);
  for (int k = 0; k < 200; ++k) loop.step(100);
  // m^ moves from the first sample (ddx_r r != 0); phi^ is off by default (k_phi = 0).
  const auto m_after_200 = std::abs(static_cast<double>(loop.nn().estimates().m_hat.raw));
  EXPECT_GT(m_after_200, 0);
  auto set = loop.params();
  set.set<ParamId::controller>(1);
  ASSERT_EQ(loop.stage(set).status, params::ParamStatus::ok);
  loop.step(100);
  set.set<ParamId::controller>(2);
  ASSERT_EQ(loop.stage(set).status, params::ParamStatus::ok);
  loop.step(100);
  // One NN sample after the reset: m^ holds a single increment (not the 200 before), the Coulomb
  // level and the integral action start again from zero (one step of each at most).
  const auto& est = loop.nn().estimates();
  const auto m_one = std::abs(static_cast<double>(est.m_hat.raw));
  EXPECT_GT(m_one, 0);
  EXPECT_NE(m_one, m_after_200);
  EXPECT_EQ(est.phi_hat.raw, 0);
}

}  // namespace

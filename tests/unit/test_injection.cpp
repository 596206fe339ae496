// The loop's injection point (app/injection.hpp, docs/frf.md): bit-exact when off, the sine and
// PRBS generators, the refusals and the stops.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <set>
#include <vector>

#include "app/servo_loop.hpp"
#include "params/scenarios.hpp"

namespace {
using namespace hddservo;
using params::ParamId;
using params::ParamStatus;

params::ParamSet pid_set() {
  auto set = params::default_params();
  params::apply_scenario(set, params::Scenario::sine200);
  set.set<ParamId::controller>(1);
  return set;
}

std::int32_t volts_raw(double v) { return static_cast<std::int32_t>(std::llround(std::ldexp(v, 27))); }
std::int32_t hz_raw(double f) { return static_cast<std::int32_t>(std::llround(std::ldexp(f, 16))); }

// A deterministic input: a slow ramp of ADC counts with some wiggle.
std::int32_t counts_at(int k) { return static_cast<std::int32_t>(200 * std::sin(k * 0.013) + (k % 7) - 3); }

TEST(Injection, OffRunsBitExactlyAsWithoutTheInjectionParameters) {
  // The same set, with the injection parameters at values other than the defaults but kind off.
  auto plain = pid_set();
  auto other = plain;
  other.set<ParamId::inject_amplitude>(volts_raw(1.0));
  other.set<ParamId::inject_freq>(hz_raw(321));
  other.set<ParamId::inject_duration>(hz_raw(1));
  app::ServoLoop a, b;
  ASSERT_EQ(a.stage(plain).status, ParamStatus::ok);
  ASSERT_EQ(b.stage(other).status, ParamStatus::ok);
  for (int k = 0; k < 3000; ++k) {
    ASSERT_EQ(a.step(counts_at(k)), b.step(counts_at(k))) << k;
    ASSERT_EQ(b.last().d.raw, 0);
    ASSERT_EQ(a.last().u, b.last().u);
  }
  EXPECT_EQ(b.injection_state(), app::InjectionState::idle);
}

TEST(Injection, SineIsAddedToTheCommandAndRecorded) {
  auto base = pid_set();
  auto set = base;
  set.set<ParamId::inject_kind>(1);
  set.set<ParamId::inject_amplitude>(volts_raw(0.1));
  set.set<ParamId::inject_freq>(hz_raw(250));
  app::ServoLoop plain, loop;
  ASSERT_EQ(plain.stage(base).status, ParamStatus::ok);
  ASSERT_EQ(loop.stage(set).status, ParamStatus::ok);
  // Open loop on identical inputs: the controller's part c is the same in both, so u - d is too.
  for (int k = 0; k < 400; ++k) {
    plain.step(counts_at(k));
    loop.step(counts_at(k));
    const double d = std::ldexp(loop.last().d.raw, -27);
    EXPECT_NEAR(d, 0.1 * std::sin(2 * std::numbers::pi * 250 * k * 1e-4), 2e-7) << k;
    EXPECT_EQ(loop.last().u.raw - loop.last().d.raw, plain.last().u.raw) << k;
  }
  EXPECT_EQ(loop.injection_state(), app::InjectionState::running);
  // A commit without injection ends the run: d = 0 at once.
  ASSERT_EQ(loop.stage(base).status, ParamStatus::ok);
  loop.step(0);
  EXPECT_EQ(loop.last().d.raw, 0);
  EXPECT_EQ(loop.injection_state(), app::InjectionState::idle);
}

TEST(Injection, PrbsIsTwoLevelWithAFullPeriod) {
  auto set = pid_set();
  set.set<ParamId::inject_kind>(2);
  set.set<ParamId::inject_amplitude>(volts_raw(0.05));
  set.set<ParamId::inject_prbs_hold>(1);
  app::ServoLoop loop;
  ASSERT_EQ(loop.stage(set).status, ParamStatus::ok);
  std::vector<std::int32_t> d;
  for (int k = 0; k < 2 * 32767; ++k) {
    loop.step(0);
    d.push_back(loop.last().d.raw);
    ASSERT_TRUE(d.back() == volts_raw(0.05) || d.back() == -volts_raw(0.05)) << k;
  }
  // Maximal length: the sequence repeats after 32767 samples and not after any shorter divisor.
  for (int k = 0; k < 32767; ++k) ASSERT_EQ(d[static_cast<std::size_t>(k)], d[static_cast<std::size_t>(k + 32767)]);
  int highs = 0;
  for (int k = 0; k < 32767; ++k) highs += d[static_cast<std::size_t>(k)] > 0;
  EXPECT_EQ(highs, 16384);  // an m-sequence has 2^(n-1) ones
  for (int p : {7, 31, 151, 4681}) {
    bool same = true;
    for (int k = 0; k < 32767 && same; ++k)
      same = d[static_cast<std::size_t>(k)] == d[static_cast<std::size_t>((k + p) % 32767)];
    EXPECT_FALSE(same) << p;
  }
}

// The chirp: d = A sin(phase) with the phase step growing linearly from f0 to f1 over a period,
// restarting at f0 and phase 0 every period (the same samples each period), and added to u.
TEST(Injection, ChirpSweepsLinearlyAndRepeatsEveryPeriod) {
  auto set = pid_set();
  set.set<ParamId::inject_kind>(3);
  set.set<ParamId::inject_amplitude>(volts_raw(0.2));
  set.set<ParamId::inject_chirp_f0>(hz_raw(100));
  set.set<ParamId::inject_chirp_f1>(hz_raw(2100));
  set.set<ParamId::inject_chirp_period>(1000);
  app::ServoLoop loop;
  ASSERT_EQ(loop.stage(set).status, ParamStatus::ok);
  std::vector<std::int32_t> d;
  double phase = 0;  // turns
  for (int k = 0; k < 3000; ++k) {
    loop.step(counts_at(k));
    d.push_back(loop.last().d.raw);
    const int i = k % 1000;
    if (i == 0) phase = 0;
    // f_i = f0 + (f1 - f0) i / N: the phase is the sum of the earlier steps.
    const double expected = 0.2 * std::sin(2 * std::numbers::pi * phase);
    ASSERT_NEAR(std::ldexp(d.back(), -27), expected, 2e-4) << k;
    phase += (100 + 2000.0 * i / 1000) * 1e-4;
  }
  for (int k = 0; k < 2000; ++k) ASSERT_EQ(d[static_cast<std::size_t>(k)], d[static_cast<std::size_t>(k + 1000)]) << k;
  EXPECT_EQ(loop.injection_state(), app::InjectionState::running);
  // A period out of the table's range is refused at the commit.
  set.set<ParamId::inject_chirp_period>(10);
  EXPECT_EQ(loop.stage(set).status, ParamStatus::out_of_range);
}

TEST(Injection, RefusedWithTheControllerOffOrAnAmplitudeAboveHalfTheDacRange) {
  auto set = pid_set();
  set.set<ParamId::inject_kind>(1);
  set.set<ParamId::controller>(0);
  app::ServoLoop loop;
  const params::SetCheck off = loop.stage(set);
  EXPECT_EQ(off.status, ParamStatus::inconsistent);
  EXPECT_EQ(off.bad_index, params::kIndex<ParamId::inject_kind>);
  set.set<ParamId::controller>(1);
  set.set<ParamId::dac_full_scale>(static_cast<std::int32_t>(std::ldexp(4.0, 24)));  // u_max ~ 4 V
  set.set<ParamId::inject_amplitude>(volts_raw(2.1));
  const params::SetCheck big = loop.stage(set);
  EXPECT_EQ(big.status, ParamStatus::inconsistent);
  EXPECT_EQ(big.bad_index, params::kIndex<ParamId::inject_amplitude>);
  set.set<ParamId::inject_amplitude>(volts_raw(1.9));
  EXPECT_EQ(loop.stage(set).status, ParamStatus::ok);
}

TEST(Injection, RefusedWhileAFaultIsLatchedAndStoppedWhenOneLatches) {
  auto set = pid_set();
  set.set<ParamId::inject_kind>(1);
  app::ServoLoop loop;
  ASSERT_EQ(loop.stage(set).status, ParamStatus::ok);
  for (int k = 0; k < 10; ++k) loop.step(0);
  EXPECT_EQ(loop.injection_state(), app::InjectionState::running);
  loop.step(32767);  // ADC rail: the fault latches, the injection stops on that sample
  EXPECT_EQ(loop.last().d.raw, 0);
  EXPECT_EQ(loop.injection_state(), app::InjectionState::stopped_fault);
  for (int k = 0; k < 10; ++k) {
    loop.step(0);
    EXPECT_EQ(loop.last().d.raw, 0);
  }
  const params::SetCheck refused = loop.stage(set);
  EXPECT_EQ(refused.status, ParamStatus::wrong_state);
  EXPECT_EQ(refused.bad_index, params::kIndex<ParamId::inject_kind>);
  loop.clear_faults();
  loop.step(0);
  EXPECT_EQ(loop.stage(set).status, ParamStatus::ok);
  loop.step(0);
  EXPECT_EQ(loop.injection_state(), app::InjectionState::running);
}

TEST(Injection, StopsOnRequestOnSaturationAndAfterItsDuration) {
  auto set = pid_set();
  set.set<ParamId::inject_kind>(1);
  set.set<ParamId::inject_amplitude>(volts_raw(0.5));
  app::ServoLoop loop;
  loop.stop_injection();  // a request before the run does not count
  ASSERT_EQ(loop.stage(set).status, ParamStatus::ok);
  for (int k = 0; k < 20; ++k) loop.step(0);
  EXPECT_EQ(loop.injection_state(), app::InjectionState::running);
  loop.stop_injection();  // the safe state
  loop.step(0);
  EXPECT_EQ(loop.last().d.raw, 0);
  EXPECT_EQ(loop.injection_state(), app::InjectionState::stopped_request);

  // Near the rail: c + d would leave the DAC range, that sample goes out without d.
  set.set<ParamId::inject_amplitude>(volts_raw(2.4));
  ASSERT_EQ(loop.stage(set).status, ParamStatus::ok);
  bool stopped = false;
  for (int k = 0; k < 2000 && !stopped; ++k) {
    loop.step(-32000);  // 78 um below the reference: the PID's kp e + I reach ~3 V
    const app::SampleRecord& r = loop.last();
    ASSERT_LE(r.u.raw, loop.active_config().u_max.raw);
    stopped = loop.injection_state() == app::InjectionState::stopped_saturation;
    if (stopped) {
      EXPECT_EQ(r.d.raw, 0);
    }
  }
  EXPECT_TRUE(stopped);

  // 10 ms: 100 samples of d, then done.
  set.set<ParamId::inject_amplitude>(volts_raw(0.5));
  set.set<ParamId::inject_duration>(hz_raw(0.01));
  ASSERT_EQ(loop.stage(set).status, ParamStatus::ok);
  int nonzero_until = -1;
  for (int k = 0; k < 300; ++k) {
    loop.step(0);
    if (loop.last().d.raw != 0) nonzero_until = k;
  }
  EXPECT_EQ(nonzero_until, 99);
  EXPECT_EQ(loop.injection_state(), app::InjectionState::done);
}

}  // namespace

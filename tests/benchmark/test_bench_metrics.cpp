// The benchmark's window metrics on synthetic runs with known answers, and one task run twice.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "loop/bench.hpp"
#include "loop/metrics.hpp"
#include "loop/trajectory.hpp"
#include "sim/params.hpp"

namespace hddservo::loop {
namespace {

FirmwareSample sample(double x_d_um, double e_um, double u_V) {
  FirmwareSample f;
  f.record.ref.x_d = control::Position_um::from_raw(static_cast<std::int32_t>(std::llround(std::ldexp(x_d_um, 24))));
  f.record.e = control::Position_um::from_raw(static_cast<std::int32_t>(std::llround(std::ldexp(e_um, 24))));
  f.record.u = control::Volts::from_raw(static_cast<std::int32_t>(std::llround(std::ldexp(u_V, 27))));
  return f;
}

TEST(BenchMetrics, WindowStatisticsOfAKnownSignal) {
  // 2 s: the first second is a large transient, the window (last 1 s) a 30 nm offset plus a
  // 40 nm amplitude 120 Hz sine (sigma = 40/sqrt 2 nm) and a 1 mV command at 4 kHz + 10 mV at 100 Hz.
  std::vector<FirmwareSample> run;
  for (int k = 0; k < 20000; ++k) {
    const double t = k * 1e-4;
    const double e = k < 10000 ? 1.0 : 0.030 + 0.040 * std::sin(2 * std::numbers::pi * 120 * t);
    const double u =
        0.001 * std::sin(2 * std::numbers::pi * 4000 * t + 0.3) + 0.010 * std::sin(2 * std::numbers::pi * 100 * t);
    run.push_back(sample(0, e, u));
  }
  WindowOptions o;
  o.window_s = 1.0;
  const WindowMetrics m = compute_window_metrics(run, o);
  EXPECT_NEAR(m.window_s, 1.0, 1e-12);
  EXPECT_NEAR(m.mean_error_nm, 30.0, 0.05);
  EXPECT_NEAR(m.pes_3sigma_nm, 3 * 40 / std::sqrt(2.0), 0.05);
  EXPECT_NEAR(m.pes_3sigma_pct_track, 100 * m.pes_3sigma_nm / 170.0, 1e-9);
  EXPECT_NEAR(m.rms_error_um, std::sqrt(0.03 * 0.03 + 0.04 * 0.04 / 2), 1e-5);
  EXPECT_NEAR(m.peak_error_um, 0.070, 1e-4);
  EXPECT_NEAR(m.transient_rms_error_um, 1.0, 1e-6);  // t in [0.5, 1) s is the transient here
  EXPECT_NEAR(m.rms_command_mV, std::sqrt((1.0 + 100.0) / 2), 0.01);
  // Above 3 kHz only the 4 kHz line: 1/sqrt 2 mV RMS (Hann leakage of the 100 Hz line is far below).
  EXPECT_NEAR(m.command_hf_rms_mV, 1 / std::sqrt(2.0), 0.01);
  EXPECT_EQ(m.steps, 0);
}

TEST(BenchMetrics, StepsSettlingOvershootAndStaticOffset) {
  // Four 10 ms levels of +-1 um; the error decays from the step to a 20 nm offset in 2 ms after
  // a 50 nm overshoot, except the third level, which never enters the +-30 nm band.
  std::vector<FirmwareSample> run;
  for (int k = 0; k < 400; ++k) {
    const int level = k / 100, j = k % 100;
    const double target = level % 2 ? 1.0 : 0.0;
    double e = 0;
    if (level == 0)
      e = 0.0;
    else if (level == 2)
      e = 0.5;
    else
      e = j < 10 ? (level % 2 ? -1.0 : 1.0) : (j < 20 ? 0.050 * (level % 2 ? 1 : -1) : 0.020);
    run.push_back(sample(target, e, 0));
  }
  WindowOptions o;
  o.window_s = 1.0;
  o.settle_band_um = 0.030;
  o.level_tail_s = 0.002;
  const WindowMetrics m = compute_window_metrics(run, o);
  ASSERT_EQ(m.steps, 3);  // edges at 100, 200, 300
  EXPECT_EQ(m.steps_not_settled, 1);
  EXPECT_NEAR(m.settling_ms_worst, 10.0, 1e-9);  // the unsettled level counts as its length
  EXPECT_NEAR(m.settling_ms_mean, (2.0 + 10.0 + 2.0) / 3, 1e-9);
  EXPECT_NEAR(m.overshoot_nm_worst, 50.0, 1e-3);
  EXPECT_NEAR(m.overshoot_pct_worst, 5.0, 1e-4);
  EXPECT_NEAR(m.static_offset_nm_worst, 500.0, 1e-3);
  EXPECT_NEAR(m.static_offset_nm_mean, (20.0 + 500.0 + 20.0) / 3, 1e-3);
}

TEST(BenchCase, RunHashIsTheTrajectory) {
  // The campaign's per-task result hash (hddsim bench-case --run-hash): equal for the same run,
  // different when one sample's one value differs by one LSB, or for another seed.
  const sim::PlantParams hdd = sim::load_preset("hdd");
  BenchCase c;
  c.controller = "nn";
  c.scenario = "sine200";
  c.duration_s = 0.05;
  c.window_s = 0.02;
  c.seed = 1;
  std::vector<FirmwareSample> a, b;
  run_bench_case(hdd, c, &a);
  run_bench_case(hdd, c, &b);
  ASSERT_EQ(a.size(), 500u);
  EXPECT_EQ(firmware_trace_hash(a), firmware_trace_hash(b));
  b[250].record.u.raw += 1;
  EXPECT_NE(firmware_trace_hash(a), firmware_trace_hash(b));
  b = a;
  b[499].m_hat = std::nextafter(b[499].m_hat, 1.0);
  EXPECT_NE(firmware_trace_hash(a), firmware_trace_hash(b));
  c.seed = 2;
  run_bench_case(hdd, c, &b);
  EXPECT_NE(firmware_trace_hash(a), firmware_trace_hash(b));
}

TEST(BenchCase, OneTaskIsReproducibleAndSeedsChangeIt) {
  const sim::PlantParams hdd = sim::load_preset("hdd");
  BenchCase c;
  c.controller = "pid";
  c.scenario = "track";
  c.duration_s = 0.3;
  c.window_s = 0.2;
  c.seed = 3;
  const std::string a = bench_csv_row(run_bench_case(hdd, c));
  const std::string b = bench_csv_row(run_bench_case(hdd, c));
  EXPECT_EQ(a, b);
  c.seed = 4;
  EXPECT_NE(a, bench_csv_row(run_bench_case(hdd, c)));
  c.drive = 5;
  c.population_size = 10;
  const WindowMetrics d = run_bench_case(hdd, c);
  EXPECT_GT(d.pes_3sigma_nm, 0);
  c.scenario = "nope";
  EXPECT_THROW(run_bench_case(hdd, c), std::invalid_argument);
  c.scenario = "track";
  c.drive = 11;
  EXPECT_THROW(run_bench_case(hdd, c), std::invalid_argument);
}

}  // namespace
}  // namespace hddservo::loop

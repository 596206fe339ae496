// The adaptive NN law's friction learning on the simulated drive (deterministic: seeded
// disturbances), issue 11: no static offset after the paper's steps on the nominal drive, a
// friction change mid-run tracked, every estimate bounded on drive variants. The nominal drive is
// the hdd preset in the LDV view (no runout: the paper's cut-open drive; force disturbance and LDV
// noise on), as in docs/control.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "loop/bench.hpp"
#include "loop/metrics.hpp"
#include "loop/trajectory.hpp"
#include "params/scenarios.hpp"
#include "sim/params.hpp"
#include "sim/population.hpp"

namespace hddservo {
namespace {

sim::PlantParams nominal_drive() {
  sim::PlantParams p = sim::load_preset("hdd");
  p.runout.enabled = false;
  return p;
}

std::vector<loop::FirmwareSample> run(const sim::PlantParams& plant, params::Scenario scenario, double duration_s) {
  auto set = params::default_params();
  params::apply_scenario(set, scenario);
  set.set<params::ParamId::controller>(2);
  const auto samples = static_cast<std::uint32_t>(std::lround(duration_s * 1e4));
  return loop::run_in_process(plant, set, samples, true, loop::Recording{false, true}).firmware;
}

double rms_error_um(const std::vector<loop::FirmwareSample>& r, double from_s, double to_s) {
  double sum = 0;
  int n = 0;
  for (auto k = static_cast<std::size_t>(from_s * 1e4); k < static_cast<std::size_t>(to_s * 1e4) && k < r.size();
       ++k, ++n) {
    const double e = std::ldexp(static_cast<double>(r[k].record.e.raw), -24);
    sum += e * e;
  }
  return std::sqrt(sum / n);
}

TEST(FrictionLearning, StepsOnTheNominalDriveEndWithinTenNanometres) {
  for (const auto scenario : {params::Scenario::step0_5, params::Scenario::step5}) {
    const auto r = run(nominal_drive(), scenario, 1.5);
    loop::MetricOptions o;
    o.transient_s = 0.5;
    o.settle_band = 0.02;
    const loop::Metrics m = loop::compute_metrics(r, o);
    const std::string name(params::scenario_info(scenario).name);
    std::printf(
        "%s: static offset %.1f nm mean, %.1f nm worst; overshoot %.2f%% mean; 2%% settling %.2f ms mean, %d of %d not "
        "settled\n",
        name.c_str(), 1e3 * m.static_offset_um_mean, 1e3 * m.static_offset_um_worst, m.overshoot_pct_mean,
        m.settling_ms_mean, m.steps_not_settled, m.steps);
    ASSERT_EQ(m.steps, 100) << name;
    // The worst of the 100 levels: session 6's law 9.5 nm (step5), session 7's 10.7 nm (its wider
    // theta^ gate; docs/control.md lists it among the lines lost): bounded at 11 nm.
    EXPECT_LE(m.static_offset_um_worst, name == "step5" ? 0.011 : 0.010) << name;
    // Before the integral action (the law of 33b8eb2): 39 / 75 nm mean.
    EXPECT_LE(m.static_offset_um_mean, 0.006) << name;
  }
}

TEST(FrictionLearning, FrictionDoubledMidRunIsTrackedWithinHalfASecond) {
  sim::PlantParams plant = nominal_drive();
  plant.friction.change_at_s = 1.0;
  plant.friction.change_factor = 2.0;
  const auto r = run(plant, params::Scenario::sine200, 2.5);
  const auto c_at = [&](double t) { return r[static_cast<std::size_t>(t * 1e4)].c_hat; };
  const double before = rms_error_um(r, 0.5, 1.0), after = rms_error_um(r, 1.5, 2.5);
  std::printf("RMS error %.4f um before, %.4f um 0.5-1.5 s after; c_hat %.2f mV at 1 s, %.2f at 1.5 s, %.2f at 2.5 s\n",
              before, after, 1e3 * c_at(0.999), 1e3 * c_at(1.5), 1e3 * c_at(2.499));
  // The error back within its former band 0.5 s after the change (at most 15 % above it) ...
  EXPECT_LE(after, 1.15 * before);
  // ... and the learned Coulomb level at the new one: up by more than half, and within 15 % of
  // where it is a second later (measured: 4.3 -> 8.0 mV at 1.5 s, 8.9 mV at 2.5 s, a slow creep).
  EXPECT_GE(c_at(1.5), 1.5 * c_at(0.999));
  EXPECT_NEAR(c_at(1.5), c_at(2.499), 0.15 * c_at(2.499));
}

// The benchmark's cases (docs/benchmark.md), as hddsim bench-case runs them: the hdd preset, the
// scenario's disturbance setting and driver range.
loop::WindowMetrics bench(const std::string& scenario, int drive, double duration_s, double window_s) {
  loop::BenchCase c;
  c.scenario = scenario;
  c.drive = drive;
  c.seed = drive == 0 ? 1 : static_cast<std::uint64_t>(drive);
  c.duration_s = duration_s;
  c.window_s = window_s;
  return loop::run_bench_case(sim::load_preset("hdd"), c, nullptr);
}

// Seek mode (session 7): 25 um seeks with the driver at +-0.5 V (50 ms levels, LDV view) all
// settle within +-17 nm, overshooting by less than that band. Session 6's law (no seek mode):
// 199 of 199 unsettled, 0.9 um overshoot, the DAC saturated throughout.
TEST(FrictionLearning, SaturatingSeeksSettleOnTheNominalDrive) {
  const loop::WindowMetrics m = bench("seek25", 0, 1.0, 0.8);
  std::printf("seek25: %d of %d not settled, settling %.2f ms mean, overshoot %.1f nm worst, %.1f %% saturated\n",
              m.steps_not_settled, m.steps, m.settling_ms_mean, m.overshoot_nm_worst, m.saturated_pct);
  ASSERT_GE(m.steps, 15);
  EXPECT_EQ(m.steps_not_settled, 0);
  EXPECT_LE(m.settling_ms_mean, 15.0);  // measured 9.1 ms (benchmark, 5 seeds)
  EXPECT_LE(m.overshoot_nm_worst, 17.0 + 3.0);
}

// No overshoot on the 0.5 um steps (session 8): the head's true position (the plant's, without
// the LDV noise, whose single-sample peaks of ~16 nm the firmware's measured error shows in every
// 50 ms level whatever the law) crosses the target by less than the +-15 nm settling band, on
// the long steps of both sizes, while the steps still settle within 5 ms and end within 10 nm.
// Session 7's law (one theta^, gate 1000 um/s): 25 nm on settle0.5 (theta^ wound up on the
// approach); this law 10.4 nm, the hold's own motion (settle5: 11.8 nm, no approach overshoot).
TEST(FrictionLearning, SmallStepsDoNotOvershootOnTheNominalDrive) {
  for (const std::string scenario : {"settle0.5", "settle5"}) {
    const loop::WindowMetrics m = bench(scenario, 0, 2.0, 1.5);
    std::printf(
        "%s: head overshoot %.1f nm worst (measured %.1f nm), settling %.2f ms mean, static offset %.2f nm "
        "worst, %d of %d not settled\n",
        scenario.c_str(), m.head_overshoot_nm_worst, m.overshoot_nm_worst, m.settling_ms_mean, m.static_offset_nm_worst,
        m.steps_not_settled, m.steps);
    ASSERT_GE(m.steps, 25) << scenario;
    EXPECT_LE(m.head_overshoot_nm_worst, 15.0) << scenario;
    EXPECT_LE(m.settling_ms_mean, 5.0) << scenario;
    EXPECT_LE(m.static_offset_nm_worst, 10.0) << scenario;
    EXPECT_EQ(m.steps_not_settled, 0) << scenario;
  }
}

// The held-out population's worst static offset of session 6 (drive 71, settle5: one direction
// stuck 0.35 um short, 192 nm mean, 49 of 99 levels unsettled): the theta^ gate with the head's
// speed opens there (docs/control.md, "Seek mode and the learning gates").
TEST(FrictionLearning, StuckHighFrictionDriveReachesItsTarget) {
  const loop::WindowMetrics m = bench("settle5", 71, 2.0, 1.5);
  std::printf("drive 71 settle5: static offset %.2f nm mean, %.2f worst; %d of %d not settled\n",
              m.static_offset_nm_mean, m.static_offset_nm_worst, m.steps_not_settled, m.steps);
  ASSERT_GE(m.steps, 25);
  EXPECT_LE(m.static_offset_nm_worst, 10.0);
  EXPECT_EQ(m.steps_not_settled, 0);
}

// Every estimate within its bound and not drifting over one run: the second half's peak within
// 25 % of the first half's, plus an absolute floor. The bound of c^ and theta^ is a stated
// multiple of the family's largest static friction (3 x fs of the preset), far inside the law's
// own bound, the DAC range.
void expect_bounded(const std::vector<loop::FirmwareSample>& r, const sim::PlantParams& p, const std::string& name) {
  const double fs_max_V = 3 * nominal_drive().friction.fs_V;  // the family's largest static friction
  const std::size_t half = r.size() / 2;
  const auto peak = [&](auto get, std::size_t from, std::size_t to) {
    double m = 0;
    for (std::size_t k = from; k < to; ++k) m = std::max(m, std::abs(get(r[k])));
    return m;
  };
  const auto check = [&](const char* what, auto get, double floor, double bound) {
    const double first = peak(get, 0, half), second = peak(get, half, r.size());
    EXPECT_LE(second, 1.25 * first + floor)
        << name << ": " << what << " drifts (" << first << " then " << second << ")";
    EXPECT_LE(second, bound) << name << ": " << what;
  };
  check(
      "c_hat", [](const loop::FirmwareSample& f) { return f.c_hat; }, 1e-3, 3 * fs_max_V);
  check(
      "theta_hat", [](const loop::FirmwareSample& f) { return f.theta_hat; }, 1e-3, 3 * fs_max_V);
  check(
      "m_hat", [](const loop::FirmwareSample& f) { return f.m_hat; }, 1e-9, 5 * p.mass_V_s2_per_um());
  // sigma^ leaks at 0.1 /s: still converging over a few s (its floor covers that), bounded far below its Q range.
  check(
      "sigma_hat", [](const loop::FirmwareSample& f) { return f.sigma_hat; }, 5e-6, 1e-4);
  check(
      "|W_hat|", [](const loop::FirmwareSample& f) { return f.w_hat_norm; }, 1e-3, 0.05);
}

// Drive variants of the benchmark's family (friction 0-3x, sigma0 +-30 %, Stribeck velocity
// x1/3-x3, mass +-20 %), the law tuned on the nominal drive, one factor at a time.
TEST(FrictionLearning, EstimatesStayBoundedOnDriveVariants) {
  struct Variant {
    const char* name;
    double friction, sigma0, dxs, mass;
  };
  const Variant variants[] = {{"friction 0", 0, 1, 1, 1},   {"friction 3x", 3, 1, 1, 1},   {"sigma0 0.7", 1, 0.7, 1, 1},
                              {"sigma0 1.3", 1, 1.3, 1, 1}, {"dxs 1/3", 1, 1, 1.0 / 3, 1}, {"dxs 3", 1, 1, 3, 1},
                              {"mass 0.8", 1, 1, 1, 0.8},   {"mass 1.2", 1, 1, 1, 1.2}};
  for (const Variant& v : variants) {
    sim::PlantParams p = nominal_drive();
    p.friction.enabled = v.friction > 0;
    if (v.friction > 0) {
      p.friction.fc_V *= v.friction;
      p.friction.fs_V *= v.friction;
    }
    p.friction.sigma0_V_per_um *= v.sigma0;
    p.friction.dxs_um_s *= v.dxs;
    p.rigid.inverse_mass_um_per_V_s2 /= v.mass;
    for (const auto scenario : {params::Scenario::sine200, params::Scenario::step5})
      expect_bounded(run(p, scenario, 6.0), p,
                     std::string(v.name) + ", " + std::string(params::scenario_info(scenario).name));
  }
}

// The benchmark's held-out population (sim/population.hpp, seed 1, 100 drives): the drives at the
// corners of the family, all factors drawn together (the three with the most friction, the one
// with the least, the lightest and heaviest, the slowest and fastest Stribeck velocity).
std::vector<sim::DriveVariant> corner_drives() {
  const auto population = sim::drive_population(1, 100);
  std::vector<sim::DriveVariant> by_friction = population;
  std::sort(by_friction.begin(), by_friction.end(),
            [](const auto& a, const auto& b) { return a.friction > b.friction; });
  const auto by = [&](auto key) {
    return *std::min_element(population.begin(), population.end(),
                             [&](const auto& a, const auto& b) { return key(a) < key(b); });
  };
  std::vector<sim::DriveVariant> corners = {by_friction[0],
                                            by_friction[1],
                                            by_friction[2],
                                            by_friction.back(),
                                            by([](const auto& d) { return d.mass; }),
                                            by([](const auto& d) { return -d.mass; }),
                                            by([](const auto& d) { return d.stribeck; }),
                                            by([](const auto& d) { return -d.stribeck; })};
  return corners;
}

void expect_corners_bounded(double duration_s) {
  const auto corners = corner_drives();
  ASSERT_GT(corners[0].friction, 2.9);  // the family's extreme is in the set
  for (const sim::DriveVariant& d : corners) {
    const sim::PlantParams p = sim::make_drive(nominal_drive(), d);
    for (const auto scenario : {params::Scenario::sine200, params::Scenario::step5}) {
      char name[160];
      std::snprintf(name, sizeof name, "population drive %d (friction %.2f, mass %.2f, dxs %.2f), %s", d.index,
                    d.friction, d.mass, d.stribeck, std::string(params::scenario_info(scenario).name).c_str());
      expect_bounded(run(p, scenario, duration_s), p, name);
    }
  }
}

TEST(FrictionLearning, EstimatesStayBoundedOnThePopulationsCornerDrives) { expect_corners_bounded(4.0); }

#ifdef HDDSERVO_LEARNING_LONG
// The same over 60 s (issue 11: "every estimate bounded over 60 s runs"): built in release only
// (ctest label long, scripts/test); every population drive over 60 s is scripts/benchmark's
// bounded stage (docs/benchmark.md).
TEST(FrictionLearningLong, EstimatesStayBoundedOver60sOnThePopulationsCornerDrives) { expect_corners_bounded(60.0); }
#endif

}  // namespace
}  // namespace hddservo

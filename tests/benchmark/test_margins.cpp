// Margins of every shipped default on the nominal drive (friction off), from the discrete loop
// model, against the robustness targets of docs/benchmark.md; the model against a simulated
// sine-injection measurement with the fixed-point ServoLoop.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <complex>
#include <numbers>

#include "loop/margins.hpp"
#include "params/param_table.hpp"
#include "sim/params.hpp"

namespace hddservo::loop {
namespace {

params::ParamSet defaults_for(int controller) {
  params::ParamSet set = params::default_params();
  set.set<params::ParamId::controller>(controller);
  return set;
}

void print(const char* name, const Margins& m) {
  std::printf("%-8s stable %d (rho %.6f)  crossover %.1f Hz  PM %.1f deg  GM %.2f dB at %.0f Hz  Ms %.3f at %.0f Hz\n",
              name, m.stable, m.spectral_radius, m.crossover_Hz, m.phase_margin_deg, m.gain_margin_dB, m.gain_margin_Hz,
              m.peak_sensitivity, m.peak_sensitivity_Hz);
}

TEST(Margins, EveryShippedDefaultMeetsTheRobustnessTargetsOnTheNominalDrive) {
  const sim::PlantParams hdd = sim::load_preset("hdd");
  constexpr const char* kNames[] = {"off", "pid", "nn", "pid_ff", "pid_dob"};
  for (int controller : {1, 2, 3, 4}) {
    const Margins m = compute_margins(loop_model(hdd, defaults_for(controller)));
    print(kNames[controller], m);
    EXPECT_TRUE(m.stable) << "controller " << controller;
    EXPECT_LE(m.peak_sensitivity, kRobustnessTargets.max_peak_sensitivity) << "controller " << controller;
    EXPECT_GE(m.gain_margin_dB, kRobustnessTargets.min_gain_margin_dB) << "controller " << controller;
    EXPECT_GE(m.phase_margin_deg, kRobustnessTargets.min_phase_margin_deg) << "controller " << controller;
    EXPECT_TRUE(meets(m));
  }
}

TEST(Margins, ModelAgreesWithSimulatedSineInjection) {
  const sim::PlantParams hdd = sim::load_preset("hdd");
  for (int controller : {1, 2, 4}) {  // pid_ff's linear part is the PID's
    const params::ParamSet set = defaults_for(controller);
    const LoopModel model = loop_model(hdd, set);
    for (double f : {50.0, 300.0, 1000.0, 3000.0}) {
      // Larger at high frequency, where the plant moves the head by a few ADC counts only.
      const InjectionResult r = measure_loop_gain(hdd, set, f, 0.02 * std::max(1.0, (f / 300) * (f / 300)));
      const std::complex<double> L = loop_gain(model, r.f_Hz);
      const double gain_error_dB = 20 * std::log10(std::abs(r.loop_gain) / std::abs(L));
      const double phase_error_deg = std::arg(r.loop_gain / L) * 180 / std::numbers::pi;
      std::printf("controller %d  %6.0f Hz  model |L| %8.4f %7.1f deg  measured %8.4f %7.1f deg\n", controller, r.f_Hz,
                  std::abs(L), std::arg(L) * 180 / std::numbers::pi, std::abs(r.loop_gain),
                  std::arg(r.loop_gain) * 180 / std::numbers::pi);
      EXPECT_LT(std::abs(gain_error_dB), 0.2) << "controller " << controller << " at " << f << " Hz";
      EXPECT_LT(std::abs(phase_error_deg), 1.5) << "controller " << controller << " at " << f << " Hz";
    }
  }
}

}  // namespace
}  // namespace hddservo::loop

namespace hddservo::loop {
namespace {

// The check can fail: four times the PID's gains (crossover near 900 Hz, where the delay and the
// estimator leave little phase) miss the targets; the NN's in-layer gain is part of its loop.
TEST(Margins, AnAggressiveTuningMissesTheTargets) {
  const sim::PlantParams hdd = sim::load_preset("hdd");
  params::ParamSet set = defaults_for(1);
  set.set<params::ParamId::pid_kp>(4 * set.get<params::ParamId::pid_kp>());
  set.set<params::ParamId::pid_kd>(4 * set.get<params::ParamId::pid_kd>());
  const Margins m = compute_margins(loop_model(hdd, set));
  print("pid x4", m);
  EXPECT_FALSE(meets(m));
  const Margins nominal = compute_margins(loop_model(hdd, defaults_for(2)));
  const Margins in_layer = compute_margins(loop_model(hdd, defaults_for(2), NnOperatingPoint{0, 0, 0.006}));
  print("nn layer", in_layer);
  EXPECT_GT(in_layer.crossover_Hz, nominal.crossover_Hz);
}

}  // namespace
}  // namespace hddservo::loop

// The loop measured by injection (docs/frf.md): the firmware's injection point, the stepped sine
// and the analysis of loop/loop_frf.hpp on the simulated drive with friction off, against the
// analytic discrete loop of margins.hpp (plant with its modes, the computational delay, the
// velocity estimator and the controller).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>

#include "loop/inject_run.hpp"
#include "loop/loop_frf.hpp"
#include "loop/margins.hpp"
#include "params/param_table.hpp"
#include "sim/params.hpp"

namespace hddservo::loop {
namespace {

double db_error(std::complex<double> measured, std::complex<double> model) {
  return 20 * std::log10(std::abs(measured) / std::abs(model));
}
double deg_error(std::complex<double> measured, std::complex<double> model) {
  return std::arg(measured / model) * 180 / std::numbers::pi;
}

constexpr double kChirpAmplitude_V = 0.5;
constexpr int kChirpPeriod = 4096;
constexpr int kChirpPeriods = 16;

struct Sweep {
  std::vector<FrfPoint> points;
  LoopModel model;
};

Sweep sweep(int controller, bool adaptation = true) {
  sim::PlantParams hdd = sim::load_preset("hdd");
  hdd.friction.enabled = false;
  params::ParamSet set = params::default_params();
  set.set<params::ParamId::controller>(controller);
  InjectOptions options;
  options.adaptation = adaptation;
  SimulatedFrf rig(hdd, set, options);
  Sweep s{stepped_sine(log_frequencies(20, 3000, 25), [&](double f) { return rig.measure(f); }), loop_model(hdd, set)};
  return s;
}

void expect_agreement(const Sweep& s, const char* name) {
  int used = 0;
  for (const FrfPoint& p : s.points) {
    const FrfPoint m = model_point(s.model, p.f_Hz);
    std::printf("%s %8.2f Hz coh %.4f  L %+6.3f dB %+6.2f deg  S %+6.3f dB %+6.2f deg  P %+6.3f dB %+6.2f deg\n", name,
                p.f_Hz, p.coherence(), db_error(p.L, m.L), deg_error(p.L, m.L), db_error(p.S, m.S), deg_error(p.S, m.S),
                db_error(p.P, m.P), deg_error(p.P, m.P));
    if (p.coherence() < 0.9) continue;
    ++used;
    EXPECT_LT(std::abs(db_error(p.L, m.L)), 0.5) << name << " L at " << p.f_Hz << " Hz";
    EXPECT_LT(std::abs(deg_error(p.L, m.L)), 3.0) << name << " L at " << p.f_Hz << " Hz";
    EXPECT_LT(std::abs(db_error(p.S, m.S)), 0.5) << name << " S at " << p.f_Hz << " Hz";
    EXPECT_LT(std::abs(deg_error(p.S, m.S)), 3.0) << name << " S at " << p.f_Hz << " Hz";
    EXPECT_LT(std::abs(db_error(p.P, m.P)), 0.5) << name << " P at " << p.f_Hz << " Hz";
    EXPECT_LT(std::abs(deg_error(p.P, m.P)), 3.0) << name << " P at " << p.f_Hz << " Hz";
  }
  // Not vacuous: (nearly) every point is coherent.
  EXPECT_GE(used, static_cast<int>(s.points.size()) - 1) << name;
  const FrfMargins mm = frf_margins(s.points);
  const Margins am = compute_margins(s.model);
  std::printf("%s measured: crossover %.2f Hz PM %.2f deg GM %.2f dB at %.1f Hz Ms %.4f at %.1f Hz\n", name,
              mm.crossover_Hz, mm.phase_margin_deg, mm.gain_margin_dB, mm.gain_margin_Hz, mm.peak_sensitivity,
              mm.peak_sensitivity_Hz);
  std::printf("%s analytic: crossover %.2f Hz PM %.2f deg GM %.2f dB at %.1f Hz Ms %.4f at %.1f Hz\n", name,
              am.crossover_Hz, am.phase_margin_deg, am.gain_margin_dB, am.gain_margin_Hz, am.peak_sensitivity,
              am.peak_sensitivity_Hz);
  EXPECT_NEAR(mm.crossover_Hz, am.crossover_Hz, 0.02 * am.crossover_Hz) << name;
  EXPECT_NEAR(mm.phase_margin_deg, am.phase_margin_deg, 1.0) << name;
  EXPECT_NEAR(mm.gain_margin_dB, am.gain_margin_dB, 0.02 * am.gain_margin_dB) << name;
  EXPECT_NEAR(mm.peak_sensitivity, am.peak_sensitivity, 0.02 * am.peak_sensitivity) << name;
}

TEST(LoopFrf, PidMeasuredByInjectionAgreesWithTheAnalyticLoop) { expect_agreement(sweep(1), "pid"); }

// The adaptive NN law with its estimates frozen at zero: its linear part -k r (margins.hpp).
TEST(LoopFrf, FrozenNnMeasuredByInjectionAgreesWithTheAnalyticLoop) { expect_agreement(sweep(2, false), "nn"); }

// The firmware's chirp (inject_kind 3), a periodic sweep 20 Hz -> 3 kHz, averaged over periods
// (H1 per DFT bin, analyse_periodic): every bin with coherence >= 0.9 agrees with the analytic
// loop, most bins are coherent, and the margins come out as the stepped sine's.
TEST(LoopFrf, ChirpMeasuredByInjectionAgreesWithTheAnalyticLoop) {
  sim::PlantParams hdd = sim::load_preset("hdd");
  hdd.friction.enabled = false;
  params::ParamSet set = params::default_params();
  set.set<params::ParamId::controller>(1);
  InjectOptions options;
  options.amplitude_V = kChirpAmplitude_V;
  SimulatedFrf rig(hdd, set, options);
  const std::vector<FrfPoint> pts = rig.measure_chirp(20, 3000, kChirpPeriod, kChirpPeriods);
  Sweep s{pts, loop_model(hdd, set)};
  int used = 0;
  double worst_db = 0, worst_deg = 0;
  for (const FrfPoint& p : s.points) {
    if (p.coherence() < 0.9) continue;
    ++used;
    const FrfPoint m = model_point(s.model, p.f_Hz);
    for (auto [a, b] : {std::pair{p.L, m.L}, std::pair{p.S, m.S}, std::pair{p.P, m.P}}) {
      worst_db = std::max(worst_db, std::abs(db_error(a, b)));
      worst_deg = std::max(worst_deg, std::abs(deg_error(a, b)));
      EXPECT_LT(std::abs(db_error(a, b)), 0.5) << p.f_Hz << " Hz";
      EXPECT_LT(std::abs(deg_error(a, b)), 3.0) << p.f_Hz << " Hz";
    }
  }
  std::printf("chirp: %d of %zu bins coherent (>= 0.9), worst L, S, P %.3f dB %.2f deg\n", used, s.points.size(),
              worst_db, worst_deg);
  for (std::size_t i = 0; i < s.points.size(); i += s.points.size() / 12) {
    const FrfPoint& p = s.points[i];
    const FrfPoint m = model_point(s.model, p.f_Hz);
    std::printf("chirp %8.2f Hz coh %.4f  L %+6.3f dB %+6.2f deg\n", p.f_Hz, p.coherence(), db_error(p.L, m.L),
                deg_error(p.L, m.L));
  }
  EXPECT_GE(used, static_cast<int>(0.9 * static_cast<double>(s.points.size())));
  const FrfMargins mm = frf_margins(s.points);
  const Margins am = compute_margins(s.model);
  std::printf("chirp measured: crossover %.2f Hz PM %.2f deg GM %.2f dB Ms %.4f\n", mm.crossover_Hz,
              mm.phase_margin_deg, mm.gain_margin_dB, mm.peak_sensitivity);
  EXPECT_NEAR(mm.crossover_Hz, am.crossover_Hz, 0.02 * am.crossover_Hz);
  EXPECT_NEAR(mm.phase_margin_deg, am.phase_margin_deg, 1.0);
  EXPECT_NEAR(mm.gain_margin_dB, am.gain_margin_dB, 0.02 * am.gain_margin_dB);
  EXPECT_NEAR(mm.peak_sensitivity, am.peak_sensitivity, 0.02 * am.peak_sensitivity);
}

// The check can fail: the same measurement against the model of a PID with kp 10 % higher.
TEST(LoopFrf, AMismatchedModelIsDetected) {
  Sweep s = sweep(1);
  sim::PlantParams hdd = sim::load_preset("hdd");
  hdd.friction.enabled = false;
  params::ParamSet other = params::default_params();
  other.set<params::ParamId::controller>(1);
  other.set<params::ParamId::pid_kp>(other.get<params::ParamId::pid_kp>() / 10 * 11);
  s.model = loop_model(hdd, other);
  double worst = 0;
  for (const FrfPoint& p : s.points) worst = std::max(worst, std::abs(db_error(p.L, model_point(s.model, p.f_Hz).L)));
  EXPECT_GT(worst, 0.5);
}

}  // namespace
}  // namespace hddservo::loop

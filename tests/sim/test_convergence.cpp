// Convergence of the friction coupling: halving the substep changes the sampled head position by
// at most 1e-6 of its peak for the paper-like open-loop inputs on the hdd preset (friction on),
// and the observed order is about 2.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <functional>
#include <vector>

#include "sim/plant.hpp"
#include "test_util.hpp"

namespace hddservo::sim {
namespace {

constexpr double kPeriod_s = 1e-4;
constexpr int kSamples = 1000;  // 0.1 s

struct Case {
  const char* name;
  std::function<double(int)> u_V;
};

// Sines giving ~2 um at 50 and 100 Hz (inertial force 4.8 and 19 mV plus friction), and square
// waves u = +-20 mV giving ~0.5 um (250 Hz) and ~5 um (80 Hz) motion with stick, slip, reversal.
std::vector<Case> paper_like_inputs() {
  auto square = [](double frequency_Hz) {
    return [frequency_Hz](int k) {
      const double phase = std::fmod(k * kPeriod_s * frequency_Hz, 1.0);
      return (phase < 0.25 || phase >= 0.75) ? 0.02 : -0.02;
    };
  };
  return {
      {"sine 50 Hz", [](int k) { return 0.0105 * std::sin(2 * std::numbers::pi * 50 * k * kPeriod_s); }},
      {"sine 100 Hz", [](int k) { return 0.025 * std::sin(2 * std::numbers::pi * 100 * k * kPeriod_s); }},
      {"square 0.5 um", square(250.0)},
      {"square 5 um", square(80.0)},
  };
}

std::vector<double> run(const PlantParams& base, double max_substep_s, const Case& input) {
  PlantParams p = base;
  p.numerics.max_substep_s = max_substep_s;
  Plant plant(p, kPeriod_s);
  std::vector<double> y;
  y.reserve(kSamples);
  for (int k = 0; k < kSamples; ++k) {
    plant.advance(input.u_V(k));
    y.push_back(plant.position_um());
  }
  return y;
}

double max_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

double peak(const std::vector<double>& y) {
  double p = 0.0;
  for (double v : y) p = std::max(p, std::abs(v));
  return p;
}

TEST(Convergence, HalvingTheSubstepChangesTheOutputByAtMost1e6OfItsPeak) {
  const PlantParams p = test::quiet_hdd();
  const double dt = p.numerics.max_substep_s;  // the preset's default
  for (const Case& input : paper_like_inputs()) {
    const std::vector<double> coarse = run(p, 2 * dt, input);
    const std::vector<double> base = run(p, dt, input);
    const std::vector<double> fine = run(p, dt / 2, input);
    const double scale = peak(fine);
    const double change = max_difference(base, fine) / scale;
    const double change_coarse = max_difference(coarse, base) / scale;
    const double order = std::log2(change_coarse / change);
    RecordProperty(std::string(input.name) + " change", std::to_string(change));
    RecordProperty(std::string(input.name) + " order", std::to_string(order));
    std::printf("%-14s peak %.3f um, change on halving %.2e (from 2x: %.2e), observed order %.2f\n", input.name, scale,
                change, change_coarse, order);
    EXPECT_GT(scale, 0.3) << input.name << ": the input must move the head";
    EXPECT_LE(change, 1e-6) << input.name;
    EXPECT_GT(order, 1.0) << input.name << ": the scheme must converge";
  }
}

TEST(Convergence, ClassicPresetConvergesToo) {
  const PlantParams p = load_preset("classic");
  const Case sine{"classic Fig. 3 drive",
                  [](int k) { return 0.013 * std::sin(180 * std::numbers::pi * k * kPeriod_s); }};
  const double dt = p.numerics.max_substep_s;
  const std::vector<double> base = run(p, dt, sine);
  const std::vector<double> fine = run(p, dt / 2, sine);
  EXPECT_LE(max_difference(base, fine) / peak(fine), 1e-6);
}

}  // namespace
}  // namespace hddservo::sim

// The benchmark baselines pid_ff and pid_dob (firmware/control/pid_ff.hpp, pid_dob.hpp) in the
// fixed-point ServoLoop: pid_ff without its terms is the PID bit for bit, its feedforward is
// m_nom ddx_d + fc sw, and pid_dob's observer finds a constant force bias on the drive.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "app/servo_loop.hpp"
#include "hostlib/param_file.hpp"
#include "sim/params.hpp"
#include "sim/plant.hpp"
#include "sim/sensor.hpp"

namespace hddservo {
namespace {

params::ParamSet set_from(const std::string& text) {
  return hostlib::parse_param_text(text, "test", params::default_params());
}

std::unique_ptr<app::ServoLoop> staged(const params::ParamSet& set) {
  auto loop = std::make_unique<app::ServoLoop>();
  const params::SetCheck check = loop->stage(set);
  EXPECT_EQ(check.status, params::ParamStatus::ok) << params::kParamTable[check.bad_index].name;
  return loop;
}

// The drive of the twin tests, friction off: head position from the DAC codes, quiet sensor.
struct Drive {
  explicit Drive(double bias_V = 0) : params(quiet()), plant(params), sensor(params), dac(params.dac) {
    plant.set_external_disturbance_V(bias_V);
  }
  static sim::PlantParams quiet() {
    sim::PlantParams p = sim::load_preset("hdd");
    p.friction.enabled = false;
    p.force_disturbance.enabled = false;
    p.runout.enabled = false;
    p.sensor.noise_enabled = false;
    return p;
  }
  std::int16_t counts() { return sensor.sample_counts(plant); }
  void apply(std::int16_t code) {
    plant.advance(dac.volts_from_counts(held));
    held = code;
  }
  sim::PlantParams params;
  sim::Plant plant;
  sim::Sensor sensor;
  sim::Dac dac;
  std::int16_t held = 0;
};

TEST(Baselines, PidFfWithoutItsTermsIsThePidBitForBit) {
  auto pid = staged(set_from("controller = \"pid\"\nref_type = 1\nref_freq = 200\n"));
  auto ff =
      staged(set_from("controller = \"pid_ff\"\nref_type = 1\nref_freq = 200\nnominal_mass = 0\nff_coulomb = 0\n"));
  Drive a, b;
  int moved = 0;
  for (int k = 0; k < 3000; ++k) {
    const std::int16_t ua = pid->step(a.counts()), ub = ff->step(b.counts());
    ASSERT_EQ(ua, ub) << "sample " << k;
    moved += ua != 0;
    a.apply(ua);
    b.apply(ub);
  }
  EXPECT_GT(moved, 2000);
}

TEST(Baselines, PidFfFeedforwardIsMassTimesAccelerationPlusCoulomb) {
  for (const char* signal : {"r", "reference"}) {
    auto loop = staged(set_from(std::string("controller = \"pid_ff\"\nref_type = 1\nref_freq = 200\nff_signal = \"") +
                                signal + "\"\n"));
    Drive d;
    double worst = 0;
    int in_layer = 0;
    for (int k = 0; k < 2000; ++k) {
      const std::int16_t u = loop->step(d.counts());
      d.apply(u);
      const auto& r = loop->last();
      const double ddx_d = std::ldexp(r.ref.ddx_d.raw, -2), dx_d = std::ldexp(r.ref.dx_d.raw, -14);
      const double e = std::ldexp(r.e.raw, -24), de = std::ldexp(r.v.raw - r.ref.dx_d.raw, -14);
      const double pd = 0.02618 * e + 4.4e-5 * de;
      const double s = std::string(signal) == "r" ? -pd / (4.4e-5 * 40) : dx_d / 40;
      const double sw = std::max(-1.0, std::min(1.0, s));
      in_layer += std::abs(s) < 1;
      const double expected = 2.44093e-8 * ddx_d + 0.006 * sw;
      worst = std::max(worst, std::abs(std::ldexp(loop->pid_ff().signals().feedforward.raw, -27) - expected));
    }
    EXPECT_LT(worst, 2e-6) << signal;  // the gains' decimal rounding and the Q formats
    EXPECT_GT(in_layer, 10) << signal;
  }
}

TEST(Baselines, PidDobEstimatesAConstantBias) {
  // m ddx + d = u with d = 20 mV: the observer's dhat converges to it; the PID's integrator,
  // relieved of the bias, stays small.
  auto loop = staged(set_from("controller = \"pid_dob\"\nref_type = 0\n"));
  Drive d(0.020);
  for (int k = 0; k < 5000; ++k) d.apply(loop->step(d.counts()));
  EXPECT_NEAR(std::ldexp(loop->pid_dob().signals().dhat.raw, -27), 0.020, 0.0004);
  EXPECT_LT(std::abs(std::ldexp(static_cast<double>(loop->pid_dob().integrator().raw), -59)), 0.002);
  EXPECT_LT(std::abs(std::ldexp(loop->last().e.raw, -24)), 0.01);
  // The PID alone carries the bias in its integrator.
  auto pid = staged(set_from("controller = \"pid\"\nref_type = 0\n"));
  Drive p(0.020);
  for (int k = 0; k < 5000; ++k) p.apply(pid->step(p.counts()));
  EXPECT_NEAR(std::ldexp(static_cast<double>(pid->pid().integrator().raw), -59), -0.020, 0.002);
}

TEST(Ablations, FrozenEstimatesStayZeroAndTheOthersAdapt) {
  for (int mask : {1, 2, 4, 8, 16, 32, 63}) {
    // phi^ adapts only with k_phi > 0 (0 by default: c^ learns the Coulomb level instead).
    auto loop = staged(set_from("controller = \"nn\"\nref_type = 1\nref_freq = 200\nnn_k_phi = 3e-4\nnn_freeze = " +
                                std::to_string(mask) + "\n"));
    Drive d;
    for (int k = 0; k < 3000; ++k) d.apply(loop->step(d.counts()));
    const auto& est = loop->nn().estimates();
    bool w_zero = true;
    for (int n = 0; n < 25; ++n) w_zero = w_zero && est.w_scaled[static_cast<std::size_t>(n)] == 0;
    EXPECT_EQ(est.m_hat.raw == 0, (mask & 1) != 0) << mask;
    EXPECT_EQ(est.sigma_hat.raw == 0, (mask & 2) != 0) << mask;
    EXPECT_EQ(est.phi_hat.raw == 0, (mask & 4) != 0) << mask;
    EXPECT_EQ(w_zero, (mask & 8) != 0) << mask;
    EXPECT_EQ(est.c_hat.raw == 0, (mask & 16) != 0) << mask;
    EXPECT_EQ(est.theta_hat.raw, 0) << mask << ": theta^ is held on a sine (its turnarounds have ddx_d != 0)";
  }
  // theta^ learns while the reference holds still: a square wave.
  for (int mask : {0, 32, 63}) {
    auto loop = staged(set_from("controller = \"nn\"\nref_type = 2\nref_amplitude = 0.5\nref_freq = 100\nnn_freeze = " +
                                std::to_string(mask) + "\n"));
    Drive d;
    for (int k = 0; k < 3000; ++k) d.apply(loop->step(d.counts()));
    EXPECT_EQ(loop->nn().estimates().theta_hat.raw == 0, (mask & 32) != 0) << mask;
  }
}

}  // namespace
}  // namespace hddservo

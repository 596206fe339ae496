// From a parameter set (user units, Q formats of the table) to the per-sample coefficients the
// 10 kHz step uses. Runs at commit time, outside the step; integer arithmetic only.
#pragma once

#include <cstddef>

#include "app/injection.hpp"
#include "control/adaptive_nn.hpp"
#include "control/pid.hpp"
#include "control/pid_dob.hpp"
#include "control/pid_ff.hpp"
#include "control/reference.hpp"
#include "control/velocity_estimator.hpp"
#include "params/param_table.hpp"

namespace hddservo::app {

enum class ControllerMode : std::uint8_t { off = 0, pid = 1, adaptive_nn = 2, pid_ff = 3, pid_dob = 4 };

struct IoConfig {
  fixed::Gain<fixed::Code16, control::Position_um> adc_to_position;  // ADC counts -> x
  fixed::Gain<control::Volts, fixed::Code16> volts_to_dac;           // u -> DAC counts
};

// The fields ServoLoop::step() reads itself come first: ARMv6-M loads reach 124 bytes from a base
// register (the NN configuration is ~350 bytes and is addressed through its own pointer).
struct LoopConfig {
  ControllerMode mode = ControllerMode::off;
  InjectionKind inject_kind = InjectionKind::off;  // in the padding after mode: no offset moves
  IoConfig io;
  control::VelocityConfig velocity;
  control::ReferenceConfig reference;
  control::PidConfig pid;
  control::AdaptiveNnConfig nn;
  control::PidFfConfig pid_ff;  // benchmark baselines (docs/benchmark.md)
  control::PidDobConfig pid_dob;
  std::uint8_t nn_freeze = 0;  // ablation bit mask (ServoLoop::freeze_nn_estimates)
  InjectionConfig injection;   // read only while inject_kind is not off
  control::Volts u_max{};      // the DAC range: c + d must stay inside it
};

// Validates the whole set (every value in range, then the cross-parameter conditions) and
// fills out, in place (no copy of the ~1 KiB config on the stack). On out_of_range out is
// untouched; on inconsistent its content is unspecified (ServoLoop::stage() derives into the
// inactive buffer, which is not published on failure). The verdict names the offending parameter.
[[nodiscard]] params::SetCheck derive_loop_config(const params::ParamSet& set, LoopConfig& out);

}  // namespace hddservo::app

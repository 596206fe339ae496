// ServoLoop: the body of the 10 kHz sample interrupt, step(adc_counts) -> dac_counts.
//
// One sample: ADC counts -> position -> velocity estimate -> reference (x_d, dx_d, ddx_d) ->
// controller (PID or adaptive NN) -> command saturated at the DAC range -> DAC counts.
// No heap, no exceptions, no floating point, no locks; every branch of the step has a fixed
// bound (the worst case is the adaptive law with the largest RBF grid).
//
// Parameters are double-buffered. The background context (CAN service, servo-replay, tests)
// calls stage(): it validates the set, derives the per-sample coefficients into the inactive
// buffer and publishes it; the next step() swaps buffers before it computes anything, so no
// sample ever runs with half a parameter set. The commit generation counts the swaps.
// params() is the background's own record of the set it last published (latest_, written and
// read by the background only), never a read of the swap state: reading "pending?" and then the
// active index separately gave the set before a commit when the swap fell between the two reads.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

#include "app/injection.hpp"
#include "app/loop_config.hpp"
#include "control/adaptive_nn.hpp"
#include "control/pid.hpp"
#include "control/pid_dob.hpp"
#include "control/pid_ff.hpp"
#include "control/reference.hpp"
#include "control/velocity_estimator.hpp"
#include "params/param_table.hpp"

namespace hddservo::app {

enum FaultFlags : std::uint8_t {
  kFaultNone = 0,
  kFaultAdcOverRange = 1,  // latched: a sample sat at an ADC rail (position saturated, not wrapped)
};

// Everything one sample computed: telemetry, replay output and the twin comparison read it.
struct SampleRecord {
  std::uint32_t index = 0;       // samples since power-up (wraps)
  std::uint32_t generation = 0;  // commit generation the sample ran with
  std::int32_t adc_counts = 0;   // as given to step(), before clamping
  control::Position_um x{};
  control::Velocity_um_s v{};
  control::ReferenceSample ref{};
  control::Position_um e{};
  control::Velocity_um_s r{};  // NN law only (0 otherwise)
  control::Volts u{};          // after saturation
  std::int16_t dac_counts = 0;
  ControllerMode mode = ControllerMode::off;
  std::uint8_t faults = kFaultNone;
  control::Volts d{};  // the injected test signal (docs/frf.md), included in u; 0 without injection
};

class ServoLoop {
 public:
  ServoLoop();

  // --- background context ------------------------------------------------------------------
  // Validates and publishes a parameter set for the next sample boundary. Refused with
  // wrong_state while a previous set has not been taken by step() yet, and a set with injection on
  // while a fault is latched (wrong_state naming inject_kind); on any refusal the
  // active and the published sets are unchanged and the verdict names the parameter.
  [[nodiscard]] params::SetCheck stage(const params::ParamSet& set);
  bool commit_pending() const { return pending_.load(std::memory_order_acquire); }
  // The set the next step() runs with (the published one if a commit is pending). Background
  // context only: it is the last set stage() published, whether or not a sample has taken it yet.
  const params::ParamSet& params() const { return params_[latest_]; }
  std::uint32_t generation() const { return generation_.load(std::memory_order_acquire); }

  // Requests to the sample interrupt. Each shared word has one writer and no read-modify-write
  // (ARMv6-M has none without masking interrupts): the background bumps a request counter, the
  // step compares it with the last one it served.
  void set_adaptation_enabled(bool on) { adapt_.store(on, std::memory_order_release); }
  void request_adaptation_reset() { bump(reset_requests_); }
  void clear_faults() { bump(clear_requests_); }
  // Ends a running injection (d = 0 from the next sample on); ServoApp::safe_state() calls it.
  void stop_injection() { bump(stop_requests_); }
  InjectionState injection_state() const { return injection_state_.load(std::memory_order_acquire); }

  // --- sample interrupt -----------------------------------------------------------------------
  std::int16_t step(std::int32_t adc_counts);

  const SampleRecord& last() const { return last_; }
  const control::AdaptiveNnController& nn() const { return nn_; }
  const control::PidController& pid() const { return pid_; }
  const control::PidFfController& pid_ff() const { return pid_ff_; }
  const control::PidDobController& pid_dob() const { return pid_dob_; }
  const LoopConfig& active_config() const { return *config_; }

 private:
  void take_pending_commit();
  void freeze_nn_estimates(std::uint8_t mask);
  [[gnu::noinline]] control::Volts inject(const LoopConfig& c, control::Volts u);
  void end_injection(InjectionState why);

  static void bump(std::atomic<std::uint32_t>& counter) {
    counter.store(counter.load(std::memory_order_relaxed) + 1, std::memory_order_release);
  }

  // The state step() reads and writes comes first, within reach of ARMv6-M's immediate load and
  // store offsets from the object's address (docs/targets.md).
  const LoopConfig* config_ = &configs_[0];  // &configs_[active_], kept with it (one load in step())
  std::atomic<bool> pending_{false};
  std::atomic<bool> adapt_{true};
  bool started_ = false;
  std::uint8_t faults_ = kFaultNone;
  std::uint8_t active_ = 0;  // written and read by step() only (the background keeps latest_)
  std::atomic<std::uint32_t> generation_{0};
  std::atomic<std::uint32_t> reset_requests_{0};
  std::atomic<std::uint32_t> clear_requests_{0};
  std::uint32_t reset_served_ = 0;
  std::uint32_t clear_served_ = 0;
  std::uint32_t index_ = 0;
  control::ControlInput input_{};  // the controllers' input, a member rather than in the step's frame
  control::ReferenceGenerator reference_;
  control::VelocityEstimator velocity_;
  SampleRecord last_{};
  control::PidController pid_;
  LoopConfig configs_[2]{};
  params::ParamSet params_[2]{};
  control::AdaptiveNnController nn_;
  control::PidFfController pid_ff_;  // benchmark baselines
  control::PidDobController pid_dob_;
  // Loop measurement: read by step() only while injection is on, so it lives after step()'s state.
  InjectionGenerator injection_;
  bool injecting_ = false;
  std::atomic<InjectionState> injection_state_{InjectionState::idle};
  std::atomic<std::uint32_t> stop_requests_{0};
  std::uint32_t stop_served_ = 0;
  // Background only (stage(), params()): the buffer holding the last published set. Not read by
  // step(), so it lives after step()'s state.
  std::uint8_t latest_ = 0;
};

}  // namespace hddservo::app

#include "app/servo_loop.hpp"

#include "fixed/typed.hpp"

namespace hddservo::app {

ServoLoop::ServoLoop() {
  // The defaults are checked by the tests to derive cleanly; should they not, the loop stays
  // off with a zero command (configs_ are zero-initialised: mode off, u_max 0).
  params_[0] = params::default_params();
  (void)derive_loop_config(params_[0], configs_[0]);
}

params::SetCheck ServoLoop::stage(const params::ParamSet& set) {
  if (pending_.load(std::memory_order_acquire)) return params::SetCheck{params::ParamStatus::wrong_state, 0};
  // Nothing pending: step() has taken the last published set, so active_ == latest_ and the
  // other buffer is free. latest_ is the background's own copy of that index.
  const std::uint8_t inactive = static_cast<std::uint8_t>(1 - latest_);
  // In place: the inactive buffer is neither read by step() nor published until pending_ is set,
  // so a refused set may leave it half-written (the active and published sets are untouched).
  const params::SetCheck check = derive_loop_config(set, configs_[inactive]);
  if (!check.ok()) return check;
  // A measurement on a faulted drive is refused (faults: a byte of the last record, never torn).
  if (configs_[inactive].inject_kind != InjectionKind::off && last_.faults != kFaultNone)
    return params::SetCheck{params::ParamStatus::wrong_state, params::kIndex<params::ParamId::inject_kind>};
  params_[inactive] = set;
  latest_ = inactive;
  pending_.store(true, std::memory_order_release);  // step() may swap from here on
  return check;
}

void ServoLoop::take_pending_commit() {
  const LoopConfig& before = configs_[active_];
  const std::uint8_t next = static_cast<std::uint8_t>(1 - active_);
  const LoopConfig& after = configs_[next];
  // A controller that takes over starts from its initial state (paper: all initial values 0).
  // Only the incoming one: the other is reset whenever it takes over again (clearing the NN
  // estimates on a switch to PID would be most of that commit's cost).
  if (after.mode != before.mode) {
    if (after.mode == ControllerMode::adaptive_nn) nn_.reset();
    if (after.mode == ControllerMode::pid) pid_.reset();
    if (after.mode == ControllerMode::pid_ff) pid_ff_.reset();
    if (after.mode == ControllerMode::pid_dob) pid_dob_.reset();
  }
  if (after.reference.type != before.reference.type) reference_.reset();
  // Every commit with injection on starts a run; one without ends it. Stop requests made before
  // the run do not count.
  if (after.inject_kind != InjectionKind::off) [[unlikely]] {
    injection_.start();
    injecting_ = true;
    stop_served_ = stop_requests_.load(std::memory_order_acquire);
    injection_state_.store(InjectionState::running, std::memory_order_release);
  } else if (before.inject_kind != InjectionKind::off) [[unlikely]] {
    injecting_ = false;
    last_.d = {};
    injection_state_.store(InjectionState::idle, std::memory_order_release);
  }
  active_ = next;
  config_ = &after;
  generation_.store(generation_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
  pending_.store(false, std::memory_order_release);
}

// Ablations: the selected estimates back to their initial zero after every update, so their terms
// of eq. (13) stay exactly zero (the others adapt as usual).
void ServoLoop::freeze_nn_estimates(std::uint8_t mask) {
  control::AdaptiveNnEstimates& est = nn_.estimates();
  if (mask & 1u) est.m_hat = {};
  if (mask & 2u) est.sigma_hat = {};
  if (mask & 4u) est.phi_hat = {};
  if (mask & 8u) est.w_scaled.fill(0);
  if (mask & 16u) est.c_hat = {};
  if (mask & 32u) est.theta_hat = est.theta_other = {};
}

void ServoLoop::end_injection(InjectionState why) {
  injecting_ = false;
  injection_state_.store(why, std::memory_order_release);
}

// u = c + d while a run lasts; it ends on a latched fault, a stop request, its duration, or a d
// that would take the command out of the DAC range (that sample then goes out without d).
control::Volts ServoLoop::inject(const LoopConfig& c, control::Volts u) {
  control::Volts d{};
  if (injecting_) {
    if (faults_ != kFaultNone) {
      end_injection(InjectionState::stopped_fault);
    } else if (const std::uint32_t n = stop_requests_.load(std::memory_order_acquire); n != stop_served_) {
      stop_served_ = n;
      end_injection(InjectionState::stopped_request);
    } else if (c.injection.samples != 0 && injection_.count() >= c.injection.samples) {
      end_injection(InjectionState::done);
    } else {
      d = injection_.next(c.inject_kind, c.injection);
      const std::int64_t sum = std::int64_t{u.raw} + d.raw;
      if (sum > c.u_max.raw || sum < -std::int64_t{c.u_max.raw}) {
        d = {};
        end_injection(InjectionState::stopped_saturation);
      }
    }
  }
  last_.d = d;
  return control::Volts::from_raw(u.raw + d.raw);
}

std::int16_t ServoLoop::step(std::int32_t adc_counts) {
  if (pending_.load(std::memory_order_acquire)) take_pending_commit();
  if (const std::uint32_t n = reset_requests_.load(std::memory_order_acquire); n != reset_served_) {
    reset_served_ = n;
    nn_.reset();
  }
  if (const std::uint32_t n = clear_requests_.load(std::memory_order_acquire); n != clear_served_) {
    clear_served_ = n;
    faults_ = kFaultNone;
  }
  const LoopConfig& c = *config_;

  // A count at either rail means the LDV left the ADC range: saturate and latch the fault.
  std::int32_t counts = adc_counts;
  if (counts >= 32767 || counts <= -32768) {
    faults_ |= kFaultAdcOverRange;
    counts = counts > 0 ? 32767 : -32768;
  }
  // The controller input is formed from locals (no ReferenceSample copy, no zero-fill of the
  // struct first: GCC clears a default-initialised one with memset).
  const control::Position_um x = fixed::apply_sat(c.io.adc_to_position, counts);
  if (!started_) [[unlikely]] {
    velocity_.reset(x);
    started_ = true;
  }
  const control::Velocity_um_s v = velocity_.update(x, c.velocity);
  control::Position_um x_d;
  control::Velocity_um_s dx_d;
  control::Accel_um_s2 ddx_d;
  reference_.next(c.reference, x_d, dx_d, ddx_d);
  // The input is a member (written once per sample, read by the law through a reference), not in
  // the step's frame, which is on the interrupt's stack path.
  control::ControlInput& in = input_;
  in = control::ControlInput{x, v, x_d, dx_d, ddx_d};

  control::Volts u{};
  control::Velocity_um_s r{};
  const ControllerMode mode = c.mode;
  if (mode == ControllerMode::pid) {
    u = pid_.step(in, c.pid);
  } else if (mode == ControllerMode::adaptive_nn) {
    u = nn_.step(in, c.nn, adapt_.load(std::memory_order_acquire));
    r = nn_.signals().r;
    if (c.nn_freeze != 0) [[unlikely]]
      freeze_nn_estimates(c.nn_freeze);
  } else if (mode == ControllerMode::pid_ff) {
    u = pid_ff_.step(in, c.pid_ff);
  } else if (mode == ControllerMode::pid_dob) {
    u = pid_dob_.step(in, c.pid_dob);
  }
  if (c.inject_kind != InjectionKind::off) [[unlikely]]
    u = inject(c, u);
  const std::int16_t dac = fixed::apply_sat(c.io.volts_to_dac, u);

  SampleRecord& rec = last_;
  rec.index = index_;
  rec.generation = generation_.load(std::memory_order_relaxed);
  rec.adc_counts = adc_counts;
  rec.x = in.x;
  rec.v = in.v;
  rec.ref.x_d = in.x_d;
  rec.ref.dx_d = in.dx_d;
  rec.ref.ddx_d = in.ddx_d;
  rec.e = in.x - in.x_d;
  rec.r = r;
  rec.u = u;
  rec.dac_counts = dac;
  rec.mode = mode;
  rec.faults = faults_;
  ++index_;
  return dac;
}

}  // namespace hddservo::app

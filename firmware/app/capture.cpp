#include "app/capture.hpp"

namespace hddservo::app {
using protocol::CaptureState;
using protocol::Signal;
using protocol::Trigger;

protocol::CaptureState CaptureCore::state() const {
  if (pending_arm()) return CaptureState::armed;
  return static_cast<CaptureState>(state_.load(std::memory_order_acquire));
}

params::ParamStatus CaptureCore::arm(std::uint16_t mask, std::uint16_t samples, Trigger trigger, Signal signal) {
  if (mask == 0) return params::ParamStatus::malformed;
  if (mask & ~protocol::kCapturableMask) return params::ParamStatus::unknown_id;
  if (samples == 0 || samples > capacity(mask)) return params::ParamStatus::out_of_range;
  if (static_cast<std::uint8_t>(trigger) >= protocol::kTriggerCount) return params::ParamStatus::malformed;
  const auto sig = static_cast<std::uint8_t>(signal);
  if ((trigger == Trigger::rising || trigger == Trigger::falling) &&
      (sig == 0 || sig >= protocol::kSignalCount || !(protocol::kCapturableMask & (1u << sig))))
    return params::ParamStatus::unknown_id;
  if (trigger == Trigger::step && staged_.level <= 0) return params::ParamStatus::out_of_range;  // would fire at once
  const CaptureState s = state();
  if (s == CaptureState::armed || s == CaptureState::recording) return params::ParamStatus::wrong_state;
  staged_.count = 0;
  for (std::uint8_t i = 1; i < protocol::kSignalCount; ++i)
    if (mask & (1u << i)) staged_.signal[staged_.count++] = i;
  staged_.samples = samples;
  staged_.trigger = trigger;
  // The word the trigger looks at (checked above for rising / falling; `now` ignores it).
  staged_.trigger_signal = trigger == Trigger::step  ? static_cast<std::uint8_t>(Signal::x_d)
                           : trigger == Trigger::now ? std::uint8_t{0}
                                                     : sig;
  upload_left_ = 0;
  bump(arm_requests_);
  return params::ParamStatus::ok;
}

params::ParamStatus CaptureCore::begin_upload(std::uint16_t first, std::uint16_t count) {
  if (state() != CaptureState::done) return params::ParamStatus::wrong_state;
  if (count == 0 || std::uint32_t{first} + count > recorded()) return params::ParamStatus::out_of_range;
  upload_next_ = first;
  upload_slot_ = 0;
  upload_left_ = std::uint32_t{count} * active_.count;
  return params::ParamStatus::ok;
}

bool CaptureCore::next_frame(protocol::ValueFrame& f) const {
  if (upload_left_ == 0) return false;
  f.seq = static_cast<std::uint16_t>(upload_next_);
  f.signal = slot_signal(upload_slot_);
  f.tag = 0;
  f.value = word(upload_next_, upload_slot_);
  return true;
}

void CaptureCore::frame_sent() {
  if (upload_left_ == 0) return;
  --upload_left_;
  if (++upload_slot_ >= active_.count) {
    upload_slot_ = 0;
    ++upload_next_;
  }
}

void CaptureCore::on_sample(const TelemetrySample& s) {
  if (const std::uint32_t n = arm_requests_.load(std::memory_order_acquire);
      n != arm_served_.load(std::memory_order_relaxed)) {
    active_ = staged_;
    have_prev_ = false;
    recorded_.store(0, std::memory_order_relaxed);
    state_.store(static_cast<std::uint8_t>(CaptureState::armed), std::memory_order_relaxed);
    arm_served_.store(n, std::memory_order_release);
  }
  if (const std::uint32_t n = abort_requests_.load(std::memory_order_acquire); n != abort_served_) {
    abort_served_ = n;
    state_.store(static_cast<std::uint8_t>(CaptureState::idle), std::memory_order_release);
  }
  auto state = static_cast<CaptureState>(state_.load(std::memory_order_relaxed));
  if (state == CaptureState::armed) {
    const std::int32_t v = s.v[active_.trigger_signal];
    bool fire = false;
    switch (active_.trigger) {
      case Trigger::now:
        fire = true;
        break;
      case Trigger::rising:
        fire = have_prev_ && prev_ < active_.level && v >= active_.level;
        break;
      case Trigger::falling:
        fire = have_prev_ && prev_ > active_.level && v <= active_.level;
        break;
      case Trigger::step: {
        const std::int64_t d = std::int64_t{v} - prev_;
        fire = have_prev_ && (d >= active_.level || -d >= active_.level);
        break;
      }
    }
    prev_ = v;
    have_prev_ = true;
    if (!fire) return;
    first_index_.store(static_cast<std::uint32_t>(s.v[0]), std::memory_order_relaxed);
    state = CaptureState::recording;
    state_.store(static_cast<std::uint8_t>(state), std::memory_order_release);
  }
  if (state != CaptureState::recording) return;
  const std::uint32_t n = recorded_.load(std::memory_order_relaxed);
  std::int32_t* out = buffer_ + n * active_.count;
  for (std::uint8_t i = 0; i < active_.count; ++i) out[i] = s.v[active_.signal[i]];
  recorded_.store(n + 1, std::memory_order_release);
  if (n + 1 >= active_.samples) state_.store(static_cast<std::uint8_t>(CaptureState::done), std::memory_order_release);
}

}  // namespace hddservo::app

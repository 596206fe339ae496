#include "app/telemetry.hpp"

namespace hddservo::app {

std::int32_t w_hat_max_raw(const ServoLoop& loop) {
  const auto& est = loop.nn().estimates();
  std::int64_t max_abs = 0;
  for (std::size_t i = 0; i < est.w_scaled.size(); ++i) {
    const std::int64_t hi = est.w_hat(i).raw >> 32;  // Q27
    const std::int64_t a = hi < 0 ? -hi : hi;
    if (a > max_abs) max_abs = a;
  }
  return max_abs > INT32_MAX ? INT32_MAX : static_cast<std::int32_t>(max_abs);
}

params::ParamStatus Telemetry::start(std::uint16_t mask, std::uint16_t decimation) {
  if (mask & ~protocol::kSelectableMask) return params::ParamStatus::unknown_id;
  if (mask == 0) return params::ParamStatus::malformed;
  if (decimation == 0) return params::ParamStatus::out_of_range;
  mask_ = mask;
  std::uint8_t n = 0;
  for (std::uint8_t i = 1; i < protocol::kSignalCount; ++i)
    if (mask & (1u << i)) slot_signal_[n++] = i;
  seq_ = 0;
  have_group_ = false;
  slot_ = 0;
  epoch_ = (epoch_ + 1) & 0xFFu;
  overruns_seen_ = overruns_.load(std::memory_order_acquire);
  // Entries of an earlier stream still in the ring carry the old epoch and are skipped.
  config_.store(kEnabled | (epoch_ << 16) | decimation, std::memory_order_release);
  return params::ParamStatus::ok;
}

std::uint32_t Telemetry::stop() {
  config_.store(config_.load(std::memory_order_relaxed) & ~kEnabled, std::memory_order_release);
  const std::uint32_t lost = overruns_.load(std::memory_order_acquire) - overruns_seen_;
  const std::uint32_t produced = seq_ + lost * frames_per_group();
  // Discard what was not sent: the host gets everything up to `produced`.
  tail_.store(head_.load(std::memory_order_acquire), std::memory_order_release);
  have_group_ = false;
  seq_ = produced;
  overruns_seen_ += lost;
  return produced;
}

void Telemetry::on_sample(const TelemetrySample& s) {
  const std::uint32_t c = config_.load(std::memory_order_acquire);
  if ((c & kEnabled) == 0) return;
  const std::uint32_t epoch = (c >> 16) & 0xFFu;
  if (epoch != isr_epoch_) {  // a new stream: its first sample is this one
    isr_epoch_ = epoch;
    countdown_ = 0;
  }
  if (countdown_ != 0) {
    --countdown_;
    return;
  }
  countdown_ = (c & 0xFFFFu) - 1;
  const std::uint32_t head = head_.load(std::memory_order_relaxed);
  if (head - tail_.load(std::memory_order_acquire) >= kRingSize) {
    overruns_.store(overruns_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
    return;
  }
  Entry& e = ring_[head % kRingSize];
  e.s = s;
  e.epoch = epoch;
  e.overruns = overruns_.load(std::memory_order_relaxed);
  head_.store(head + 1, std::memory_order_release);
}

bool Telemetry::open_group(const ServoLoop& loop) {
  for (;;) {
    const std::uint32_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    const Entry& e = ring_[tail % kRingSize];
    const bool current = e.epoch == epoch_;
    if (current) {
      // Groups the interrupt could not store: their frames are counted as sent, so the host sees the gap.
      seq_ += (e.overruns - overruns_seen_) * frames_per_group();
      overruns_seen_ = e.overruns;
      group_ = e.s;
    }
    tail_.store(tail + 1, std::memory_order_release);
    if (!current) continue;
    group_.v[static_cast<std::uint8_t>(protocol::Signal::w_hat_max)] = (mask_ & (1u << 8)) ? w_hat_max_raw(loop) : 0;
    have_group_ = true;
    slot_ = 0;
    return true;
  }
}

bool Telemetry::next_frame(protocol::ValueFrame& f, const ServoLoop& loop) {
  if (!have_group_) {
    if (!running() || !open_group(loop)) return false;
  }
  const std::uint8_t sig = slot_ == 0 ? std::uint8_t{0} : slot_signal_[slot_ - 1];
  f.seq = static_cast<std::uint16_t>(seq_);
  f.signal = static_cast<protocol::Signal>(sig);
  f.tag = static_cast<std::uint8_t>(group_.v[0]);
  f.value = group_.v[sig];
  return true;
}

void Telemetry::frame_sent() {
  if (!have_group_) return;
  ++seq_;
  if (++slot_ >= frames_per_group()) have_group_ = false;
}

}  // namespace hddservo::app

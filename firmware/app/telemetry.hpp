// Cyclic telemetry (docs/telemetry.md): every Nth sample's signals, as TELEMETRY frames
// (protocol/telemetry_frames.hpp) with a frame sequence counter.
//
// Split between the two contexts of a drive (drive/servo_app.hpp):
//  - sample interrupt, right after ServoLoop::step: telemetry_sample() forms the sample's words
//    (ten loads and shifts), Telemetry::on_sample() appends every Nth one to a small ring. Fixed
//    cost, no packing, no CAN.
//  - background (service loop, or between frames in servo-fw): start/stop, and next_frame() /
//    frame_sent() pack the ring into frames as the CAN controller takes them. The one reduction,
//    |W_hat| (max over the nodes), is formed here, when a group is packed.
// One writer per shared word (ARMv6-M has no atomic read-modify-write without masking interrupts):
// the background writes the configuration word and the ring's tail, the interrupt the ring's head
// and the overrun counter. No heap, no floating point.
#pragma once

#include <atomic>
#include <cstdint>

#include "app/servo_loop.hpp"
#include "params/param_table.hpp"
#include "protocol/telemetry_frames.hpp"

namespace hddservo::app {

// One sample's telemetry words, raw, indexed by protocol::Signal.
struct TelemetrySample {
  std::int32_t v[protocol::kSignalCount]{};
  std::int32_t operator[](protocol::Signal s) const { return v[static_cast<std::uint8_t>(s)]; }
};

// The words of the sample the loop just computed (w_hat_max left 0: see w_hat_max_raw).
inline TelemetrySample telemetry_sample(const ServoLoop& loop) {
  using protocol::Signal;
  const SampleRecord& r = loop.last();
  const control::AdaptiveNnEstimates& est = loop.nn().estimates();
  TelemetrySample s;
  auto set = [&s](Signal sig, std::int32_t value) { s.v[static_cast<std::uint8_t>(sig)] = value; };
  set(Signal::k, static_cast<std::int32_t>(r.index));
  set(Signal::e, r.e.raw);
  set(Signal::x, r.x.raw);
  set(Signal::x_d, r.ref.x_d.raw);
  set(Signal::u, r.u.raw);
  set(Signal::sigma_hat, static_cast<std::int32_t>(est.sigma_hat.raw >> 32));
  set(Signal::m_hat, static_cast<std::int32_t>(est.m_hat.raw >> 32));
  set(Signal::phi_hat, static_cast<std::int32_t>(est.phi_hat.raw >> 32));
  set(Signal::faults, r.faults);
  set(Signal::generation, static_cast<std::int32_t>(r.generation));
  set(Signal::d, r.d.raw);
  return s;
}

// max_i |W_hat_i| over all nodes (unused ones stay 0), from the high words (Q27 V). Background
// only: 49 compares. On the MCU the interrupt may update the weights meanwhile; each high word is
// then the one before or after that sample, never a torn value (one 32-bit load each).
std::int32_t w_hat_max_raw(const ServoLoop& loop);

class Telemetry {
 public:
  static constexpr std::uint32_t kRingSize = 8;  // decimated samples between interrupt and background

  // --- background ---------------------------------------------------------------------------
  // Refused (nothing changes): mask with undefined bits or empty -> unknown_id / malformed,
  // decimation 0 -> out_of_range. On ok the sequence restarts at 0 with the next sample.
  params::ParamStatus start(std::uint16_t mask, std::uint16_t decimation);
  // Stops; returns the frames produced since start (the next seq, unwrapped), lost ones included.
  std::uint32_t stop();
  bool running() const { return (config_.load(std::memory_order_relaxed) & kEnabled) != 0; }
  std::uint8_t frames_per_group() const { return static_cast<std::uint8_t>(1 + protocol::popcount16(mask_)); }
  std::uint32_t frames_produced() const { return seq_; }
  std::uint32_t overruns() const { return overruns_.load(std::memory_order_acquire); }

  // The next frame to send, if any; call frame_sent() once the bus took it (else the same frame
  // comes again). `loop` gives |W_hat| when a group is opened.
  [[nodiscard]] bool next_frame(protocol::ValueFrame& f, const ServoLoop& loop);
  void frame_sent();

  // --- sample interrupt ---------------------------------------------------------------------
  void on_sample(const TelemetrySample& s);

 private:
  static constexpr std::uint32_t kEnabled = 0x80000000u;
  struct Entry {
    TelemetrySample s;
    std::uint32_t epoch = 0;
    std::uint32_t overruns = 0;  // the interrupt's overrun count when it was written
  };
  [[nodiscard]] bool open_group(const ServoLoop& loop);

  // config: enabled bit 31, epoch bits 16..23, decimation bits 0..15. Written by the background.
  std::atomic<std::uint32_t> config_{0};
  std::atomic<std::uint32_t> head_{0};      // interrupt
  std::atomic<std::uint32_t> tail_{0};      // background
  std::atomic<std::uint32_t> overruns_{0};  // interrupt: decimated samples the ring had no room for
  Entry ring_[kRingSize]{};
  // interrupt only
  std::uint32_t isr_epoch_ = 0;
  std::uint32_t countdown_ = 0;
  // background only
  std::uint32_t epoch_ = 0;
  std::uint16_t mask_ = 0;
  std::uint32_t seq_ = 0;  // frames produced (unwrapped); the frame's seq is its low 16 bits
  std::uint32_t overruns_seen_ = 0;
  bool have_group_ = false;
  TelemetrySample group_{};
  std::uint8_t slot_ = 0;  // next frame of the group: 0 = k, then the chosen signals
  std::uint8_t slot_signal_[protocol::kSignalCount]{};
};

}  // namespace hddservo::app

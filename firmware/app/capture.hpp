// Triggered capture (docs/telemetry.md): N samples of chosen signals at the full 10 kHz into a
// RAM buffer on a trigger, uploaded afterwards as CAPTURE frames (protocol/telemetry_frames.hpp).
//
// The buffer is a size parameter (BasicCapture<Words>): servo-fw's (Capture) is kCaptureWords 32-bit
// words (64 KiB): samples x signals <= 16384, e.g. 4096 samples of 4 signals (0.41 s), 8192 of 2,
// 16384 of 1. It is the largest single object of a drive; the Cortex-M images, held to a 16 KiB RAM
// budget, instantiate it smaller (the board's kCaptureWords, drive/servo_app.hpp, docs/telemetry.md).
// CaptureCore is the logic over any buffer; the capacity answered to CAPTURE_ARM follows the size.
//
// Contexts as in telemetry.hpp: the sample interrupt calls on_sample() with the sample's words (a
// trigger compare and at most 10 word copies); the background arms, aborts, asks for the state
// and uploads. Requests go from the background to the interrupt as counters (one writer each); the
// interrupt owns the state word and the buffer while armed or recording, the background reads the
// buffer only in `done`.
#pragma once

#include <atomic>
#include <cstdint>

#include "app/telemetry.hpp"
#include "params/param_table.hpp"
#include "protocol/telemetry_frames.hpp"

namespace hddservo::app {

inline constexpr std::uint32_t kCaptureWords = 16384;  // servo-fw's buffer (64 KiB)

class CaptureCore {
 public:
  // `buffer` holds `words` words and outlives this object (BasicCapture owns both).
  CaptureCore(std::int32_t* buffer, std::uint32_t words) : buffer_(buffer), words_(words) {}
  CaptureCore(const CaptureCore&) = delete;  // the buffer pointer would alias the original's
  CaptureCore& operator=(const CaptureCore&) = delete;
  // --- background ---------------------------------------------------------------------------
  void set_level(std::int32_t level_raw) { staged_.level = level_raw; }
  std::int32_t level() const { return staged_.level; }
  // Arms a capture of `samples` samples of the signals in `mask` (bit i = protocol::Signal i, k
  // excluded: it is implicit). Refused, nothing changed: mask empty (malformed) or with a signal
  // that cannot be captured (unknown_id; w_hat_max included), samples 0 or more than the buffer
  // holds for the mask (out_of_range), unknown trigger or a trigger signal that is not captured-able
  // (malformed / unknown_id), a capture still armed or recording (wrong_state).
  params::ParamStatus arm(std::uint16_t mask, std::uint16_t samples, protocol::Trigger trigger,
                          protocol::Signal signal);
  void abort() { bump(abort_requests_); }
  protocol::CaptureState state() const;
  std::uint32_t recorded() const { return recorded_.load(std::memory_order_acquire); }
  std::uint32_t first_index() const { return first_index_.load(std::memory_order_acquire); }
  std::uint8_t signal_count() const { return active_.count; }
  std::uint32_t words() const { return words_; }
  std::uint32_t capacity(std::uint16_t mask) const {
    const int n = protocol::popcount16(mask);
    // The SAMPLES field of CAPTURE_ARM is 16 bits: a 64 KiB buffer of one signal holds 16384.
    return n == 0 ? 0 : words_ / static_cast<std::uint32_t>(n);
  }
  // The word of signal slot `slot` (0 .. signal_count()-1) of captured sample `i` (state done).
  std::int32_t word(std::uint32_t i, std::uint8_t slot) const { return buffer_[i * active_.count + slot]; }
  protocol::Signal slot_signal(std::uint8_t slot) const { return static_cast<protocol::Signal>(active_.signal[slot]); }

  // Upload samples [first, first + count): refused unless done and within what was recorded.
  params::ParamStatus begin_upload(std::uint16_t first, std::uint16_t count);
  std::uint32_t upload_frames_left() const { return upload_left_; }
  [[nodiscard]] bool next_frame(protocol::ValueFrame& f) const;
  void frame_sent();

  // --- sample interrupt ---------------------------------------------------------------------
  void on_sample(const TelemetrySample& s);

 private:
  struct Config {
    std::uint8_t count = 0;
    std::uint8_t signal[protocol::kSignalCount]{};
    std::uint16_t samples = 0;
    protocol::Trigger trigger = protocol::Trigger::now;
    std::uint8_t trigger_signal = 0;
    std::int32_t level = 0;
  };
  static void bump(std::atomic<std::uint32_t>& c) {
    c.store(c.load(std::memory_order_relaxed) + 1, std::memory_order_release);
  }
  bool pending_arm() const {
    return arm_requests_.load(std::memory_order_acquire) != arm_served_.load(std::memory_order_acquire);
  }

  Config staged_{};  // background; copied by the interrupt when it serves an arm request
  Config active_{};  // interrupt while armed/recording; read by the background when done
  std::atomic<std::uint32_t> arm_requests_{0}, abort_requests_{0};                            // background
  std::atomic<std::uint32_t> arm_served_{0};                                                  // interrupt
  std::atomic<std::uint8_t> state_{static_cast<std::uint8_t>(protocol::CaptureState::idle)};  // interrupt
  std::atomic<std::uint32_t> recorded_{0}, first_index_{0};                                   // interrupt
  std::uint32_t abort_served_ = 0;                                                            // interrupt
  bool have_prev_ = false;  // interrupt: the previous sample's trigger value is valid
  std::int32_t prev_ = 0;
  // background: upload cursor
  std::uint32_t upload_next_ = 0;  // sample
  std::uint8_t upload_slot_ = 0;
  std::uint32_t upload_left_ = 0;  // frames
  std::int32_t* const buffer_;
  const std::uint32_t words_;
};

namespace detail {
template <std::uint32_t Words>
struct CaptureStorage {
  // Not value-initialised: only words below recorded() are ever read, and zeroing 64 KiB per
  // construction costs the fuzzer's fresh node per input.
  std::int32_t storage_[Words];
};
}  // namespace detail

// A capture with its own buffer of Words words (the storage base is constructed first).
template <std::uint32_t Words>
class BasicCapture : private detail::CaptureStorage<Words>, public CaptureCore {
  static_assert(Words >= 1, "a capture buffer holds at least one word");

 public:
  BasicCapture() : CaptureCore(this->storage_, Words) {}
};

using Capture = BasicCapture<kCaptureWords>;  // servo-fw's

}  // namespace hddservo::app

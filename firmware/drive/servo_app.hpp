// ServoApp<Board>: where a HAL backend meets ServoLoop (the drive layer: above app/ and the HAL
// concepts of hal/include/hal, below the backends). The same class runs on the MCU (interrupt
// handlers and the background loop call it) and in the Linux firmware process: servo-fw, the HIL
// tests and the fuzzer run hil::FirmwareNode, which is this class over the Linux board of
// hal/linux_board (the SAMPLE frame's arrival is the sample interrupt, every other frame is
// received by service(), the one background service of every build).
//
// The interrupt split of a real drive:
//   on_sample_interrupt()  highest priority, 10 kHz: latch the ADC, run ServoLoop::step, write the
//                          DAC, then (boards with telemetry) TelemetryService::on_sample(): store
//                          the sample's words in the telemetry ring / capture buffer. Nothing
//                          else: no CAN, no parameter work, no telemetry packing.
//   service()              background (lowest priority or main loop): the slow work - CAN
//                          receive/transmit, parameter and unlock requests (ParamService, the
//                          write lock when one is attached; a COMMIT derives
//                          the set with ServoLoop::stage() here, the step swaps it in at the next
//                          sample boundary), HEARTBEAT at 10 Hz, FAULT when the fault flags change,
//                          the telemetry/capture commands 0x30-0x3F (TelemetryService) and the
//                          TELEMETRY / CAPTURE frames they produce (docs/telemetry.md), SAVE /
//                          LOAD on the board's storage when one is attached (app/param_storage.hpp).
// safe_state() (background context): the VCM current to zero, the write lock closed; HEARTBEAT
// says safe_zero until the next sample. (The images' fault handlers call the board's own
// register-level safe state, stm32_common/safe_state.hpp.)
//
// What a board may declare beyond the hal::Board concept (all optional, checked at compile time):
//   static constexpr bool kWriteLockFitted = true      the write lock (set_write_lock)
//   static constexpr std::uint32_t kCaptureWords = N   telemetry and an N-word capture buffer
//   static constexpr int kTelemetryFramesPerPass = N   TELEMETRY / CAPTURE frames per pass (3)
//   using Storage = S                                  SAVE / LOAD via app::serve_storage<S>
//   std::uint64_t now_ms() const                       the board's clock (servo-fw: the process's
//                                                      monotonic clock); else the sample count
//   std::uint32_t last_sample_index() const            FAULT's last_index (the HIL: the SAMPLE
//                                                      frame's index); else the sample count
//
// What the two contexts share: ServoLoop's double-buffered parameters and request counters (one
// writer each, no read-modify-write), the sample counter (written by the interrupt), the last
// SampleRecord (single-byte fields read by the background: never torn).
#pragma once

#include <atomic>
#include <concepts>
#include <cstdint>

#include "app/param_service.hpp"
#include "app/param_storage.hpp"
#include "app/servo_loop.hpp"
#include "app/telemetry_service.hpp"
#include "control/signals.hpp"
#include "hal/interfaces.hpp"
#include "drive/param_can.hpp"
#include "protocol/frames.hpp"
#include "protocol/telemetry_frames.hpp"
#include <type_traits>

namespace hddservo::drive {

// What service() did, for tests and diagnostics (background context only).
struct ServiceCounters {
  std::uint32_t param_requests = 0;     // parameter requests answered (sent, or held until TX had
                                        // room), SAVE / LOAD included
  std::uint32_t security_requests = 0;  // security requests and unlock responses answered
  std::uint32_t other_frames = 0;       // received, not for this node's parameter service
  std::uint32_t responses_held = 0;     // responses the TX queue refused when first sent (then held)
  std::uint32_t response_retries = 0;   // later passes that found the TX queue still full for one
  std::uint32_t heartbeats = 0;
  std::uint32_t faults_reported = 0;
  std::uint32_t telemetry_requests = 0;      // telemetry/capture commands (0x30-0x3F) answered
  std::uint32_t telemetry_frames = 0;        // TELEMETRY / CAPTURE frames the TX queue took
  std::uint32_t telemetry_send_retries = 0;  // passes that found the TX queue full for one (kept)
};

namespace detail {
template <class B>
constexpr std::uint32_t board_capture_words() {
  if constexpr (requires { B::kCaptureWords; }) {
    return B::kCaptureWords;
  } else {
    return 0;
  }
}
template <class B>
constexpr int board_telemetry_frames_per_pass() {
  if constexpr (requires { B::kTelemetryFramesPerPass; }) {
    return B::kTelemetryFramesPerPass;
  } else {
    return 3;
  }
}
struct NoTelemetry {
  explicit NoTelemetry(const app::ServoLoop&) {}
};
struct NoStorage {};
template <class B>
struct BoardStorage {
  using type = NoStorage;
};
template <class B>
requires requires { typename B::Storage; }
struct BoardStorage<B> {
  using type = typename B::Storage;
};
}  // namespace detail

template <hal::Board B>
class ServoApp {
 public:
  static_assert(B::Timer::kPeriod_ns == 1000000000u / control::kSampleRate_Hz,
                "the sample timer's period must be the period the control law was discretized for");
  static constexpr std::uint64_t kHeartbeatPeriod_ms = 100;  // HEARTBEAT at 10 Hz

  explicit ServoApp(B& board, std::uint8_t node = 1) : board_(board), node_(node) {}

  void on_sample_interrupt() {
    const hal::AdcSample sample = board_.adc.read();
    // A converter that flags over-range gives a rail code; make sure the loop sees a rail even if
    // the converter's code is off by one, so the fault latches.
    const std::int32_t counts = sample.over_range ? (sample.counts >= 0 ? 32767 : -32768) : sample.counts;
    board_.dac.write(loop_.step(counts));
    // After the DAC write: the current is out before the sample's words are stored.
    if constexpr (kTelemetryFitted) telemetry_.on_sample();
    // One writer (this interrupt): a load and a store, no read-modify-write (ARMv6-M has none
    // without masking interrupts); the background only loads.
    samples_.store(samples_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
  }

  // One pass of the background work; the main loop calls it forever. Bounded: at most one
  // received frame and one parameter response per pass, so the heartbeat never waits behind a
  // stream of frames. A response
  // that finds the TX queue full is held and sent first on the next pass, and no further request
  // is taken from the RX queue until it went out (a request is never answered twice nor dropped;
  // while held, the controller's RX FIFO fills and counts what it loses).
  void service() {
    update_clock();
    update_state();
    report_status();
    hal::CanFrame rx;
    if (response_held_) {
      if (board_.can.send(held_) == hal::CanSendStatus::queue_full) {
        ++counters_.response_retries;
      } else {
        response_held_ = false;  // the next request on the next pass
      }
    } else if (board_.can.receive(rx)) {
      if (kTelemetryFitted && is_param_request(rx, node_) && !rx.fd && rx.length > 0 &&
          protocol::is_telemetry_command(rx.data[0])) {
        answer_telemetry(rx);
        send_response();
      } else if (is_param_request(rx, node_) || is_unlock_response(rx, node_)) {
        answer_request(rx);
        send_response();
      } else {
        ++counters_.other_frames;  // the drive takes no other frames yet
      }
    }
    if constexpr (kTelemetryFitted) send_telemetry();
  }

  // Background context: the images' fault handlers use the board's register-level safe state.
  void safe_state() {
    board_.dac.write_zero();
    loop_.stop_injection();  // a loop measurement does not resume after the safe state
    safe_zero_ = true;
    safe_zero_samples_ = samples();
    if constexpr (kWriteLockFitted) {
      if (lock_) lock_->lock();  // a fault ends the unlock (docs/security.md)
    }
  }

  // The drive's state as HEARTBEAT reports it: no sample yet, safe zero until the next sample,
  // else running.
  protocol::DriveState state() const {
    if (samples() == 0) return protocol::DriveState::waiting_for_samples;
    if (safe_zero_ && samples() == safe_zero_samples_) return protocol::DriveState::safe_zero;
    return protocol::DriveState::running;
  }

  // A FAULT frame the board's own watchdog raises (the HIL's samples_stopped); status frame rules.
  void report_fault(const protocol::FaultFrame& f) {
    ++counters_.faults_reported;
    send_status(protocol::kFaultBase, protocol::kFaultLength, [&](std::uint8_t* p) { protocol::encode(f, p); });
  }

  // A board that declares `static constexpr bool kWriteLockFitted = true` can have a write lock
  // (security/unlock.hpp; it needs a nonce-epoch store): the session the unlock frames go to and
  // the gate for parameter writes, commits and mode changes; null: writes open. Other boards
  // (an STM32 image built with HDDSERVO_BENCH_OPEN) link no session code and answer every
  // security request "open".
  static constexpr bool kWriteLockFitted = requires { requires B::kWriteLockFitted; };

  // A board that declares `static constexpr std::uint32_t kCaptureWords = N` gets telemetry and
  // capture (app/telemetry_service.hpp) with an N-word capture buffer: the images use 512 words
  // (2 KiB) to stay in their 16 KiB RAM budget; servo-fw's FirmwareNode has its own 64 KiB one
  // (its Linux board declares none). Other boards link no telemetry code.
  static constexpr std::uint32_t kCaptureWords = detail::board_capture_words<B>();
  static constexpr bool kTelemetryFitted = kCaptureWords > 0;
  // TELEMETRY / CAPTURE frames offered to the TX queue per service() pass: a few, so a pass stays
  // short; the FIFO's 3 elements are the real limit (an upload is spread over passes). The Linux
  // board, whose socket queue is deep, declares more.
  static constexpr int kTelemetryFramesPerPass = detail::board_telemetry_frames_per_pass<B>();

  // A board that declares `using Storage = S` can have non-volatile parameter storage: SAVE and
  // LOAD are served by app::serve_storage on the S attached with set_storage (none attached: they
  // are answered as without storage).
  using Storage = typename detail::BoardStorage<B>::type;
  static constexpr bool kStorageFitted = !std::is_same_v<Storage, detail::NoStorage>;
  void set_storage(Storage* storage) requires kStorageFitted {
    storage_ = storage;
    params_.set_storage_fitted(storage != nullptr);
  }

  void set_write_lock(security::UnlockSession* lock) requires kWriteLockFitted {
    lock_ = lock;
    params_.set_lock(lock);
  }

  app::ServoLoop& loop() { return loop_; }
  const app::ServoLoop& loop() const { return loop_; }
  app::ParamService& params() { return params_; }
  const app::ParamService& params() const { return params_; }
  std::uint32_t samples() const { return samples_.load(std::memory_order_acquire); }
  auto& telemetry() requires kTelemetryFitted { return telemetry_; }
  const ServiceCounters& service_counters() const { return counters_; }
  bool response_held() const { return response_held_; }
  std::uint64_t now_ms() const { return now_ms_; }
  B& board() { return board_; }

 private:
  // The background's clock (the write lock's and the heartbeat's time base): the board's, or
  // from the sample count (10 per ms).
  void update_clock() {
    if constexpr (requires(const B& b) {
                    { b.now_ms() } -> std::convertible_to<std::uint64_t>;
                  }) {
      now_ms_ = board_.now_ms();
    } else {
      const std::uint32_t s = samples();
      clock_rest_ += s - clock_samples_;  // modulo 2^32: a pass at least every 4.9 days
      clock_samples_ = s;
      constexpr std::uint32_t kSamplesPerMs = static_cast<std::uint32_t>(control::kSampleRate_Hz / 1000);
      if (clock_rest_ >= kSamplesPerMs) {
        now_ms_ += clock_rest_ / kSamplesPerMs;
        clock_rest_ %= kSamplesPerMs;
      }
    }
  }

  void update_state() {
    if (safe_zero_ && samples() != safe_zero_samples_) safe_zero_ = false;  // control resumed
  }

  std::uint32_t last_sample_index() const {
    if constexpr (requires(const B& b) {
                    { b.last_sample_index() } -> std::convertible_to<std::uint32_t>;
                  }) {
      return board_.last_sample_index();
    } else {
      return samples();
    }
  }

  // Sends held_; a full TX queue holds it for the next pass (counted once here, then per retry).
  void send_response() {
    response_held_ = board_.can.send(held_) == hal::CanSendStatus::queue_full;
    if (response_held_) ++counters_.responses_held;
  }

  // The answer to a parameter or security request, into held_.
  void answer_request(const hal::CanFrame& rx) {
    const bool security =
        is_unlock_response(rx, node_) || (!rx.fd && security::is_security_request(rx.data.data(), rx.length));
    ++(security ? counters_.security_requests : counters_.param_requests);
    if constexpr (kStorageFitted) {
      protocol::ParamRequest q;
      if (storage_ && !security && !rx.fd &&
          protocol::decode(rx.data.data(), rx.length, q) == protocol::DecodeError::none &&
          (q.command == protocol::ParamCommand::save || q.command == protocol::ParamCommand::load)) {
        const protocol::ParamResponse r = app::serve_storage(params_, *storage_, q, now_ms_);
        held_ = hal::CanFrame{};
        held_.id = protocol::frame_id(protocol::kParamResponseBase, node_);
        held_.length = protocol::kParamFrameLength;
        protocol::encode(r, held_.data.data());
        return;
      }
    }
    held_ = drive_request_response<kWriteLockFitted>(params_, lock_, rx, node_, now_ms_);
  }

  // HEARTBEAT every 100 ms of the background clock (the first pass sends one), FAULT when the
  // fault flags change. These are status frames: a full TX queue drops them (the driver counts
  // tx_dropped).
  void report_status() {
    const app::SampleRecord& last = loop_.last();
    const std::uint8_t faults = last.faults;  // single-byte reads: not torn by the sample interrupt
    const auto mode = static_cast<std::uint8_t>(last.mode);
    if (faults != reported_faults_) {
      reported_faults_ = faults;
      ++counters_.faults_reported;
      protocol::FaultFrame f;
      const bool over_range = (faults & app::kFaultAdcOverRange) != 0u;
      f.code = over_range ? protocol::kFaultAdcOverRangeCode : protocol::kFaultCleared;
      f.flags = static_cast<std::uint8_t>(protocol::status_mode(mode) |
                                          (over_range ? std::uint8_t{protocol::kStatusAdcOverRange} : std::uint8_t{0}));
      f.last_index = last_sample_index();
      send_status(protocol::kFaultBase, protocol::kFaultLength, [&](std::uint8_t* p) { protocol::encode(f, p); });
    }
    if (!heartbeat_sent_ || now_ms_ - last_heartbeat_ms_ >= kHeartbeatPeriod_ms) {
      heartbeat_sent_ = true;
      last_heartbeat_ms_ = now_ms_;
      ++counters_.heartbeats;
      protocol::HeartbeatFrame h;
      h.state = state();
      h.mode = mode;
      h.faults = faults;
      h.generation = loop_.generation();
      send_status(protocol::kHeartbeatBase, protocol::kHeartbeatLength,
                  [&](std::uint8_t* p) { protocol::encode(h, p); });
    }
  }

  // Not inlined (here and send_telemetry): their frames are siblings of the parameter path's, not
  // added to service()'s own frame (the M0+ image's 2 KiB stack budget, scripts/check-image).
  // The answer goes into held_ (as a parameter response does).
  [[gnu::noinline]] void answer_telemetry(const hal::CanFrame& rx) {
    ++counters_.telemetry_requests;
    const protocol::TelemetryResponse r = telemetry_.handle(rx.data.data(), rx.length);
    held_ = hal::CanFrame{};
    held_.id = protocol::frame_id(protocol::kParamResponseBase, node_);
    held_.length = protocol::kParamFrameLength;
    protocol::encode(r, held_.data.data());
  }

  // Pending TELEMETRY / CAPTURE frames, while the TX queue takes them; never waits. A frame the
  // queue refuses stays pending (frame_sent() not called) and is offered first next pass.
  [[gnu::noinline]] void send_telemetry() {
    for (int n = 0; n < kTelemetryFramesPerPass; ++n) {
      std::uint32_t base = 0;
      protocol::ValueFrame v;
      if (!telemetry_.next_frame(base, v)) return;
      hal::CanFrame f;
      f.id = protocol::frame_id(base, node_);
      f.length = protocol::kTelemetryFrameLength;
      protocol::encode(v, f.data.data());
      if (board_.can.send(f) != hal::CanSendStatus::ok) {
        ++counters_.telemetry_send_retries;
        return;
      }
      ++counters_.telemetry_frames;
      telemetry_.frame_sent(base);
    }
  }

  template <class Encode>
  void send_status(std::uint32_t base, std::uint8_t length, Encode encode) {
    hal::CanFrame f;
    f.id = protocol::frame_id(base, node_);
    f.length = length;
    encode(f.data.data());
    (void)board_.can.send(f);
  }

  B& board_;
  std::uint8_t node_;
  app::ServoLoop loop_;
  std::atomic<std::uint32_t> samples_{0};  // written by the sample interrupt, read by the background
  // Its own one-writer split (telemetry.hpp, capture.hpp): on_sample() in the interrupt, the rest here.
  using Telemetry =
      std::conditional_t<kTelemetryFitted, app::BasicTelemetryService<(kTelemetryFitted ? kCaptureWords : 1u)>,
                         detail::NoTelemetry>;
  [[no_unique_address]] Telemetry telemetry_{loop_};
  // --- background context only ---
  app::ParamService params_{loop_, nullptr};
  security::UnlockSession* lock_ = nullptr;  // the images: stm32_common/drive_lock.hpp
  [[no_unique_address]] std::conditional_t<kStorageFitted, Storage*, detail::NoStorage> storage_{};
  ServiceCounters counters_{};
  hal::CanFrame held_{};
  bool response_held_ = false;
  bool heartbeat_sent_ = false;
  bool safe_zero_ = false;
  std::uint32_t safe_zero_samples_ = 0;  // samples() when safe_state() ran
  std::uint64_t last_heartbeat_ms_ = 0;
  std::uint8_t reported_faults_ = 0;
  std::uint32_t clock_samples_ = 0;
  std::uint32_t clock_rest_ = 0;
  std::uint64_t now_ms_ = 0;
};

}  // namespace hddservo::drive

// The firmware side of the HIL: drive::ServoApp - the class the MCU images run - over the Linux
// board (hal/linux_board): the arrival of SAMPLE k is the sample interrupt (the ADC latch takes
// its counts, the step runs, the DAC write sends COMMAND k); every other frame goes into the
// board's CAN inbox and ServoApp::service(), the background service of every build, answers it
// (parameters, SAVE / LOAD, the write lock, telemetry), sends HEARTBEAT and FAULT frames and the
// telemetry stream. What this class adds is the HIL's own: the SAMPLE protocol's bookkeeping and
// the plant watchdog. Templated on the CAN bus, so the logic is tested on the host with an
// in-memory bus and runs over SocketCAN in servo-fw.
//
// Fault policy (docs/hil.md):
//  - SAMPLE index == expected: served.
//  - index > expected: the gap is counted as missed samples, the sample is served, and its COMMAND
//    carries kStatusSampleMissed.
//  - index < expected (stale, duplicate, out of order): counted, not applied, no COMMAND.
//  - SAMPLE id with a wrong length or undefined bits: counted as malformed, ignored; other ids
//    go to service(), which counts what it does not take (unknown_ids).
//  - no SAMPLE for hold_limit: the DAC keeps its last code meanwhile (hold); at the limit
//    ServoApp::safe_state() drives the DAC to zero (COMMAND with code 0 and kStatusSafeZero) and
//    closes the write lock, and FAULT samples_stopped is sent. The next SAMPLE resumes control;
//    the fault stays reported in every COMMAND's status.
//  - no SAMPLE for peer_timeout: the plant is gone; the node reports peer_lost (servo-fw exits 3).
#pragma once

#include <chrono>
#include <cstdint>

#include "app/param_service.hpp"
#include "app/param_storage.hpp"
#include "app/servo_loop.hpp"
#include "app/telemetry_service.hpp"
#include "drive/servo_app.hpp"
#include "hal/interfaces.hpp"
#include "linux_board/hil_board.hpp"
#include "protocol/frames.hpp"
#include "security/unlock.hpp"

namespace hddservo::hil {

template <hal::CanController Bus>
using HilBoard = linux_board::HilBoard<Bus>;

struct FirmwareNodeOptions {
  std::uint8_t node = 1;
  std::chrono::nanoseconds hold_limit{std::chrono::milliseconds(1)};  // 10 periods at 10 kHz
  std::chrono::nanoseconds peer_timeout{std::chrono::seconds(2)};
};

struct FirmwareCounters {
  std::uint64_t samples = 0;             // SAMPLE frames served
  std::uint64_t missed = 0;              // indices skipped over (gaps)
  std::uint64_t stale = 0;               // duplicate, stale or out-of-order indices, not applied
  std::uint64_t malformed = 0;           // SAMPLE frames with a wrong length or undefined bits
  std::uint64_t unknown_ids = 0;         // frames service() does not take (other nodes are filtered out by the socket)
  std::uint64_t param_requests = 0;      // parameter protocol requests answered (malformed ones included)
  std::uint64_t security_requests = 0;   // unlock protocol frames answered (challenge, response, lock, status)
  std::uint64_t telemetry_requests = 0;  // telemetry/capture commands (0x30-0x3F) answered
  std::uint64_t telemetry_send_retries = 0;  // TELEMETRY/CAPTURE frames the bus did not take at once
  std::uint64_t safe_zero_events = 0;
  std::uint64_t inbox_overruns = 0;         // frames the board's CAN inbox had no room for (lost, counted)
  std::uint64_t command_send_failures = 0;  // COMMAND frames the bus refused (lost, counted)
};

enum class NodeEvent : std::uint8_t { none, served, last_sample, safe_zero, peer_lost };

template <hal::CanController Can>
class FirmwareNode {
 public:
  using App = drive::ServoApp<HilBoard<Can>>;

  FirmwareNode(Can& can, const FirmwareNodeOptions& options)
      : options_(options), board_(can, options.node), app_(board_, options.node) {
    board_.dac.loop = &app_.loop();
  }
  FirmwareNode(const FirmwareNode&) = delete;
  FirmwareNode& operator=(const FirmwareNode&) = delete;

  app::ServoLoop& loop() { return app_.loop(); }
  App& app() { return app_; }
  const App& app() const { return app_; }
  FirmwareCounters counters() const {
    FirmwareCounters c = counters_;
    const drive::ServiceCounters& s = app_.service_counters();
    c.unknown_ids = s.other_frames;
    c.param_requests = s.param_requests;
    c.security_requests = s.security_requests;
    c.telemetry_requests = s.telemetry_requests;
    c.telemetry_send_retries = s.telemetry_send_retries;
    c.inbox_overruns = board_.can.inbox_overruns();
    c.command_send_failures = board_.dac.send_failures;
    return c;
  }
  bool in_safe_zero() const { return safe_zero_; }
  bool started() const { return started_; }
  std::uint32_t last_index() const { return last_index_; }
  std::uint64_t heartbeats_sent() const { return app_.service_counters().heartbeats; }

  NodeEvent on_frame(const hal::CanFrame& f, std::int64_t now_ns) {
    board_.clock_ms = now_ms(now_ns);
    if (f.extended || f.id != protocol::frame_id(protocol::kSampleBase, options_.node)) {
      (void)board_.can.deliver(f);  // a full inbox counts the frame (inbox_overruns)
      service();
      return NodeEvent::none;
    }
    protocol::SampleFrame s;
    if (f.fd || protocol::decode(f.data.data(), f.length, s) != protocol::DecodeError::none) {
      ++counters_.malformed;
      service();
      return NodeEvent::none;
    }
    if (started_ && s.index < expected_) {
      ++counters_.stale;
      service();
      return NodeEvent::none;
    }
    std::uint8_t status = 0;  // extra COMMAND status bits for this sample
    if (started_ && s.index > expected_) {
      counters_.missed += s.index - expected_;
      missed_total_ += s.index - expected_;
      status |= protocol::kStatusSampleMissed;
    }
    if (safe_zero_) {
      safe_zero_ = false;
      latched_safe_zero_ = true;  // reported from now on
    }
    started_ = true;
    expected_ = s.index + 1;
    last_index_ = s.index;
    last_sample_ns_ = now_ns;

    board_.adc.latched = hal::AdcSample{s.adc_counts, (s.flags & protocol::kSampleOverRange) != 0};
    board_.dac.index = s.index;
    board_.sample_index = s.index;
    board_.dac.extra_status = static_cast<std::uint8_t>(status | (latched_safe_zero_ ? protocol::kStatusSafeZero : 0));
    app_.on_sample_interrupt();  // ADC latch -> ServoLoop::step -> DAC write (sends COMMAND) -> telemetry store
    ++counters_.samples;
    service();  // the background's part: requests, status and telemetry frames out
    return (s.flags & protocol::kSampleLast) ? NodeEvent::last_sample : NodeEvent::served;
  }

  // No frame arrived for a while: the background runs; hold, then safe zero, then give up on the
  // peer.
  NodeEvent on_idle(std::int64_t now_ns) {
    board_.clock_ms = now_ms(now_ns);
    service();
    if (!started_) {
      if (first_idle_ns_ == 0) first_idle_ns_ = now_ns;
      return now_ns - first_idle_ns_ >= options_.peer_timeout.count() ? NodeEvent::peer_lost : NodeEvent::none;
    }
    const std::int64_t quiet = now_ns - last_sample_ns_;
    if (quiet >= options_.peer_timeout.count()) return NodeEvent::peer_lost;
    if (!safe_zero_ && quiet >= options_.hold_limit.count()) {
      safe_zero_ = true;
      ++counters_.safe_zero_events;
      board_.dac.index = expected_;  // the sample that did not come
      app_.safe_state();             // DAC to zero, write lock closed
      send_fault(protocol::kFaultSamplesStopped);
      return NodeEvent::safe_zero;
    }
    return NodeEvent::none;
  }

  // Background passes (ServoApp::service()) until the inbox is empty or a response waits for
  // room on the bus (it goes out first on a later pass): at most one pass per frame received,
  // plus one for status and telemetry. The clock is the one of the last on_frame / on_idle.
  void service() {
    for (std::size_t n = 0; n <= HilBoard<Can>::Can::kInboxFrames; ++n) {
      app_.service();
      if (!board_.can.pending() || app_.response_held()) return;
    }
  }

  // The write lock (servo-fw attaches one unless --no-write-lock; null: writes open, a bench
  // set-up).
  void set_write_lock(security::UnlockSession* lock) { app_.set_write_lock(lock); }
  // Non-volatile parameter storage (servo-fw --flash): SAVE / LOAD go to it (null: none).
  void set_storage(app::ParamStorage* storage) { app_.set_storage(storage); }
  const app::ParamService& param_service() const { return app_.params(); }
  app::ParamService& param_service() { return app_.params(); }

  app::TelemetryService& telemetry() { return app_.telemetry(); }

 private:
  static std::uint64_t now_ms(std::int64_t now_ns) { return static_cast<std::uint64_t>(now_ns / 1000000); }

  void send_fault(std::uint8_t code) {
    app_.report_fault(protocol::FaultFrame{code, board_.dac.extra_status,
                                           static_cast<std::uint16_t>(missed_total_ > 0xFFFF ? 0xFFFF : missed_total_),
                                           last_index_});
  }

  FirmwareNodeOptions options_;
  HilBoard<Can> board_;
  App app_;
  FirmwareCounters counters_{};
  bool started_ = false;
  bool safe_zero_ = false;
  bool latched_safe_zero_ = false;
  std::uint32_t expected_ = 0;
  std::uint32_t last_index_ = 0;
  std::uint64_t missed_total_ = 0;
  std::int64_t last_sample_ns_ = 0;
  std::int64_t first_idle_ns_ = 0;
};

}  // namespace hddservo::hil

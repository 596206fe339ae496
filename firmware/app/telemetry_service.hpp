// The telemetry and capture commands (0x30-0x3F on the parameter request id) and the frames they
// produce, on top of Telemetry and Capture. Background context, like ParamService; on_sample() is
// the interrupt's part (after ServoLoop::step). No heap, no floating point.
#pragma once

#include <cstdint>

#include "app/capture.hpp"
#include "app/servo_loop.hpp"
#include "app/telemetry.hpp"
#include "protocol/telemetry_frames.hpp"

namespace hddservo::app {

class TelemetryService {
 public:
  explicit TelemetryService(const ServoLoop& loop) : loop_(loop) {}

  // --- sample interrupt: right after ServoLoop::step ---------------------------------------
  void on_sample() {
    const TelemetrySample s = telemetry_sample(loop_);
    telemetry_.on_sample(s);
    capture_.on_sample(s);
  }

  // --- background ---------------------------------------------------------------------------
  // A request whose byte 0 is in 0x30..0x3F (protocol::is_telemetry_command); every one is answered.
  protocol::TelemetryResponse handle(const std::uint8_t* data, std::uint8_t length);
  // The next frame to send: telemetry first (it is periodic), then a pending upload. `base` is
  // protocol::kTelemetryBase or kCaptureDataBase. Call frame_sent(base) when the bus took it.
  bool next_frame(std::uint32_t& base, protocol::ValueFrame& f);
  void frame_sent(std::uint32_t base);

  Telemetry& telemetry() { return telemetry_; }
  Capture& capture() { return capture_; }
  const Capture& capture() const { return capture_; }

 private:
  const ServoLoop& loop_;
  Telemetry telemetry_;
  Capture capture_;
};

}  // namespace hddservo::app

#include "app/telemetry_service.hpp"

namespace hddservo::app {
using params::ParamStatus;
using protocol::TelemetryCommand;

void TelemetryServiceCore::on_sample() {
  const TelemetrySample s = telemetry_sample(loop_);
  telemetry_.on_sample(s);
  capture_.on_sample(s);
}

protocol::TelemetryResponse TelemetryServiceCore::handle(const std::uint8_t* data, std::uint8_t length) {
  protocol::TelemetryRequest q;
  const protocol::DecodeError err = protocol::decode(data, length, q);
  protocol::TelemetryResponse r{
      static_cast<std::uint8_t>((length > 0 ? data[0] : 0) | protocol::kTelemetryResponseFlag),
      length > 1 ? data[1] : std::uint8_t{0}, ParamStatus::ok, 0, 0};
  if (err != protocol::DecodeError::none) {
    r.status = ParamStatus::malformed;
    return r;
  }
  switch (q.command) {
    case TelemetryCommand::stream_start: {
      // A mask Telemetry::start() would refuse is refused for that reason first.
      const auto frames_per_group = static_cast<std::uint32_t>(1 + protocol::popcount16(q.a));
      const std::uint32_t min_decimation =
          protocol::min_stream_decimation(frames_per_group, stream_budget_frames_per_s_);
      if (q.b != 0 && q.a != 0 && (q.a & ~protocol::kSelectableMask) == 0 && q.b < min_decimation) {
        r.status = ParamStatus::out_of_range;
        r.arg = static_cast<std::uint8_t>(frames_per_group);
        r.data = min_decimation;
        break;
      }
      r.status = telemetry_.start(q.a, q.b);
      if (r.status == ParamStatus::ok) r.arg = telemetry_.frames_per_group();
      r.data = loop_.generation();
      break;
    }
    case TelemetryCommand::stream_stop:
      r.data = telemetry_.stop();
      break;
    case TelemetryCommand::capture_arm:
      r.status =
          capture_.arm(q.a, q.b, static_cast<protocol::Trigger>(q.trigger), static_cast<protocol::Signal>(q.signal));
      r.arg = static_cast<std::uint8_t>(protocol::popcount16(q.a));
      r.data = capture_.capacity(q.a);
      break;
    case TelemetryCommand::capture_level:
      capture_.set_level(q.level);
      r.data = static_cast<std::uint32_t>(capture_.level());
      break;
    case TelemetryCommand::capture_status:
      r.arg = static_cast<std::uint8_t>(capture_.state());
      r.data = capture_.recorded();
      break;
    case TelemetryCommand::capture_index:
      r.arg = static_cast<std::uint8_t>(capture_.state());
      r.data = capture_.first_index();
      break;
    case TelemetryCommand::capture_upload:
      r.status = capture_.begin_upload(q.a, q.b);
      r.arg = capture_.state() == protocol::CaptureState::done ? capture_.signal_count() : std::uint8_t{0};
      r.data = capture_.upload_frames_left();
      break;
    case TelemetryCommand::capture_abort:
      capture_.abort();
      r.arg = static_cast<std::uint8_t>(protocol::CaptureState::idle);
      break;
  }
  return r;
}

bool TelemetryServiceCore::next_frame(std::uint32_t& base, protocol::ValueFrame& f) {
  if (telemetry_.next_frame(f, loop_)) {
    base = protocol::kTelemetryBase;
    return true;
  }
  if (capture_.next_frame(f)) {
    base = protocol::kCaptureDataBase;
    return true;
  }
  return false;
}

void TelemetryServiceCore::frame_sent(std::uint32_t base) {
  if (base == protocol::kTelemetryBase) {
    telemetry_.frame_sent();
  } else {
    capture_.frame_sent();
  }
}

}  // namespace hddservo::app

#include <fmt/format.h>

#include <optional>

#include "protocol/param_frames.hpp"
#include "telemetry_cli.hpp"

namespace servoctl {

TelemetryLink::TelemetryLink(const std::string& bus, std::uint8_t node, std::chrono::milliseconds timeout) : node_(node), timeout_(timeout) {
  hal::socketcan::CanSocketOptions o;
  o.filters = {hal::CanFilter{protocol::frame_id(protocol::kParamResponseBase, node), 0x7FF, false},
               hal::CanFilter{protocol::frame_id(protocol::kTelemetryBase, node), 0x7FF, false},
               hal::CanFilter{protocol::frame_id(protocol::kCaptureDataBase, node), 0x7FF, false}};
  can_ = std::make_unique<hal::socketcan::CanSocket>(bus, o);
}

bool TelemetryLink::dispatch(const hal::CanFrame& f, const OnValue& on_value, std::optional<protocol::TelemetryResponse>* response,
                             std::uint8_t seq) {
  if (f.extended) return false;
  if (f.id == protocol::frame_id(protocol::kTelemetryBase, node_) || f.id == protocol::frame_id(protocol::kCaptureDataBase, node_)) {
    protocol::ValueFrame v;
    if (protocol::decode(f.data.data(), f.length, v) != protocol::DecodeError::none) return false;
    if (on_value) on_value(f.id - node_, v);
    return true;
  }
  if (response && f.id == protocol::frame_id(protocol::kParamResponseBase, node_)) {
    protocol::TelemetryResponse r;
    if (protocol::decode(f.data.data(), f.length, r) == protocol::DecodeError::none && r.seq == seq) *response = r;
  }
  return false;
}

protocol::TelemetryResponse TelemetryLink::ask(protocol::TelemetryRequest q, const OnValue& on_value) {
  q.seq = ++seq_;
  hal::CanFrame f{};
  f.id = protocol::frame_id(protocol::kParamRequestBase, node_);
  f.length = protocol::encode(q, f.data.data());
  if (can_->send(f) != hal::CanSendStatus::ok) throw NoAnswer(fmt::format("{}: could not send the request", can_->interface_name()));
  const auto deadline = std::chrono::steady_clock::now() + timeout_;
  std::optional<protocol::TelemetryResponse> r;
  while (!r) {
    const auto left = deadline - std::chrono::steady_clock::now();
    hal::CanFrame in;
    if (left <= std::chrono::nanoseconds::zero() || !can_->receive_wait(in, std::chrono::duration_cast<std::chrono::nanoseconds>(left)))
      throw NoAnswer(fmt::format("no answer from node {} on {} within {} ms: is the drive (servo-fw) running?", node_, can_->interface_name(),
                                 timeout_.count()));
    dispatch(in, on_value, &r, q.seq);
  }
  return *r;
}

void TelemetryLink::receive_for(std::chrono::nanoseconds wait, const OnValue& on_value, std::chrono::nanoseconds quiet) {
  const auto deadline = std::chrono::steady_clock::now() + wait;
  for (;;) {
    auto left = deadline - std::chrono::steady_clock::now();
    if (left <= std::chrono::nanoseconds::zero()) return;
    if (left > quiet) left = quiet;
    hal::CanFrame in;
    if (!can_->receive_wait(in, std::chrono::duration_cast<std::chrono::nanoseconds>(left))) {
      if (quiet != std::chrono::nanoseconds::max()) return;
      continue;
    }
    dispatch(in, on_value, nullptr, 0);
  }
}

void add_telemetry_commands(CLI::App& app, TelemetryCli& cli) {
  cli.stream = app.add_subcommand("stream", "cyclic telemetry of chosen signals into a CSV (user units)");
  cli.stream->add_option("--csv", cli.csv, "output file")->required();
  cli.stream->add_option("--signals", cli.signals, "comma-separated: e,x,x_d,u,sigma_hat,m_hat,phi_hat,w_hat_max,faults,generation")
      ->capture_default_str();
  cli.stream->add_option("--decimation", cli.decimation, "every Nth sample (1..65535)")->capture_default_str();
  cli.stream->add_option("--duration", cli.duration_s, "seconds of streaming")->capture_default_str()->check(CLI::PositiveNumber);
  cli.capture = app.add_subcommand("capture", "triggered capture at the full 10 kHz, uploaded into a CSV (user units)");
  cli.capture->add_option("--csv", cli.csv, "output file")->required();
  cli.capture->add_option("--signals", cli.signals, "comma-separated: e,x,x_d,u,sigma_hat,m_hat,phi_hat,faults,generation")
      ->capture_default_str();
  cli.capture->add_option("--samples", cli.samples, "samples to record (the buffer holds 16384 / signals)")->capture_default_str();
  cli.capture->add_option("--trigger", cli.trigger,
                          "now | step[:LEVEL_um] (reference edge, default 0.25 um) | rising:SIGNAL:LEVEL | falling:SIGNAL:LEVEL (user units)")
      ->capture_default_str();
  cli.capture->add_option("--wait", cli.wait_s, "give up when the trigger has not come after this many seconds")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
}

}  // namespace servoctl

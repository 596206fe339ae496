#include <fmt/format.h>

#include <optional>

#include "protocol/param_frames.hpp"
#include "telemetry_cli.hpp"

namespace servoctl {

TelemetryLink::TelemetryLink(const std::string& bus, std::uint8_t node, std::chrono::milliseconds timeout)
    : node_(node), timeout_(timeout) {
  hal::socketcan::CanSocketOptions o;
  o.filters = {hal::CanFilter{protocol::frame_id(protocol::kParamResponseBase, node), 0x7FF, false},
               hal::CanFilter{protocol::frame_id(protocol::kTelemetryBase, node), 0x7FF, false},
               hal::CanFilter{protocol::frame_id(protocol::kCaptureDataBase, node), 0x7FF, false}};
  try {
    can_ = std::make_unique<hal::socketcan::CanSocket>(bus, o);
  } catch (const std::exception& e) {
    throw hostlib::NoCan(e.what());
  }
}

bool TelemetryLink::dispatch(const hal::CanFrame& f, const OnValue& on_value,
                             std::optional<protocol::TelemetryResponse>* response, std::uint8_t seq) {
  if (f.extended) return false;
  if (f.id == protocol::frame_id(protocol::kTelemetryBase, node_) ||
      f.id == protocol::frame_id(protocol::kCaptureDataBase, node_)) {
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
  std::optional<protocol::TelemetryResponse> r;
  // Data frames arriving meanwhile are dispatched to on_value, not dropped.
  send_and_wait(*can_, f, node_, timeout_, [&](const hal::CanFrame& in) {
    dispatch(in, on_value, &r, q.seq);
    return r.has_value();
  });
  return *r;
}

void TelemetryLink::receive_for(std::chrono::nanoseconds wait, const OnValue& on_value,
                                std::chrono::nanoseconds quiet) {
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
  cli.stream->add_option("--out", cli.out, "output CSV (docs/csv.md)")->required()->check(hostlib::output_file());
  cli.stream->add_option("--signals", cli.signals,
                         "comma-separated: e,x,x_d,u,sigma_hat,m_hat,phi_hat,w_hat_max,faults,generation");
  cli.stream->add_option("--decimation", cli.decimation, "every Nth sample (1..65535)");
  cli.stream->add_option("--duration-s", cli.duration_s, "time to stream")->check(hostlib::in_range(1e-3, 86400, "s"));
  cli.capture = app.add_subcommand("capture", "triggered capture at the full 10 kHz, uploaded into a CSV (user units)");
  cli.capture->add_option("--out", cli.out, "output CSV (docs/csv.md)")->required()->check(hostlib::output_file());
  cli.capture->add_option("--signals", cli.signals,
                          "comma-separated: e,x,x_d,u,sigma_hat,m_hat,phi_hat,faults,generation");
  cli.capture->add_option("--samples", cli.samples, "samples to record (the buffer holds 16384 / signals)");
  cli.capture->add_option("--trigger", cli.trigger,
                          "now | step[:LEVEL_um] (reference edge, default 0.25 um) | rising:SIGNAL:LEVEL | "
                          "falling:SIGNAL:LEVEL (user units)");
  cli.capture
      ->add_option("--wait-s", cli.wait_s, "give up when the trigger and the recording have not come after this long")
      ->check(hostlib::in_range(1e-3, 86400, "s"));
}

}  // namespace servoctl

// servoctl stream / capture (stream.cpp, capture.cpp): telemetry and triggered capture over CAN,
// user units in the CSV header. main.cpp registers the subcommands and hands over when one of
// them was given.
#pragma once

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "hal/socketcan/can_socket.hpp"
#include "drive.hpp"  // NoAnswer, Refused
#include "hil/telemetry_client.hpp"
#include "protocol/telemetry_frames.hpp"

namespace servoctl {
using namespace hddservo;

struct TelemetryCli {
  CLI::App* stream = nullptr;
  CLI::App* capture = nullptr;
  std::string out, signals = "e,u";
  int decimation = 20;
  double duration_s = 1.0;
  int samples = 1000;
  std::string trigger = "now";
  double wait_s = 10.0;
};

void add_telemetry_commands(CLI::App& app, TelemetryCli& cli);
// Exit status as servoctl's (hostlib/cli.hpp): 0 ok, 1 refused, 2 bad arguments, 3 no answer / no
// data, 4 CAN setup, 5 frames lost or inconsistent (the CSV is written, missing values empty).
int run_stream(const TelemetryCli& cli, const std::string& bus, std::uint8_t node, std::chrono::milliseconds timeout);
int run_capture(const TelemetryCli& cli, const std::string& bus, std::uint8_t node, std::chrono::milliseconds timeout);

class TelemetryLink;

// One capture: ARM (with the level first for a triggered one), wait for done (progress on stderr
// if asked), INDEX, the upload in chunks (a chunk with gaps asked again, up to 4 times).
struct CaptureRequest {
  std::uint16_t mask = 0;
  std::uint16_t samples = 0;
  protocol::Trigger trigger = protocol::Trigger::now;
  protocol::Signal trigger_signal = protocol::Signal::k;
  std::int32_t level = 0;
  double wait_s = 10.0;
  std::string signals, trigger_text = "now";  // for the messages
};
struct CaptureResult {
  std::unique_ptr<hil::CaptureAssembler> data;
  std::uint32_t first_index = 0;
  std::uint32_t capacity = 0;  // samples of this mask the drive holds
  std::uint32_t retries = 0, missing = 0;
};
// Throws Refused (the drive said no), NoAnswer (no answer, or no recording within wait_s).
CaptureResult capture_signals(TelemetryLink& link, const CaptureRequest& request, const char* who, bool progress);

// The drive's telemetry commands and data frames on one socket.
class TelemetryLink {
 public:
  TelemetryLink(const std::string& bus, std::uint8_t node, std::chrono::milliseconds timeout);
  using OnValue = std::function<void(std::uint32_t base, const protocol::ValueFrame&)>;
  // Sends the request and waits for its answer (send_and_wait); data frames arriving meanwhile go
  // to on_value. Throws hostlib::NoCan from the constructor when the interface cannot be opened.
  protocol::TelemetryResponse ask(protocol::TelemetryRequest q, const OnValue& on_value);
  // Data frames for up to `wait` (returns early after `quiet` without any frame, if given).
  void receive_for(std::chrono::nanoseconds wait, const OnValue& on_value,
                   std::chrono::nanoseconds quiet = std::chrono::nanoseconds::max());
  std::uint8_t node() const { return node_; }

 private:
  bool dispatch(const hal::CanFrame& f, const OnValue& on_value, std::optional<protocol::TelemetryResponse>* response,
                std::uint8_t seq);
  std::unique_ptr<hal::socketcan::CanSocket> can_;
  std::uint8_t node_;
  std::chrono::milliseconds timeout_;
  std::uint8_t seq_ = 0;
};

}  // namespace servoctl

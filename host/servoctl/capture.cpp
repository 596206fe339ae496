// servoctl capture: CAPTURE_LEVEL + CAPTURE_ARM, wait for the trigger and the recording (progress
// on stderr), then upload in chunks; every (sample, signal) is checked and a chunk with gaps is
// asked for again.
#include <fmt/format.h>

#include <thread>

#include "hil/telemetry_client.hpp"
#include "hostlib/number.hpp"
#include "hostlib/output_file.hpp"
#include "telemetry_cli.hpp"

namespace servoctl {
namespace {
using protocol::CaptureState;
using protocol::Signal;
using protocol::TelemetryCommand;
using protocol::Trigger;

struct TriggerSpec {
  Trigger kind = Trigger::now;
  Signal signal = Signal::k;
  std::int32_t level = 0;
};

double parse_number(const std::string& text, const std::string& what) {
  const std::optional<double> v = hostlib::parse_number(text);
  if (!v || !std::isfinite(*v)) throw std::invalid_argument(fmt::format("{}: '{}' is not a number", what, text));
  return *v;
}

// now | step[:LEVEL_um] | rising:SIGNAL:LEVEL | falling:SIGNAL:LEVEL
TriggerSpec parse_trigger(const std::string& spec) {
  std::vector<std::string> p;
  std::stringstream ss(spec);
  for (std::string s; std::getline(ss, s, ':');) p.push_back(s);
  TriggerSpec t;
  if (p.size() == 1 && p[0] == "now") return t;
  if (!p.empty() && p[0] == "step" && p.size() <= 2) {
    t.kind = Trigger::step;
    const double level = p.size() == 2 ? parse_number(p[1], "--trigger step level") : 0.25;
    if (level <= 0)
      throw std::invalid_argument(fmt::format("--trigger step:{}: the reference jump must be above 0 um", p[1]));
    t.level = hil::raw_value(Signal::x_d, level);
    return t;
  }
  if (p.size() == 3 && (p[0] == "rising" || p[0] == "falling")) {
    t.kind = p[0] == "rising" ? Trigger::rising : Trigger::falling;
    const std::uint16_t m = hil::signal_mask(p[1], true);
    if (protocol::popcount16(m) != 1) throw std::invalid_argument(fmt::format("--trigger {}: one signal", spec));
    t.signal = hil::signals_of(m)[0];
    t.level = hil::raw_value(t.signal, parse_number(p[2], "--trigger level"));
    return t;
  }
  throw std::invalid_argument(
      fmt::format("--trigger '{}': expected now, step[:LEVEL_um], rising:SIGNAL:LEVEL or falling:SIGNAL:LEVEL", spec));
}

const char* state_name(std::uint8_t s) {
  switch (static_cast<CaptureState>(s)) {
    case CaptureState::idle:
      return "idle";
    case CaptureState::armed:
      return "armed, waiting for the trigger";
    case CaptureState::recording:
      return "recording";
    case CaptureState::done:
      return "done";
  }
  return "?";
}
}  // namespace

int run_capture(const TelemetryCli& cli, const std::string& bus, std::uint8_t node, std::chrono::milliseconds timeout) {
  std::uint16_t mask = 0;
  TriggerSpec trig;
  try {
    mask = hil::signal_mask(cli.signals, true);
    if (cli.samples < 1 || cli.samples > 65535)
      throw std::invalid_argument(fmt::format("--samples {}: must be 1..65535", cli.samples));
    trig = parse_trigger(cli.trigger);
  } catch (const std::exception& e) {
    fmt::print(stderr, "servoctl capture: {}\n", e.what());
    return hostlib::code(hostlib::Exit::bad_input);
  }
  std::unique_ptr<TelemetryLink> link;
  try {
    link = std::make_unique<TelemetryLink>(bus, node, timeout);
  } catch (...) {
    return exit_code_for_current_exception();  // NoCan: 4
  }
  try {
    const CaptureRequest request{mask,        static_cast<std::uint16_t>(cli.samples),
                                 trig.kind,   trig.signal,
                                 trig.level,  cli.wait_s,
                                 cli.signals, cli.trigger};
    const CaptureResult got = capture_signals(*link, request, "capture", true);
    hostlib::write_file_atomically(cli.out, got.data->csv(got.first_index));
    fmt::print(stderr,
               "servoctl capture: {} samples from index {} into {}; {} chunk(s) asked again, {} sample(s) missing, {} "
               "inconsistent frame(s)\n",
               cli.samples, got.first_index, cli.out, got.retries, got.missing, got.data->inconsistent());
    return hostlib::code(got.missing || got.data->inconsistent() ? hostlib::Exit::data_lost : hostlib::Exit::ok);
  } catch (...) {
    return exit_code_for_current_exception();
  }
}

CaptureResult capture_signals(TelemetryLink& link_ref, const CaptureRequest& r, const char* who, bool progress) {
  TelemetryLink* link = &link_ref;
  const std::uint16_t mask = r.mask;
  const std::uint16_t samples = r.samples;
  const auto n_signals = static_cast<std::uint32_t>(protocol::popcount16(mask));
  CaptureResult result;
  result.data = std::make_unique<hil::CaptureAssembler>(mask, samples);
  hil::CaptureAssembler& got = *result.data;
  const TelemetryLink::OnValue on_value = [&](std::uint32_t base, const protocol::ValueFrame& v) {
    if (base == protocol::kCaptureDataBase) got.add(v);
  };
  {
    if (r.trigger != Trigger::now) {
      const auto l = link->ask({TelemetryCommand::capture_level, 0, 0, 0, 0, 0, r.level}, on_value);
      if (l.status != params::ParamStatus::ok)
        throw Refused(fmt::format("{}: refused: capture level: {}", who, params::to_string(l.status)));
    }
    const auto a = link->ask({TelemetryCommand::capture_arm, 0, mask, samples, static_cast<std::uint8_t>(r.trigger),
                              static_cast<std::uint8_t>(r.trigger_signal), 0},
                             on_value);
    result.capacity = a.data;
    if (a.status == params::ParamStatus::out_of_range)
      throw Refused(
          fmt::format("{}: refused: {} samples of {} signal(s) do not fit the drive's capture buffer (at most {} "
                      "samples of {} signal(s))",
                      who, samples, n_signals, a.data, n_signals));
    if (a.status != params::ParamStatus::ok)
      throw Refused(fmt::format("{}: refused: {} (signals {}, trigger {})", who, params::to_string(a.status), r.signals,
                                r.trigger_text));
    if (progress)
      fmt::print(stderr, "servoctl {}: armed: {} samples of {} at 10 kHz, trigger {}\n", who, samples, r.signals,
                 r.trigger_text);
    // Wait for the trigger and the recording.
    const auto give_up =
        std::chrono::steady_clock::now() + std::chrono::nanoseconds(static_cast<std::int64_t>(r.wait_s * 1e9));
    std::uint8_t last_state = 0xFF;
    std::uint32_t last_shown = 0;
    for (;;) {
      const auto s = link->ask({TelemetryCommand::capture_status, 0, 0, 0, 0, 0, 0}, on_value);
      if (progress && (s.arg != last_state || s.data >= last_shown + samples / 10u + 1u)) {
        fmt::print(stderr, "servoctl {}: {}, {}/{} samples\n", who, state_name(s.arg), s.data, samples);
        last_state = s.arg;
        last_shown = s.data;
      }
      if (s.arg == static_cast<std::uint8_t>(CaptureState::done)) break;
      if (s.arg == static_cast<std::uint8_t>(CaptureState::idle))
        throw Refused(fmt::format("{}: the drive reports no capture (aborted by someone else?)", who));
      if (std::chrono::steady_clock::now() > give_up) {
        (void)link->ask({TelemetryCommand::capture_abort, 0, 0, 0, 0, 0, 0}, on_value);
        throw NoAnswer(
            fmt::format("{}: {} after {:.1f} s (the drive runs no samples, or the trigger never came); aborted", who,
                        state_name(s.arg), r.wait_s));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    result.first_index = link->ask({TelemetryCommand::capture_index, 0, 0, 0, 0, 0, 0}, on_value).data;
    // Upload in chunks of at most 128 frames (a receive queue holds them); a chunk with gaps again.
    const std::uint32_t chunk = std::max<std::uint32_t>(1, 128 / n_signals);
    std::uint32_t shown = 0;
    for (std::uint32_t first = 0; first < samples;) {
      const std::uint32_t count = std::min<std::uint32_t>(chunk, samples - first);
      bool complete = false;
      for (int attempt = 0; attempt < 4 && !complete; ++attempt) {
        if (attempt > 0) ++result.retries;
        const auto u = link->ask({TelemetryCommand::capture_upload, 0, static_cast<std::uint16_t>(first),
                                  static_cast<std::uint16_t>(count), 0, 0, 0},
                                 on_value);
        if (u.status != params::ParamStatus::ok)
          throw Refused(fmt::format("{} upload: refused: {}", who, params::to_string(u.status)));
        // Until every frame of the chunk is in, or 200 ms without any.
        for (int quiet = 0; quiet < 10 && got.missing_in(first, count) > 0; ++quiet)
          link->receive_for(std::chrono::milliseconds(20), on_value, std::chrono::milliseconds(20));
        complete = got.missing_in(first, count) == 0;
      }
      first += count;
      if (progress && (first >= shown + samples / 4u || first == samples)) {
        fmt::print(stderr, "servoctl {}: uploaded {}/{} samples\n", who, first, samples);
        shown = first;
      }
    }
    result.missing = got.missing_in(0, samples);
  }
  return result;
}

}  // namespace servoctl

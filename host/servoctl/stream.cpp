// servoctl stream: STREAM_START, collect TELEMETRY frames for --duration-s, STREAM_STOP, CSV.
#include <fmt/format.h>

#include "hil/telemetry_client.hpp"
#include "hostlib/output_file.hpp"
#include "telemetry_cli.hpp"

namespace servoctl {

int run_stream(const TelemetryCli& cli, const std::string& bus, std::uint8_t node, std::chrono::milliseconds timeout) {
  std::uint16_t mask = 0;
  try {
    mask = hil::signal_mask(cli.signals, false);
    if (cli.decimation < 1 || cli.decimation > 65535)
      throw std::invalid_argument(fmt::format("--decimation {}: must be 1..65535 (every Nth sample)", cli.decimation));
  } catch (const std::exception& e) {
    fmt::print(stderr, "servoctl stream: {}\n", e.what());
    return hostlib::code(hostlib::Exit::bad_input);
  }
  const auto decimation = static_cast<std::uint16_t>(cli.decimation);
  std::unique_ptr<TelemetryLink> link;
  try {
    link = std::make_unique<TelemetryLink>(bus, node, timeout);
  } catch (...) {
    return exit_code_for_current_exception();  // NoCan: 4
  }
  hil::StreamAssembler stream(mask, decimation);
  stream.limit_rows(hil::stream_row_limit(cli.duration_s, decimation));
  bool started = false;
  const TelemetryLink::OnValue on_value = [&](std::uint32_t base, const protocol::ValueFrame& v) {
    // Frames before the START answer belong to an earlier stream.
    if (started && base == protocol::kTelemetryBase) stream.add(v);
  };
  std::uint64_t produced = 0;
  try {
    const auto r = link->ask({protocol::TelemetryCommand::stream_start, 0, mask, decimation, 0, 0, 0}, on_value);
    if (r.status == params::ParamStatus::out_of_range &&
        r.arg != 0)  // the drive's bus budget (protocol/telemetry_frames.hpp)
      throw Refused(
          fmt::format("stream: refused: {} every {} samples is {:.0f} frames/s, over the drive's bus budget "
                      "(half of the CAN bit rate); use --decimation {} or more, or fewer --signals",
                      cli.signals, cli.decimation, r.arg * 1e4 / cli.decimation, r.data));
    if (r.status != params::ParamStatus::ok)
      throw Refused(fmt::format("stream: refused: {} (signals {}, decimation {})", params::to_string(r.status),
                                cli.signals, cli.decimation));
    started = true;
    fmt::print(stderr, "servoctl stream: {} every {} samples ({:.1f} Hz), {} frames per sample, for {:.1f} s\n",
               cli.signals, cli.decimation, 1e4 / cli.decimation, r.arg, cli.duration_s);
    link->receive_for(std::chrono::nanoseconds(static_cast<std::int64_t>(cli.duration_s * 1e9)), on_value);
    const auto s = link->ask({protocol::TelemetryCommand::stream_stop, 0, 0, 0, 0, 0, 0}, on_value);
    produced = s.data;
    // Frames already on their way when STOP was answered.
    link->receive_for(std::chrono::milliseconds(50), on_value, std::chrono::milliseconds(20));
  } catch (...) {
    return exit_code_for_current_exception();
  }
  stream.finish(produced);
  try {
    hostlib::write_file_atomically(cli.out, hil::telemetry_csv(stream.rows(), mask));
  } catch (const std::exception& e) {
    fmt::print(stderr, "servoctl: {}\n", e.what());
    return hostlib::code(hostlib::Exit::bad_input);
  }
  fmt::print(stderr, "servoctl stream: {} samples into {}; {} frames received, {} lost, {} inconsistent\n",
             stream.rows().size(), cli.out, stream.received(), stream.lost(), stream.inconsistent());
  if (produced == 0) {
    fmt::print(stderr, "servoctl stream: no telemetry: is the drive running samples (a plant or the sample timer)?\n");
    return hostlib::code(hostlib::Exit::no_answer);
  }
  return hostlib::code(stream.lost() || stream.inconsistent() ? hostlib::Exit::data_lost : hostlib::Exit::ok);
}

}  // namespace servoctl

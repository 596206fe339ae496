// can-bus-load: bus load of this project's HIL traffic (or any table) on classic CAN and CAN FD,
// with worst-case bit stuffing. Formulas and sources: bus_load.hpp, docs/socketcan.md.
//
//   can-bus-load                                   # 1 node, SAMPLE+COMMAND at 10 kHz, HEARTBEAT, servoctl stream's default
//   can-bus-load --nodes 2 --data-bit-rate 8M --telemetry-signals 4 --telemetry-decimation 10
//   can-bus-load --no-hil --frame PARAM:8:100 --frame BULK:64:2000:ext --markdown
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cmath>
#include <sstream>

#include "bus_load.hpp"
#include "hostlib/cli.hpp"
#include "hostlib/number.hpp"

namespace bl = hddservo::busload;

int main(int argc, char** argv) {
  CLI::App app{"Bus load of a CAN traffic table on classic CAN and CAN FD (worst-case bit stuffing)"};
  hddservo::hostlib::setup_cli(app);
  int nodes = 1;
  double sample_rate = 10000, heartbeat_rate = 10, target = 80;
  int telemetry_signals = 2, telemetry_decimation = 20;  // servoctl stream without options: e, u every 20th
  std::string nominal = "1M", data = "5M", stuffing = "worst";
  bool markdown = false, no_hil = false;
  std::vector<std::string> frames;
  app.add_option("--nodes", nodes, "drives sharing the bus")->check(CLI::Range(1, 15))->capture_default_str();
  app.add_option("--sample-rate-hz", sample_rate, "SAMPLE and COMMAND rate per node, Hz")
      ->check(CLI::Range(1.0, 1e6))
      ->capture_default_str();
  app.add_option("--heartbeat-rate-hz", heartbeat_rate, "HEARTBEAT rate per node, Hz")
      ->check(CLI::Range(0.0, 1e4))
      ->capture_default_str();
  app.add_option("--telemetry-signals", telemetry_signals,
                 "signals streamed per node (TELEMETRY 0x380+n, 8-byte frames: 1 + signals per group; 0: none)")
      ->check(CLI::Range(0, 10))
      ->capture_default_str();
  app.add_option("--telemetry-decimation", telemetry_decimation, "a telemetry group every Nth sample")
      ->check(CLI::Range(1, 65535))
      ->capture_default_str();
  app.add_option("--nominal-bit-rate", nominal, "nominal (arbitration) bit rate, bit/s with a k or M suffix: 500k, 1M")
      ->capture_default_str();
  app.add_option("--data-bit-rate", data, "CAN FD data-phase bit rate, bit/s with a k or M suffix: 2M, 5M, 8M")
      ->capture_default_str();
  app.add_option("--stuffing", stuffing, "dynamic bit stuffing: worst or none")
      ->check(CLI::IsMember({"worst", "none"}))
      ->capture_default_str();
  app.add_option("--target-load-percent", target, "design limit for the required FD data rate, percent")
      ->check(CLI::Range(1.0, 100.0))
      ->capture_default_str();
  app.add_option("--frame", frames, "extra traffic NAME:BYTES:RATE_HZ[:ext] (repeatable)");
  app.add_flag("--no-hil", no_hil, "leave out the default HIL traffic");
  app.add_flag("--markdown", markdown, "markdown table (for docs)");
  if (const auto status = hddservo::hostlib::parse_cli(app, argc, argv)) return *status;

  try {
    std::vector<bl::TrafficEntry> traffic;
    if (!no_hil) traffic = bl::hil_traffic(nodes, sample_rate, heartbeat_rate, telemetry_signals, telemetry_decimation);
    for (const std::string& spec : frames) {
      std::vector<std::string> parts;
      std::stringstream ss(spec);
      for (std::string p; std::getline(ss, p, ':');) parts.push_back(p);
      if (parts.size() < 3 || parts.size() > 4 || (parts.size() == 4 && parts[3] != "ext"))
        throw std::invalid_argument("--frame '" + spec + "': expected NAME:BYTES:RATE_HZ[:ext]");
      bl::TrafficEntry e;
      e.name = parts[0];
      e.id = parts.size() == 4 ? "(29-bit)" : "";
      const auto bytes = hddservo::hostlib::parse_number(parts[1]);
      if (!bytes || *bytes != std::floor(*bytes) || *bytes < 0 || *bytes > 64)
        throw std::invalid_argument("--frame '" + spec + "': BYTES '" + parts[1] + "' is not a payload length 0..64");
      const auto rate_hz = hddservo::hostlib::parse_number(parts[2]);
      if (!rate_hz || !(*rate_hz > 0) || !std::isfinite(*rate_hz))
        throw std::invalid_argument("--frame '" + spec + "': RATE_HZ '" + parts[2] + "' is not a rate above 0 Hz");
      e.payload = static_cast<int>(*bytes);
      e.rate_hz = *rate_hz;
      e.extended = parts.size() == 4;
      traffic.push_back(e);
    }
    if (traffic.empty()) throw std::invalid_argument("no traffic (--no-hil without --frame)");
    const bl::BusRates rates{bl::parse_rate(nominal), bl::parse_rate(data)};
    const auto report =
        bl::compute_load(traffic, rates, stuffing == "worst" ? bl::Stuffing::worst_case : bl::Stuffing::none);
    fmt::print("{}", bl::render_report(report, markdown, target / 100.0));
  } catch (...) {
    return hddservo::hostlib::exit_code_for_current_exception("can-bus-load");
  }
  return 0;
}

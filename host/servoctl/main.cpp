// servoctl: tune a drive over CAN, in user units.
//
//   servoctl [--bus vcan0] [--node 1] list
//   servoctl get NAME [--staged]
//   servoctl set NAME VALUE          (staged; `commit` applies the whole staged set at a sample boundary;
//                                     VALUE in user units, or a name: set controller pid)
//   servoctl commit | rollback | discard
//   servoctl unlock --key-file drive.key [--device-id N] | lock | status
//   servoctl stream --out FILE [--signals e,u] [--decimation 20] [--duration-s 1]   (stream.cpp)
//   servoctl capture --out FILE [--signals e,u] [--samples 1000] [--trigger now]    (capture.cpp)
//   servoctl save | load | defaults   (load and defaults stage a set; commit applies it)
//   servoctl mode controller off|pid|nn | start pid|nn | stop | reference TYPE [--amplitude-um A]
//            [--freq-hz F] [--offset-um O] | adaptation freeze|resume|reset
//   servoctl frf --out frf.csv [--png bode.png] [--amplitude-v 0.02] [--fmin-hz 20 --fmax-hz 3000]  (frf.cpp)
//
// The parameter metadata (name, unit, Q format, limits) is read from the drive itself (DESCRIBE),
// so servoctl converts user units with the drive's own table, whatever firmware it runs. The table
// is cached under the hash the drive reports (STATE which = 2; table_cache.hpp): a call then costs a
// few frames; --no-table-cache reads it afresh.
// Exit status (hostlib/cli.hpp): 0 ok; 1 the drive refused (the reason is printed); 2 bad
// arguments; 3 no answer; 4 CAN setup failed; 5 telemetry frames lost.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "drive.hpp"
#include "hal/socketcan/can_socket.hpp"
#include "params/param_table.hpp"
#include "protocol/frames.hpp"
#include "protocol/param_frames.hpp"
#include "telemetry_cli.hpp"

using namespace servoctl;

int main(int argc, char** argv) {
  CLI::App app{"servoctl: tune a drive over CAN (user units in and out)"};
  hostlib::setup_cli(app);
  std::string bus = "vcan0";
  int node = 1;
  int timeout_ms = 500;
  app.add_option("--bus", bus, "CAN interface");
  app.add_option("--node", node, "drive node id 1..15")->check(hostlib::in_range(1, 15));
  app.add_option("--timeout-ms", timeout_ms, "how long to wait for each answer")
      ->check(hostlib::in_range(1, 600000, "ms"));
  bool no_table_cache = false;
  app.add_flag("--no-table-cache", no_table_cache,
               "read the parameter table from the drive, not from the cache (see HDDSERVO_CACHE_DIR)");
  app.require_subcommand(1);
  auto* list = app.add_subcommand("list", "every parameter: name, value, unit, limits, default");
  std::string name, value_text;
  bool staged = false;
  auto* get = app.add_subcommand("get", "read a parameter (active set, or --staged)");
  get->add_option("NAME", name)->required();
  get->add_flag("--staged", staged, "the staged value instead of the active one");
  auto* set = app.add_subcommand(
      "set", "stage a value in user units, or a name for a choice: set controller pid (commit applies it)");
  set->add_option("NAME", name)->required();
  set->add_option("VALUE", value_text)->required();
  auto* commit = app.add_subcommand("commit", "apply the staged set at the next sample boundary");
  auto* rollback = app.add_subcommand("rollback", "back to the set before the last commit");
  auto* discard = app.add_subcommand("discard", "drop staged changes");
  SecurityCommands security_commands;
  security_commands.add(app);
  servoctl::TelemetryCli telemetry;
  servoctl::add_telemetry_commands(app, telemetry);
  StoreCommands store_commands;
  store_commands.add(app);
  ModeCommands mode_commands;
  mode_commands.add(app);
  FrfCommand frf_command;
  frf_command.add(app);
  if (const auto status = hostlib::parse_cli(app, argc, argv)) return *status;
  if (telemetry.stream->parsed() || telemetry.capture->parsed()) {
    const auto n = static_cast<std::uint8_t>(node);
    return telemetry.stream->parsed() ? servoctl::run_stream(telemetry, bus, n, std::chrono::milliseconds(timeout_ms))
                                      : servoctl::run_capture(telemetry, bus, n, std::chrono::milliseconds(timeout_ms));
  }

  std::unique_ptr<hal::socketcan::CanSocket> can;
  try {
    hal::socketcan::CanSocketOptions o;
    o.filters = {
        hal::CanFilter{protocol::frame_id(protocol::kParamResponseBase, static_cast<std::uint8_t>(node)), 0x7FF, false},
        hal::CanFilter{protocol::frame_id(security::kChallengeBase, static_cast<std::uint8_t>(node)), 0x7FF, false}};
    can = std::make_unique<hal::socketcan::CanSocket>(bus, o);
  } catch (const std::exception& e) {
    fmt::print(stderr, "servoctl: {}\n", e.what());
    return hostlib::code(hostlib::Exit::no_can);
  }
  Drive drive(*can, static_cast<std::uint8_t>(node), std::chrono::milliseconds(timeout_ms));
  if (!no_table_cache) drive.set_table_cache(table_cache_dir());
  try {
    if (security_commands.run(drive) || store_commands.run(drive) || mode_commands.run(drive) ||
        frf_command.run(drive, bus, static_cast<std::uint8_t>(node), std::chrono::milliseconds(timeout_ms))) {
    } else if (list->parsed()) {
      fmt::print("{:<22} {:<20} {:<26} {}\n", "name", "value", "range", "default");
      for (const auto& p : drive.table()) {
        const auto v =
            static_cast<std::int32_t>(Drive::ok(drive.ask({ParamCommand::read, 0, p.id, 0, 0}), "read").data);
        fmt::print("{:<22} {:<20} {:<26} {}\n", p.name, shown(p, v),
                   fmt::format("[{:.6g}, {:.6g}]", user(p, p.min), user(p, p.max)), shown(p, p.def));
      }
    } else if (get->parsed()) {
      const auto& p = drive.find(name);
      const auto r =
          Drive::ok(drive.ask({ParamCommand::read, 0, p.id, static_cast<std::uint8_t>(staged ? 1 : 0), 0}), "read");
      fmt::print("{} = {}\n", p.name, shown(p, static_cast<std::int32_t>(r.data)));
    } else if (set->parsed()) {
      const auto& p = drive.find(name);
      const auto r = drive.ask({ParamCommand::write, 0, p.id, 0, parse_value(p, value_text)});
      Drive::ok(r, fmt::format("set {}", p.name).c_str());
      fmt::print("{} staged = {} (commit to apply)\n", p.name, shown(p, static_cast<std::int32_t>(r.data)));
    } else if (commit->parsed() || rollback->parsed() || discard->parsed()) {
      const ParamCommand c = commit->parsed()     ? ParamCommand::commit
                             : rollback->parsed() ? ParamCommand::rollback
                                                  : ParamCommand::discard;
      const char* what = commit->parsed() ? "commit" : rollback->parsed() ? "rollback" : "discard";
      const auto r = drive.ask({c, 0, 0, 0, 0});
      if (r.status == params::ParamStatus::wrong_state && r.arg == 0)
        throw Refused(fmt::format(
            "{}: refused: the previous commit has not reached a sample boundary yet (is the loop running?)", what));
      if (r.status != params::ParamStatus::ok && r.arg != 0) {
        for (const auto& p : drive.table())
          if (p.id == r.arg)
            throw Refused(fmt::format("{}: refused: {} ({})", what, params::to_string(r.status), p.name));
      }
      Drive::ok(r, what);
      fmt::print("{}: ok, generation {}\n", what, r.data);
    }
  } catch (...) {
    return exit_code_for_current_exception();
  }
  return 0;
}

// servoctl: tune a drive over CAN, in user units.
//
//   servoctl [--bus vcan0] [--node 1] list
//   servoctl get NAME [--staged]
//   servoctl set NAME VALUE          (staged; `commit` applies the whole staged set at a sample boundary)
//   servoctl commit | rollback | discard
//   servoctl adapt freeze|run|reset
//   servoctl unlock --key-file drive.key [--device-id N] | lock | status
//   servoctl stream --csv FILE [--signals e,u] [--decimation 20] [--duration 1]     (stream.cpp)
//   servoctl capture --csv FILE [--signals e,u] [--samples 1000] [--trigger now]    (capture.cpp)
//   servoctl save | load | defaults   (load and defaults stage a set; commit applies it)
//   servoctl mode controller off|pid|nn | start pid|nn | stop | reference TYPE [--amplitude-um A]
//            [--freq-hz F] [--offset-um O] | adaptation freeze|resume|reset
//
// The parameter metadata (name, unit, Q format, limits) is read from the drive itself (DESCRIBE),
// so servoctl converts user units with the drive's own table, whatever firmware it runs.
// Exit status: 0 ok; 1 the drive refused (the reason is printed); 2 bad arguments; 3 no answer;
// 4 CAN setup failed.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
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
  std::string bus = "vcan0";
  int node = 1;
  int timeout_ms = 500;
  app.add_option("--bus", bus, "CAN interface");
  app.add_option("--node", node, "drive node id 1..15")->check(CLI::Range(1, 15));
  app.add_option("--timeout-ms", timeout_ms, "how long to wait for each answer")->check(CLI::PositiveNumber);
  app.require_subcommand(1);
  auto* list = app.add_subcommand("list", "every parameter: name, value, unit, limits, default");
  std::string name, value_text, adapt_what;
  bool staged = false;
  auto* get = app.add_subcommand("get", "read a parameter (active set, or --staged)");
  get->add_option("NAME", name)->required();
  get->add_flag("--staged", staged, "the staged value instead of the active one");
  auto* set = app.add_subcommand("set", "stage a value in user units (commit applies it)");
  set->add_option("NAME", name)->required();
  set->add_option("VALUE", value_text)->required();
  auto* commit = app.add_subcommand("commit", "apply the staged set at the next sample boundary");
  auto* rollback = app.add_subcommand("rollback", "back to the set before the last commit");
  auto* discard = app.add_subcommand("discard", "drop staged changes");
  auto* adapt = app.add_subcommand("adapt", "adaptation: freeze | run | reset");
  adapt->add_option("WHAT", adapt_what)->required()->check(CLI::IsMember({"freeze", "run", "reset"}));
  SecurityCommands security_commands;
  security_commands.add(app);
  servoctl::TelemetryCli telemetry;
  servoctl::add_telemetry_commands(app, telemetry);
  StoreCommands store_commands;
  store_commands.add(app);
  ModeCommands mode_commands;
  mode_commands.add(app);
  CLI11_PARSE(app, argc, argv);
  if (telemetry.stream->parsed() || telemetry.capture->parsed()) {
    const auto n = static_cast<std::uint8_t>(node);
    return telemetry.stream->parsed() ? servoctl::run_stream(telemetry, bus, n, std::chrono::milliseconds(timeout_ms))
                                      : servoctl::run_capture(telemetry, bus, n, std::chrono::milliseconds(timeout_ms));
  }

  std::unique_ptr<hal::socketcan::CanSocket> can;
  try {
    hal::socketcan::CanSocketOptions o;
    o.filters = {hal::CanFilter{protocol::frame_id(protocol::kParamResponseBase, static_cast<std::uint8_t>(node)), 0x7FF, false},
                 hal::CanFilter{protocol::frame_id(security::kChallengeBase, static_cast<std::uint8_t>(node)), 0x7FF, false}};
    can = std::make_unique<hal::socketcan::CanSocket>(bus, o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "servoctl: %s\n", e.what());
    return 4;
  }
  Drive drive(*can, static_cast<std::uint8_t>(node), std::chrono::milliseconds(timeout_ms));
  try {
    if (security_commands.run(drive) || store_commands.run(drive) || mode_commands.run(drive)) {
    } else if (list->parsed()) {
      std::printf("%-22s %-20s %-26s %s\n", "name", "value", "range", "default");
      for (const auto& p : drive.table()) {
        const auto v = static_cast<std::int32_t>(Drive::ok(drive.ask({ParamCommand::read, 0, p.id, 0, 0}), "read").data);
        std::printf("%-22s %-20s %-26s %s\n", p.name.c_str(), shown(p, v).c_str(),
                    fmt::format("[{:.6g}, {:.6g}]", user(p, p.min), user(p, p.max)).c_str(), shown(p, p.def).c_str());
      }
    } else if (get->parsed()) {
      const auto& p = drive.find(name);
      const auto r = Drive::ok(drive.ask({ParamCommand::read, 0, p.id, static_cast<std::uint8_t>(staged ? 1 : 0), 0}), "read");
      std::printf("%s = %s\n", p.name.c_str(), shown(p, static_cast<std::int32_t>(r.data)).c_str());
    } else if (set->parsed()) {
      const auto& p = drive.find(name);
      std::size_t used = 0;
      double v = 0;
      try {
        v = std::stod(value_text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != value_text.size() || !std::isfinite(v)) throw std::invalid_argument(fmt::format("{}: '{}' is not a number", p.name, value_text));
      const double raw = std::round(std::ldexp(v, p.frac_bits));
      if (raw < p.min || raw > p.max)
        throw std::invalid_argument(fmt::format("{}: {} is outside [{:.6g}, {:.6g}] {}", p.name, value_text, user(p, p.min), user(p, p.max), p.unit));
      const auto r = drive.ask({ParamCommand::write, 0, p.id, 0, static_cast<std::int32_t>(raw)});
      Drive::ok(r, fmt::format("set {}", p.name).c_str());
      std::printf("%s staged = %s (commit to apply)\n", p.name.c_str(), shown(p, static_cast<std::int32_t>(r.data)).c_str());
    } else if (commit->parsed() || rollback->parsed() || discard->parsed()) {
      const ParamCommand c = commit->parsed() ? ParamCommand::commit : rollback->parsed() ? ParamCommand::rollback : ParamCommand::discard;
      const char* what = commit->parsed() ? "commit" : rollback->parsed() ? "rollback" : "discard";
      const auto r = drive.ask({c, 0, 0, 0, 0});
      if (r.status == params::ParamStatus::wrong_state && r.arg == 0)
        throw Refused(fmt::format("{}: refused: the previous commit has not reached a sample boundary yet (is the loop running?)", what));
      if (r.status != params::ParamStatus::ok && r.arg != 0) {
        for (const auto& p : drive.table())
          if (p.id == r.arg) throw Refused(fmt::format("{}: refused: {} ({})", what, params::to_string(r.status), p.name));
      }
      Drive::ok(r, what);
      std::printf("%s: ok, generation %u\n", what, r.data);
    } else if (adapt->parsed()) {
      const std::uint8_t v = adapt_what == "freeze" ? protocol::kAdaptationFreeze : adapt_what == "run" ? protocol::kAdaptationRun : protocol::kAdaptationReset;
      Drive::ok(drive.ask({ParamCommand::mode, 0, protocol::kModeAdaptation, v, 0}), "adapt");
      std::printf("adaptation: %s\n", adapt_what.c_str());
    }
  } catch (...) {
    return exit_code_for_current_exception();
  }
  return 0;
}

// servoctl mode ...: the drive's modes. The controller (off / PID / adaptive NN), start / stop and
// the reference (type, amplitude, frequency, offset) are parameters: servoctl stages them and
// commits them as one set, so they switch together at one sample boundary. It refuses to do so
// while the drive holds other staged, uncommitted changes (they would be committed along), and if
// the drive refuses any write it discards what it staged, so nothing is half-applied.
// Adaptation freeze / resume / reset is the drive's MODE command (applied at the next sample).
#include <cmath>
#include <utility>
#include <vector>

#include "commands.hpp"

namespace servoctl {

std::uint32_t stage_and_commit(Drive& drive, const std::vector<std::pair<std::string, double>>& writes,
                               const char* what) {
  const auto state = drive.ask({ParamCommand::state, 0, protocol::kStateGeneral, 0, 0});
  if (state.status == params::ParamStatus::ok && (state.arg & protocol::kStateStagedChanges))
    throw Refused(fmt::format(
        "{}: refused: the drive holds staged changes that are not committed (servoctl commit or discard first)", what));
  std::vector<std::pair<const Drive::Param*, std::int32_t>> raw;
  for (const auto& [name, v] : writes) {
    const auto& p = drive.find(name);
    raw.emplace_back(&p, raw_value(p, v));
  }
  for (const auto& [p, r] : raw) {
    const auto a = drive.ask({ParamCommand::write, 0, p->id, 0, r});
    if (a.status != params::ParamStatus::ok) {
      (void)drive.ask({ParamCommand::discard, 0, 0, 0, 0});
      throw Refused(fmt::format("{}: refused: {} ({}); nothing applied", what, params::to_string(a.status), p->name));
    }
  }
  const auto c = drive.ask({ParamCommand::commit, 0, 0, 0, 0});
  if (c.status != params::ParamStatus::ok) {
    (void)drive.ask({ParamCommand::discard, 0, 0, 0, 0});
    std::string which;
    for (const auto& p : drive.table())
      if (c.arg != 0 && p.id == c.arg) which = " (" + p.name + ")";
    throw Refused(fmt::format("{}: commit refused: {}{}; nothing applied", what, params::to_string(c.status), which));
  }
  return c.data;
}

namespace {

double law_value(const std::string& law) {
  return law == "off" ? 0 : law == "pid" ? 1 : law == "nn" ? 2 : law == "pid_ff" ? 3 : 4;
}

}  // namespace

void ModeCommands::add(CLI::App& app) {
  mode = app.add_subcommand("mode", "controller, start/stop, reference, adaptation");
  mode->require_subcommand(1);
  controller = mode->add_subcommand("controller", "off | pid | nn | pid_ff | pid_dob (committed at once)");
  controller->add_option("LAW", law)->required()->check(CLI::IsMember({"off", "pid", "nn", "pid_ff", "pid_dob"}));
  start = mode->add_subcommand("start", "run the loop with a controller: pid | nn");
  start->add_option("LAW", law)->required()->check(CLI::IsMember({"pid", "nn", "pid_ff", "pid_dob"}));
  stop = mode->add_subcommand(
      "stop", "controller off (zero VCM current): the stopped state, in which board scaling may change");
  reference = mode->add_subcommand("reference", "reference type and shape (committed as one set)");
  reference->add_option("TYPE", ref_type)->required()->check(CLI::IsMember({"constant", "sine", "square", "step"}));
  reference->add_option(
      "--amplitude-um", amplitude_um,
      "A: sine offset + A sin(pi f t); square / step between offset and offset + A (default: unchanged)");
  reference->add_option("--freq-hz", freq_hz,
                        "f as in the paper: sin(pi f t); the square wave switches every 1/f s (default: unchanged)");
  reference->add_option("--offset-um", offset_um, "offset (default: unchanged)");
  adaptation = mode->add_subcommand("adaptation", "adaptive NN estimates: freeze | resume | reset");
  adaptation->add_option("WHAT", adapt_what)->required()->check(CLI::IsMember({"freeze", "resume", "reset"}));
}

bool ModeCommands::run(Drive& drive) {
  if (!mode->parsed()) return false;
  if (controller->parsed() || start->parsed() || stop->parsed()) {
    const std::string l = stop->parsed() ? "off" : law;
    const char* what = stop->parsed() ? "mode stop" : start->parsed() ? "mode start" : "mode controller";
    const auto g = stage_and_commit(drive, {{"controller", law_value(l)}}, what);
    fmt::print("{}: controller {}, committed as generation {}\n", what, l, g);
  } else if (reference->parsed()) {
    // "step" is the square wave: x_d steps between offset and offset + A every 1/f s.
    const double type = ref_type == "constant" ? 0 : ref_type == "sine" ? 1 : 2;
    std::vector<std::pair<std::string, double>> w{{"ref_type", type}};
    if (amplitude_um) w.emplace_back("ref_amplitude", *amplitude_um);
    if (freq_hz) w.emplace_back("ref_freq", *freq_hz);
    if (offset_um) w.emplace_back("ref_offset", *offset_um);
    const auto g = stage_and_commit(drive, w, "mode reference");
    fmt::print("mode reference: {}, committed as generation {}\n", ref_type, g);
  } else if (adaptation->parsed()) {
    const std::uint8_t v = adapt_what == "freeze"   ? protocol::kAdaptationFreeze
                           : adapt_what == "resume" ? protocol::kAdaptationRun
                                                    : protocol::kAdaptationReset;
    Drive::ok(drive.ask({ParamCommand::mode, 0, protocol::kModeAdaptation, v, 0}), "mode adaptation");
    fmt::print("mode adaptation: {}\n", adapt_what);
  }
  return true;
}

}  // namespace servoctl

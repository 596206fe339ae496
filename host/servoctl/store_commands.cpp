// servoctl save / load / defaults: the drive's parameter storage (docs/persistence.md). SAVE
// writes the active set; LOAD and DEFAULTS only stage a set, which `servoctl commit` applies at a
// sample boundary (or `servoctl discard` drops).
#include "commands.hpp"
#include "persist/param_store.hpp"

namespace servoctl {
namespace {
std::string load_status(std::uint8_t s) {
  if (s == protocol::kNoStorage) return "the drive has no parameter storage (servo-fw --flash FILE)";
  if (s > static_cast<std::uint8_t>(persist::LoadStatus::defaults_flash_error)) return fmt::format("load status {}", s);
  return std::string(persist::to_string(static_cast<persist::LoadStatus>(s)));
}
std::string slot_name(std::uint8_t s) { return s == 0 ? "A" : s == 1 ? "B" : fmt::format("{}", s); }
}  // namespace

void StoreCommands::add(CLI::App& app) {
  save = app.add_subcommand("save", "write the active set to the drive's non-volatile storage");
  load = app.add_subcommand("load", "stage the stored set (commit applies it)");
  defaults =
      app.add_subcommand("defaults", "stage the table defaults (commit applies them; save after that to store them)");
}

bool StoreCommands::run(Drive& drive) {
  if (save->parsed()) {
    const auto r = drive.ask({ParamCommand::save, 0, 0, 0, 0});
    if (r.status == params::ParamStatus::wrong_state) {
      if (r.arg == protocol::kNoStorage)
        throw Refused("save: refused: the drive has no parameter storage (servo-fw --flash FILE)");
      const auto s = static_cast<persist::SaveStatus>(r.arg);
      std::string why(r.arg <= static_cast<std::uint8_t>(persist::SaveStatus::verify_failed) ? persist::to_string(s)
                                                                                             : "unknown save status");
      if (s == persist::SaveStatus::flash_error &&
          r.data <= static_cast<std::uint32_t>(hal::FlashStatus::hardware_error))
        why += fmt::format(" ({})", hal::to_string(static_cast<hal::FlashStatus>(r.data)));
      throw Refused(fmt::format("save: failed: {}; the previously stored set is intact", why));
    }
    Drive::ok(r, "save");
    fmt::print("save: active set stored in slot {}, generation {}\n", slot_name(r.arg), r.data);
    return true;
  }
  if (load->parsed()) {
    const auto r = drive.ask({ParamCommand::load, 0, 0, 0, 0});
    if (r.status == params::ParamStatus::wrong_state)
      throw Refused(fmt::format("load: nothing loaded: {}", load_status(r.arg)));
    Drive::ok(r, "load");
    fmt::print("load: staged the stored set of slot {}, generation {} (commit to apply, discard to drop)\n",
               slot_name(r.arg), r.data);
    return true;
  }
  if (defaults->parsed()) {
    Drive::ok(drive.ask({ParamCommand::defaults, 0, 0, 0, 0}), "defaults");
    fmt::print("defaults: staged the table defaults (commit to apply, discard to drop)\n");
    return true;
  }
  return false;
}

}  // namespace servoctl

// servoctl subcommands beyond the parameter basics of main.cpp, one module per source file. Each
// module adds its subcommands to the CLI and runs the one that was parsed (run() returns false
// when none of its subcommands was). Errors are thrown as in main.cpp: Refused (exit 1),
// std::invalid_argument and friends (exit 2), NoAnswer (exit 3).
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <string>

#include "drive.hpp"

namespace servoctl {

// unlock --key-file F [--device-id N] | lock | status (security_commands.cpp)
struct SecurityCommands {
  CLI::App* unlock = nullptr;
  CLI::App* lock = nullptr;
  CLI::App* status = nullptr;
  std::string key_file;
  long long device_id = -1;
  void add(CLI::App& app);
  bool run(Drive& drive);
};

// save | load | defaults (store_commands.cpp): the drive's non-volatile parameter storage.
struct StoreCommands {
  CLI::App* save = nullptr;
  CLI::App* load = nullptr;
  CLI::App* defaults = nullptr;
  void add(CLI::App& app);
  bool run(Drive& drive);
};

// mode controller off|pid|nn | mode reference sine|square|constant [--amplitude-um A] [--freq-hz F]
// [--offset-um O] | mode start pid|nn | mode stop | mode adaptation freeze|resume|reset
// (mode_commands.cpp). Controller and reference are parameters: staged and committed as one set
// (refused when other staged changes are pending); adaptation is the drive's MODE command.
struct ModeCommands {
  CLI::App* mode = nullptr;
  CLI::App* controller = nullptr;
  CLI::App* reference = nullptr;
  CLI::App* start = nullptr;
  CLI::App* stop = nullptr;
  CLI::App* adaptation = nullptr;
  std::string law, ref_type, adapt_what;
  std::optional<double> amplitude_um, freq_hz, offset_um;
  void add(CLI::App& app);
  bool run(Drive& drive);
};

}  // namespace servoctl

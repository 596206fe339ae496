// servoctl subcommands beyond the parameter basics of main.cpp, one module per source file. Each
// module adds its subcommands to the CLI and runs the one that was parsed (run() returns false
// when none of its subcommands was). Errors are thrown as in main.cpp: Refused (exit 1),
// std::invalid_argument and friends (exit 2), NoAnswer (exit 3).
#pragma once

#include <CLI/CLI.hpp>

#include <chrono>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "drive.hpp"
#include "loop/loop_frf.hpp"

namespace servoctl {

class TelemetryLink;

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

// Stages `writes` (name, value in user units) and commits them as one set; returns the generation
// the next sample runs with. Refused (nothing applied) while the drive holds other staged changes,
// or when a write or the commit is refused (the reason and the parameter named).
std::uint32_t stage_and_commit(Drive& drive, const std::vector<std::pair<std::string, double>>& writes,
                               const char* what);

// frf (frf.cpp): the loop measured on the drive (docs/frf.md): a stepped sine injected at the
// firmware's injection point, each frequency a COMMIT and a capture of e, u and d.
struct FrfCommand {
  CLI::App* frf = nullptr;
  std::string out, png;
  double amplitude_V = 0.1, knee_Hz = 670, amplitude_max_V = 2.0;
  double fmin_Hz = 20, fmax_Hz = 3000, settle_s = 0.05, measure_s = 0.2, wait_s = 30;
  int points = 20, refine = 3;
  // --method chirp: the firmware's periodic chirp fmin -> fmax, `period` samples, averaged over
  // `periods` periods from as many captures as needed (the first one settles)
  std::string method = "sine";
  int period = 4096, periods = 4;
  double chirp_amplitude_V = 1.0;
  void add(CLI::App& app);
  // Needs the telemetry link too (bus, node): run() opens it.
  bool run(Drive& drive, const std::string& bus, std::uint8_t node, std::chrono::milliseconds timeout);
  std::vector<hddservo::loop::FrfPoint> chirp(Drive& drive, TelemetryLink& link, std::uint16_t mask,
                                              std::uint32_t capacity);
};

}  // namespace servoctl

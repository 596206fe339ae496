// What every host tool's command line shares: one exit-code scheme (listed in each --help), defaults
// shown in every --help, CLI11 parse errors mapped to "bad arguments", and range checks whose
// messages print readable bounds with their unit.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace hddservo::hostlib {

// The exit status of every host tool.
enum class Exit : int {
  ok = 0,
  refused = 1,    // the drive refused the request (the reason is printed)
  bad_input = 2,  // bad arguments, bad input file, output that cannot be written
  no_answer = 3,  // no answer from the drive / the peer went silent / no data came
  no_can = 4,     // the CAN interface could not be opened
  data_lost = 5,  // frames lost or inconsistent (what arrived is written, gaps empty)
};
constexpr int code(Exit e) { return static_cast<int>(e); }

// Thrown by tools for the non-"bad input" outcomes; exit_code_for_current_exception maps them.
struct Refused : std::runtime_error {
  using std::runtime_error::runtime_error;
};
struct NoAnswer : std::runtime_error {
  using std::runtime_error::runtime_error;
};
struct NoCan : std::runtime_error {
  using std::runtime_error::runtime_error;
};
struct DataLost : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The --help footer listing the scheme.
std::string exit_codes_help();

// Sets up a tool's top-level app before options and subcommands are added: the exit codes as the
// help footer (subcommands inherit it) and every option's default shown in --help.
void setup_cli(CLI::App& app);

// Parses the command line. Returns std::nullopt to go on, or the status to exit with: 0 after
// --help, 2 for every parse error (unknown flag, missing or bad value, failed check); CLI11's
// message goes to stderr.
std::optional<int> parse_cli(CLI::App& app, int argc, char** argv);

// For a catch (...) block: prints "TOOL: message" on stderr and returns the exit status of the
// exception being handled (Refused 1, NoAnswer 3, NoCan 4, DataLost 5, anything else 2).
int exit_code_for_current_exception(std::string_view tool);

// Range checks with readable bounds: "-1 is outside [0, 10] s" (CLI11's own print the limits of a
// double with 300 digits). `unit` may be empty.
CLI::Validator in_range(double min, double max, std::string_view unit = {});

// An output file option: refused at parse time when its directory does not exist (the message
// names the directory), not after the run.
CLI::Validator output_file();

// "1.5 s", "0.05", "1e+06 Hz": a value as the checks above print it.
std::string with_unit(double value, std::string_view unit);

}  // namespace hddservo::hostlib

// hddsim: the drive simulator from the command line. --plant takes a preset (hdd, classic) or a
// plant file everywhere.
//   hddsim replay      --plant hdd --input u.csv --out y.csv [--period-s 1e-4]
//   hddsim frf         --plant hdd --amplitude-v 0.002 --fmin-hz 10 --fmax-hz 20000 --points 60 --out frf.csv [--png frf.png]
//   hddsim hysteresis  --plant classic --out fig3.csv [--png fig3.png]
//   hddsim closed-loop --plant hdd --controller nn --scenario sine200 [--out fw.csv]
//   hddsim bench-case --controller pid --scenario track [--drive 17] [--seed 3]
// Exit status: hostlib/cli.hpp (0 ok, 2 bad input or arguments).
#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hostlib/cli.hpp"

namespace {

// The subcommand table: one line per subcommand.
struct Subcommand {
  const char* name;
  void (*add)(CLI::App& app, hddsim::Action& action);
};

constexpr Subcommand kSubcommands[] = {
    {"replay", &hddsim::add_replay_command},
    {"frf", &hddsim::add_frf_command},
    {"hysteresis", &hddsim::add_hysteresis_command},
    {"closed-loop", &hddsim::add_closed_loop_command},      // plant + sensor + ServoLoop + DAC in-process
    {"bench-case", &hddsim::add_bench_case_command},        // one benchmark task, one CSV row (docs/benchmark.md)
    {"bench-margins", &hddsim::add_bench_margins_command},  // a controller's loop margins, Bode data
};

}  // namespace

int main(int argc, char** argv) {
  namespace hostlib = hddservo::hostlib;
  CLI::App app{"hddsim: HDD VCM actuator simulator (rigid body + LuGre pivot friction + resonances)"};
  hostlib::setup_cli(app);
  app.require_subcommand(1);
  hddsim::Action action;
  for (const Subcommand& subcommand : kSubcommands) subcommand.add(app, action);
  if (const auto status = hostlib::parse_cli(app, argc, argv)) return *status;
  try {
    return action ? action() : hostlib::code(hostlib::Exit::bad_input);
  } catch (...) {
    return hostlib::exit_code_for_current_exception("hddsim");
  }
}

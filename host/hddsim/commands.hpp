// hddsim subcommands. Each add_* function registers its subcommand on the app; when CLI11 picks
// it, `action` is set to the function that runs it (returning the exit status).
#pragma once

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

#include "sim/params.hpp"

namespace hddsim {

using Action = std::function<int()>;

void add_replay_command(CLI::App& app, Action& action);
void add_frf_command(CLI::App& app, Action& action);
void add_hysteresis_command(CLI::App& app, Action& action);
void add_closed_loop_command(CLI::App& app, Action& action);
void add_bench_case_command(CLI::App& app, Action& action);
void add_bench_margins_command(CLI::App& app, Action& action);

// The --plant option every subcommand has: a preset name or a plant file.
inline CLI::Option* add_plant_option(CLI::App& cmd, std::string& plant) {
  return cmd.add_option("--plant", plant,
                        "plant preset (hdd, classic) or plant file (TOML, e.g. sim/presets/hdd.toml)");
}

}  // namespace hddsim

#include "options.hpp"

#include <vector>

#include "file_flash/emulated_flash.hpp"
#include "hostlib/cli.hpp"

namespace servo_fw {

void add_options(CLI::App& app, Options& o) {
  using namespace hddservo::hostlib;
  app.add_option("--bus", o.bus, "CAN interface");
  app.add_option("--node", o.node, "node id 1..15")->check(in_range(1, 15));
  app.add_option("--params", o.params_path, "parameter file (TOML, user units)")->check(CLI::ExistingFile);
  app.add_option("--controller", o.controller, "off | pid | nn (default: the stored or table set's, nn)")
      ->check(CLI::IsMember({"off", "pid", "nn"}));
  app.add_option("--scenario", o.scenario,
                 "sine100 | sine200 | step0.5 | step5 (default: the stored or table set's, sine200)")
      ->check(CLI::IsMember({"sine100", "sine200", "step0.5", "step5"}));
  app.add_option("--hold-ms", o.hold_ms,
                 "without SAMPLE frames, hold the last code this long, then drive the DAC to zero "
                 "(500 ms suits lockstep, where the plant owns time; 1 ms = 10 periods in real time)")
      ->check(in_range(0.1, 60000, "ms"));
  app.add_option("--peer-timeout-s", o.peer_timeout_s, "give up when the plant is silent this long")
      ->check(in_range(1e-3, 86400, "s"));
  app.add_option("--out", o.out_path,
                 "the firmware record: every sample's signals (CSV, docs/csv.md), written at the end")
      ->check(output_file());
  auto* key_opt =
      app.add_option("--key-file", o.key_file, "the drive's 128-bit key (32 hex digits); default: the build-time key")
          ->check(CLI::ExistingFile);
  auto* dev_opt =
      app.add_option("--device-id", o.device_id, "32-bit device id in the unlock MAC (default -1: the node id)")
          ->check(CLI::Range(0LL, 0xFFFFFFFFLL));
  auto* epoch_opt =
      app.add_option("--epoch-file", o.epoch_file,
                     "challenge boot counter, persisted (default: none; getrandom() entropy keeps runs apart)");
  auto* timeout_opt = app.add_option("--unlock-timeout-s", o.unlock_timeout_s,
                                     "an unlock ends after this long without an authorized command")
                          ->check(in_range(0.1, 3600.0, "s"));
  auto* open_opt =
      app.add_flag("--no-write-lock", o.no_write_lock, "BENCH ONLY: accept parameter writes from anyone on the bus");
  auto* devkey_opt =
      app.add_flag("--dev-key", o.dev_key,
                   "BENCH ONLY: run with the published development key (without it servo-fw refuses that key)");
  open_opt->excludes(key_opt)->excludes(dev_opt)->excludes(epoch_opt)->excludes(timeout_opt)->excludes(devkey_opt);
  auto* flash_opt =
      app.add_option("--flash", o.flash_path,
                     "non-volatile parameter storage: a file-backed flash emulation (2 x 2 KiB pages), loaded at boot");
  auto* cut_opt =
      app.add_option("--flash-cut-at", o.cut_at, "TEST: cut the flash's power at its K-th erase/program step from now")
          ->check(CLI::NonNegativeNumber)
          ->needs(flash_opt);
  std::vector<std::string> models;
  for (const auto m : hddservo::hal::kAllCutModels) models.emplace_back(hddservo::hal::to_string(m));
  app.add_option("--flash-cut-model", o.cut_model_name, "TEST: what the cut step leaves")
      ->check(CLI::IsMember(models))
      ->needs(cut_opt);
}

}  // namespace servo_fw

// servo-fw: the firmware on Linux. The very ServoLoop of the MCU images, behind the Linux HAL:
// its sample interrupt is the arrival of a SAMPLE frame on SocketCAN, its DAC a COMMAND frame.
//
//   servo-fw [--bus vcan0] [--node 1] [--params gains.toml] [--controller nn] [--scenario sine200]
//            [--hold-ms 500] [--peer-timeout-s 2] [--record fw.csv]
//            [--key-file drive.key] [--device-id N] [--epoch-file F] [--unlock-timeout-s 30] | [--no-write-lock]
//            [--flash params.flash]
//
// Parameter writes, commits and mode changes need an unlock (docs/security.md): the drive's key
// comes from --key-file or, without it, is the one provisioned at build time
// (HDDSERVO_DEVICE_KEY_HEX; the published development key unless set). --no-write-lock opens
// writes to anyone on the bus (bench only).
//
// --flash FILE is the drive's non-volatile parameter storage (docs/persistence.md): a file-backed
// emulation of the STM32G4's flash (2 pages of 2 KiB, page erase, double words programmed once),
// created erased if missing. At boot servo-fw loads the stored set and says which slot and
// generation it booted from, or that it fell back to the defaults and why; --params, --scenario
// and --controller then apply on top. SAVE / LOAD / DEFAULTS over CAN use it (servoctl save ...).
// Exit status: 0 after the plant's last sample; 2 bad arguments or parameters; 3 the plant went
// silent for --peer-timeout-s (killed, hung or never started); 4 CAN setup failed.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <memory>
#include <sys/resource.h>
#include <vector>

#include "hal/socketcan/can_socket.hpp"
#include "hal/socketcan/latency_histogram.hpp"
#include "hil/firmware_node.hpp"
#include "file_flash/emulated_flash.hpp"
#include "hil/process_clock.hpp"
#include "app/store_adapter.hpp"
#include "security/device_key.hpp"
#include "security/unlock.hpp"
#include "unlock/epoch_store.hpp"
#include "unlock/unlock_host.hpp"
#include "hostlib/csv.hpp"
#include "hostlib/param_file.hpp"
#include "loop/trajectory.hpp"
#include "params/scenarios.hpp"

namespace {
using namespace hddservo;
using hil::cpu_seconds;
using hil::monotonic_ns;
using hil::realtime_ns;

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"servo-fw: the servo firmware on Linux, over SocketCAN"};
  std::string bus = "vcan0", params_path, controller, scenario, record_path;
  int node = 1;
  double hold_ms = 500, peer_timeout_s = 2;
  app.add_option("--bus", bus, "CAN interface");
  app.add_option("--node", node, "node id 1..15")->check(CLI::Range(1, 15));
  app.add_option("--params", params_path, "parameter file (TOML, user units)")->check(CLI::ExistingFile);
  app.add_option("--controller", controller, "off | pid | nn");
  app.add_option("--scenario", scenario, "sine100 | sine200 | step0.5 | step5");
  app.add_option("--hold-ms", hold_ms,
                 "without SAMPLE frames, hold the last code this long, then drive the DAC to zero "
                 "(500 ms suits lockstep, where the plant owns time; 1 ms = 10 periods in real time)")
      ->check(CLI::PositiveNumber);
  app.add_option("--peer-timeout-s", peer_timeout_s, "give up when the plant is silent this long")->check(CLI::PositiveNumber);
  app.add_option("--record", record_path, "write every sample's signals (CSV) at the end");
  std::string key_file, epoch_file;
  long long device_id = -1;
  double unlock_timeout_s = 30;
  bool no_write_lock = false;
  auto* key_opt = app.add_option("--key-file", key_file, "the drive's 128-bit key (32 hex digits); default: the build-time key")
                      ->check(CLI::ExistingFile);
  auto* dev_opt = app.add_option("--device-id", device_id, "32-bit device id in the unlock MAC (default: the node id)")
                      ->check(CLI::Range(0LL, 0xFFFFFFFFLL));
  auto* epoch_opt = app.add_option("--epoch-file", epoch_file,
                                   "challenge boot counter, persisted (default: none; getrandom() entropy keeps runs apart)");
  auto* timeout_opt = app.add_option("--unlock-timeout-s", unlock_timeout_s, "an unlock ends after this long without an authorized command")
                          ->check(CLI::Range(0.1, 3600.0));
  auto* open_opt = app.add_flag("--no-write-lock", no_write_lock, "BENCH ONLY: accept parameter writes from anyone on the bus");
  open_opt->excludes(key_opt)->excludes(dev_opt)->excludes(epoch_opt)->excludes(timeout_opt);
  std::string flash_path, cut_model_name = "half_low";
  long long cut_at = -1;
  app.add_option("--flash", flash_path, "non-volatile parameter storage: a file-backed flash emulation (2 x 2 KiB pages), loaded at boot");
  auto* cut_opt = app.add_option("--flash-cut-at", cut_at, "TEST: cut the flash's power at its K-th erase/program step from now")
                      ->check(CLI::NonNegativeNumber);
  app.add_option("--flash-cut-model", cut_model_name, "TEST: what the cut step leaves: not_started, completed, half_low, half_high, partial_bits, garbage")
      ->needs(cut_opt);
  CLI11_PARSE(app, argc, argv);
  if (cut_at >= 0 && flash_path.empty()) {
    std::fprintf(stderr, "servo-fw: --flash-cut-at needs --flash\n");
    return 2;
  }

  params::ParamSet set = params::default_params();
  using Storage = app::StoreAdapter<hal::EmulatedFlash>;
  std::unique_ptr<hal::EmulatedFlash> flash;
  std::unique_ptr<Storage> storage;
  persist::LoadResult boot;
  if (!flash_path.empty()) {
    try {
      flash = std::make_unique<hal::EmulatedFlash>(hal::EmulatedFlash::open_file(flash_path, 2048, 2, {.fsync_each_operation = true}));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "servo-fw: --flash %s: %s\n", flash_path.c_str(), e.what());
      return 2;
    }
    storage = std::make_unique<Storage>(*flash);
    boot = storage->store().load();
    const auto slots = fmt::format("slot A {}, slot B {}", persist::to_string(boot.slot[0].state), persist::to_string(boot.slot[1].state));
    if (boot.from_flash()) {
      set = boot.set;
      std::fprintf(stderr, "servo-fw: flash %s: booted from slot %s, generation %u (%s)%s\n", flash_path.c_str(),
                   persist::to_string(boot.loaded_slot()).data(), boot.generation, slots.c_str(),
                   params_path.empty() && scenario.empty() && controller.empty() ? "" : "; --params/--scenario/--controller applied on top");
    } else {
      std::fprintf(stderr, "servo-fw: flash %s: %s (%s): running the table defaults\n", flash_path.c_str(),
                   persist::to_string(boot.status).data(), slots.c_str());
    }
    if (cut_at >= 0) {
      hal::CutModel model = hal::CutModel::half_low;
      bool known = false;
      for (const auto m : hal::kAllCutModels)
        if (hal::to_string(m) == cut_model_name) model = m, known = true;
      if (!known) {
        std::fprintf(stderr, "servo-fw: --flash-cut-model: unknown '%s'\n", cut_model_name.c_str());
        return 2;
      }
      flash->cut_power_at(static_cast<std::uint64_t>(cut_at), model);
      std::fprintf(stderr, "servo-fw: TEST: the flash loses power at step %lld from now (%s)\n", cut_at, cut_model_name.c_str());
    }
  }
  try {
    if (!params_path.empty()) set = hostlib::load_param_file(params_path, set);
    if (!scenario.empty()) {
      const auto s = params::scenario_from_name(scenario);
      if (!s) throw std::runtime_error(fmt::format("--scenario: unknown '{}'", scenario));
      params::apply_scenario(set, *s);
    }
    if (!controller.empty()) set = hostlib::parse_param_text(fmt::format("controller = \"{}\"\n", controller), "--controller", set);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "servo-fw: %s\n", e.what());
    return 2;
  }

  std::unique_ptr<hal::socketcan::CanSocket> can;
  try {
    hal::socketcan::CanSocketOptions o;
    o.loopback = true;
    // Frames addressed to this node (low 7 bits = node id) reach us; other nodes' are filtered in
    // the kernel. Unknown functions for this node are counted.
    o.filters = {hal::CanFilter{static_cast<std::uint32_t>(node), protocol::kNodeMask, false}};
    can = std::make_unique<hal::socketcan::CanSocket>(bus, o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "servo-fw: %s\n", e.what());
    return 4;
  }

  hil::FirmwareNodeOptions options;
  options.node = static_cast<std::uint8_t>(node);
  options.hold_limit = std::chrono::nanoseconds(static_cast<std::int64_t>(hold_ms * 1e6));
  options.peer_timeout = std::chrono::nanoseconds(static_cast<std::int64_t>(peer_timeout_s * 1e9));
  auto fw = std::make_unique<hil::FirmwareNode<hal::socketcan::CanSocket>>(*can, options);

  // The write lock: on unless --no-write-lock.
  std::unique_ptr<security::UnlockSession> lock;
  unlock::VolatileEpochStore volatile_epochs;
  std::unique_ptr<unlock::FileEpochStore> file_epochs;
  if (no_write_lock) {
    std::fprintf(stderr, "servo-fw: WARNING: --no-write-lock: parameter writes are open to anyone on %s\n", bus.c_str());
  } else {
    security::DeviceKey key = security::build_time_key();
    std::string key_source = security::build_time_key_is_development_default() ? "the build-time DEVELOPMENT key (published, not secret)"
                                                                              : "the build-time key";
    if (!key_file.empty()) {
      std::string error;
      const auto k = unlock::read_key_file(key_file, &error);
      if (!k) {
        std::fprintf(stderr, "servo-fw: --key-file: %s\n", error.c_str());
        return 2;
      }
      key = *k;
      key_source = "key file " + key_file;
    }
    security::UnlockConfig config;
    config.inactivity_timeout_ms = static_cast<std::uint32_t>(unlock_timeout_s * 1000.0);
    const auto id = device_id >= 0 ? static_cast<std::uint32_t>(device_id) : static_cast<std::uint32_t>(node);
    lock = std::make_unique<security::UnlockSession>(key, id, config);
    if (!epoch_file.empty()) file_epochs = std::make_unique<unlock::FileEpochStore>(epoch_file);
    security::NonceEpochStore& epochs = file_epochs ? static_cast<security::NonceEpochStore&>(*file_epochs) : volatile_epochs;
    if (!lock->begin(epochs, unlock::boot_entropy())) {
      std::fprintf(stderr, "servo-fw: %s: cannot read or persist the challenge counter: the drive stays locked\n", epoch_file.c_str());
    }
    std::fprintf(stderr, "servo-fw: write lock on (device id %u, %s, unlock ends after %.1f s idle)\n", id, key_source.c_str(),
                 unlock_timeout_s);
    fw->set_write_lock(lock.get());
  }
  if (storage) {
    fw->set_storage(storage.get());
    fw->param_service().set_boot_info(boot.status, boot.generation);
  }
  if (const params::SetCheck st = fw->loop().stage(set); !st.ok()) {
    std::fprintf(stderr, "servo-fw: parameter %s: %s\n", params::kParamTable[st.bad_index].name.data(), params::to_string(st.status).data());
    return 2;
  }
  const std::int32_t nodes = set.get<params::ParamId::rbf_nx>() * set.get<params::ParamId::rbf_nv>();
  std::vector<loop::FirmwareSample> record;
  if (!record_path.empty()) record.reserve(1 << 16);
  std::fprintf(stderr, "servo-fw: node %d on %s, controller %d, waiting for SAMPLE frames\n", node, bus.c_str(),
               set.get<params::ParamId::controller>());

  // SAMPLE in (kernel receive timestamp) to COMMAND out: the firmware side of the loop's latency.
  hal::socketcan::LatencyHistogram in_to_out;
  const double cpu0 = cpu_seconds();
  int status = 0;
  fw->on_idle(monotonic_ns());  // the first HEARTBEAT: "waiting for samples"
  for (;;) {
    hal::CanFrame f;
    hal::socketcan::RxInfo rx;
    // Wake at least every 100 us of silence to run the hold / safe-zero watchdog.
    if (!can->receive_wait(f, rx, std::chrono::microseconds(100))) {
      const auto ev = fw->on_idle(monotonic_ns());
      if (ev == hil::NodeEvent::safe_zero)
        std::fprintf(stderr, "servo-fw: no SAMPLE for %.1f ms after index %u: DAC driven to zero (FAULT sent)\n", hold_ms, fw->last_index());
      if (ev == hil::NodeEvent::peer_lost) {
        std::fprintf(stderr, "servo-fw: no SAMPLE frame from the plant for %.1f s%s: plant process gone? exiting\n", peer_timeout_s,
                     fw->started() ? fmt::format(" (last index {})", fw->last_index()).c_str() : " (none ever arrived)");
        status = 3;
        break;
      }
      continue;
    }
    const auto ev = fw->on_frame(f, monotonic_ns());
    if ((ev == hil::NodeEvent::served || ev == hil::NodeEvent::last_sample) && rx.timestamp_ns > 0)
      in_to_out.record_ns(realtime_ns() - rx.timestamp_ns);
    if ((ev == hil::NodeEvent::served || ev == hil::NodeEvent::last_sample) && !record_path.empty())
      record.push_back(loop::firmware_sample(fw->loop(), nodes));
    if (ev == hil::NodeEvent::last_sample) break;
  }
  const double cpu = cpu_seconds() - cpu0;
  const auto& c = fw->counters();
  std::fprintf(stderr,
               "servo-fw: %llu samples served, %llu missed, %llu stale/duplicate, %llu malformed, %llu other ids, %llu safe-zero events; "
               "CPU %.2f us per sample\n",
               static_cast<unsigned long long>(c.samples), static_cast<unsigned long long>(c.missed),
               static_cast<unsigned long long>(c.stale), static_cast<unsigned long long>(c.malformed),
               static_cast<unsigned long long>(c.unknown_ids), static_cast<unsigned long long>(c.safe_zero_events),
               c.samples ? 1e6 * cpu / static_cast<double>(c.samples) : 0.0);
  const auto l = in_to_out.summary();
  std::fprintf(stderr, "servo-fw: SAMPLE in -> COMMAND out p50 %.1f us, p99 %.1f us, max %.1f us\n", 1e-3 * static_cast<double>(l.p50_ns),
               1e-3 * static_cast<double>(l.p99_ns), 1e-3 * static_cast<double>(l.max_ns));
  if (!record_path.empty()) {
    try {
      hostlib::write_file_atomically(record_path, loop::firmware_csv(record));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "servo-fw: %s\n", e.what());
      return status ? status : 2;
    }
  }
  return status;
}

// servo-fw: the firmware on Linux. The very ServoLoop of the MCU images, behind the Linux HAL:
// its sample interrupt is the arrival of a SAMPLE frame on SocketCAN, its DAC a COMMAND frame.
//
//   servo-fw [--bus vcan0] [--node 1] [--params gains.toml] [--controller nn] [--scenario sine200]
//            [--hold-ms 500] [--peer-timeout-s 2] [--out fw.csv]
//            [--key-file drive.key | --dev-key] [--device-id N] [--epoch-file F] [--unlock-timeout-s 30] | [--no-write-lock]
//            [--flash params.flash]
//
// Parameter writes, commits and mode changes need an unlock (docs/security.md): the drive's key
// comes from --key-file or, without it, is the one provisioned at build time
// (HDDSERVO_DEVICE_KEY_HEX; the published development key unless set). The development key is
// refused unless --dev-key says this is a bench; STATE (servoctl security status) reports it.
// --no-write-lock opens writes to anyone on the bus (bench only): write_lock.cpp.
//
// --flash FILE is the drive's non-volatile parameter storage (docs/persistence.md): a file-backed
// emulation of the STM32G4's flash (2 pages of 2 KiB, page erase, double words programmed once),
// created erased if missing. At boot servo-fw loads the stored set and says which slot and
// generation it booted from, or that it fell back to the defaults and why; --params, --scenario
// and --controller then apply on top. SAVE / LOAD / DEFAULTS over CAN use it (servoctl save ...):
// storage.cpp.
// Exit status (hostlib/cli.hpp): 0 after the plant's last sample; 2 bad arguments or parameters;
// 3 the plant went silent for --peer-timeout-s (killed, hung or never started); 4 CAN setup failed.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <chrono>
#include <memory>
#include <vector>

#include "hal/socketcan/can_socket.hpp"
#include "hal/socketcan/latency_histogram.hpp"
#include "hil/firmware_node.hpp"
#include "hil/process_clock.hpp"
#include "hostlib/cli.hpp"
#include "hostlib/output_file.hpp"
#include "hostlib/param_file.hpp"
#include "loop/trajectory.hpp"
#include "options.hpp"
#include "storage.hpp"
#include "write_lock.hpp"

namespace {
using namespace hddservo;
using servo_fw::Options;
using Node = hil::FirmwareNode<hal::socketcan::CanSocket>;

// The set the drive boots with: stored (or the table defaults), then --params, --scenario and
// --controller on top. Throws hostlib::ParamFileError.
params::ParamSet boot_set(const Options& o, const servo_fw::Storage* storage) {
  params::ParamSet set = storage && storage->boot.from_flash() ? storage->boot.set : params::default_params();
  if (!o.params_path.empty()) set = hostlib::load_param_file(o.params_path, set);
  if (!o.scenario.empty()) set = hostlib::apply_scenario_name(set, o.scenario);
  if (!o.controller.empty()) set = hostlib::apply_settings(set, {"controller=" + o.controller});
  return set;
}

std::unique_ptr<hal::socketcan::CanSocket> open_can(const Options& o) {
  hal::socketcan::CanSocketOptions so;
  so.loopback = true;
  // Frames addressed to this node (low 7 bits = node id) reach us; other nodes' are filtered in
  // the kernel. Unknown functions for this node are counted.
  so.filters = {hal::CanFilter{static_cast<std::uint32_t>(o.node), protocol::kNodeMask, false}};
  try {
    return std::make_unique<hal::socketcan::CanSocket>(o.bus, so);
  } catch (const std::exception& e) {
    throw hostlib::NoCan(e.what());
  }
}

struct RunResult {
  int status = 0;
  std::vector<loop::FirmwareSample> record;
  hal::socketcan::LatencyHistogram in_to_out;  // SAMPLE in (kernel receive timestamp) to COMMAND out
  double cpu_s = 0;
};

// Serves SAMPLE frames until the plant's last one (0) or until the plant goes silent (3).
RunResult serve(const Options& o, hal::socketcan::CanSocket& can, Node& fw, std::int32_t nodes) {
  RunResult r;
  if (!o.out_path.empty()) r.record.reserve(1 << 16);
  const double cpu0 = hil::cpu_seconds();
  fw.on_idle(hil::monotonic_ns());  // the first HEARTBEAT: "waiting for samples"
  for (;;) {
    hal::CanFrame f;
    hal::socketcan::RxInfo rx;
    // Wake at least every 100 us of silence to run the hold / safe-zero watchdog.
    if (!can.receive_wait(f, rx, std::chrono::microseconds(100))) {
      const auto ev = fw.on_idle(hil::monotonic_ns());
      if (ev == hil::NodeEvent::safe_zero)
        fmt::print(stderr, "servo-fw: no SAMPLE for {:.1f} ms after index {}: DAC driven to zero (FAULT sent)\n",
                   o.hold_ms, fw.last_index());
      if (ev == hil::NodeEvent::peer_lost) {
        fmt::print(stderr, "servo-fw: no SAMPLE frame from the plant for {:.1f} s{}: plant process gone? exiting\n",
                   o.peer_timeout_s,
                   fw.started() ? fmt::format(" (last index {})", fw.last_index()) : " (none ever arrived)");
        r.status = hostlib::code(hostlib::Exit::no_answer);
        break;
      }
      continue;
    }
    const auto ev = fw.on_frame(f, hil::monotonic_ns());
    const bool served = ev == hil::NodeEvent::served || ev == hil::NodeEvent::last_sample;
    if (served && rx.timestamp_ns > 0) r.in_to_out.record_ns(hil::realtime_ns() - rx.timestamp_ns);
    if (served && !o.out_path.empty()) r.record.push_back(loop::firmware_sample(fw.loop(), nodes));
    if (ev == hil::NodeEvent::last_sample) break;
  }
  r.cpu_s = hil::cpu_seconds() - cpu0;
  return r;
}

void print_summary(const Node& fw, const RunResult& r) {
  const auto& c = fw.counters();
  fmt::print(
      stderr,
      "servo-fw: {} samples served, {} missed, {} stale/duplicate, {} malformed, {} other ids, {} safe-zero events; "
      "CPU {:.2f} us per sample\n",
      c.samples, c.missed, c.stale, c.malformed, c.unknown_ids, c.safe_zero_events,
      c.samples ? 1e6 * r.cpu_s / static_cast<double>(c.samples) : 0.0);
  const auto& sc = fw.app().service_counters();
  fmt::print(
      stderr,
      "servo-fw: requests answered: {} parameter, {} security, {} telemetry; {} responses held (TX full), {} retries; "
      "{} TELEMETRY/CAPTURE frames sent, {} retries; {} heartbeats; {} frames lost to a full inbox; "
      "{} COMMANDs refused by the bus\n",
      c.param_requests, c.security_requests, c.telemetry_requests, sc.responses_held, sc.response_retries,
      sc.telemetry_frames, c.telemetry_send_retries, sc.heartbeats, c.inbox_overruns, c.command_send_failures);
  const auto l = r.in_to_out.summary();
  fmt::print(stderr, "servo-fw: SAMPLE in -> COMMAND out p50 {:.1f} us, p99 {:.1f} us, max {:.1f} us\n",
             1e-3 * static_cast<double>(l.p50_ns), 1e-3 * static_cast<double>(l.p99_ns),
             1e-3 * static_cast<double>(l.max_ns));
}

int run(const Options& o) {
  const auto storage = servo_fw::open_storage(o);
  const params::ParamSet set = boot_set(o, storage.get());
  const auto lock = servo_fw::make_write_lock(o);
  const auto can = open_can(o);

  hil::FirmwareNodeOptions options;
  options.node = static_cast<std::uint8_t>(o.node);
  options.hold_limit = std::chrono::nanoseconds(static_cast<std::int64_t>(o.hold_ms * 1e6));
  options.peer_timeout = std::chrono::nanoseconds(static_cast<std::int64_t>(o.peer_timeout_s * 1e9));
  auto fw = std::make_unique<Node>(*can, options);
  if (lock) {
    fw->set_write_lock(lock->session.get());
    fw->param_service().set_development_key(lock->development_key);
  }
  if (storage) {
    fw->set_storage(storage->adapter.get());
    fw->param_service().set_boot_info(storage->boot.status, storage->boot.generation);
  }
  if (const params::SetCheck st = fw->loop().stage(set); !st.ok())
    throw std::invalid_argument(
        fmt::format("parameter {}: {}", params::kParamTable[st.bad_index].name, params::to_string(st.status)));
  fmt::print(stderr, "servo-fw: node {} on {}, controller {}, waiting for SAMPLE frames\n", o.node, o.bus,
             set.get<params::ParamId::controller>());

  const RunResult r = serve(o, *can, *fw, set.get<params::ParamId::rbf_nx>() * set.get<params::ParamId::rbf_nv>());
  print_summary(*fw, r);
  if (!o.out_path.empty()) {
    try {
      hostlib::write_file_atomically(o.out_path, loop::firmware_csv(r.record));
    } catch (const std::exception& e) {
      fmt::print(stderr, "servo-fw: {}\n", e.what());
      return r.status ? r.status : hostlib::code(hostlib::Exit::bad_input);
    }
  }
  return r.status;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"servo-fw: the servo firmware on Linux, over SocketCAN"};
  hostlib::setup_cli(app);
  Options o;
  servo_fw::add_options(app, o);
  if (const auto status = hostlib::parse_cli(app, argc, argv)) return *status;
  try {
    return run(o);
  } catch (...) {
    return hostlib::exit_code_for_current_exception("servo-fw");
  }
}

// hil-plant: the simulated drive as a CAN node, the other half of the HIL.
//
//   hil-plant [--bus vcan0] [--node 1] [--plant hdd] [--duration-s 1.5] [--mode lockstep|realtime]
//             [--out plant.csv] [--log run.candump] [--peer-timeout-s 2] [fault injection ...]
//
// lockstep: the plant owns time. SAMPLE k goes out, the plant waits for COMMAND k, advances one
//           period and sends SAMPLE k+1: any speed, deterministic, bit-identical to the
//           in-process loop (hddsim closed-loop) for the same plant and parameters.
// realtime: the plant is paced by CLOCK_MONOTONIC at 10 kHz with absolute deadlines. A COMMAND
//           that misses its period is counted and the driver holds the previous code; the
//           latency from SAMPLE out to COMMAND in is histogrammed.
// Exit status (hostlib/cli.hpp): 0 done; 2 bad arguments or plant file; 3 the firmware did not
// answer within --peer-timeout-s (killed, hung or never started); 4 CAN setup failed.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <chrono>
#include <ctime>
#include <memory>
#include <poll.h>
#include <sys/resource.h>
#include <vector>

#include "hal/socketcan/can_socket.hpp"
#include "hal/socketcan/candump_log.hpp"
#include "hal/socketcan/latency_histogram.hpp"
#include "hal/socketcan/periodic_timer.hpp"
#include "hil/logged_can.hpp"
#include "hil/process_clock.hpp"
#include "hil/plant_node.hpp"
#include "hostlib/cli.hpp"
#include "hostlib/output_file.hpp"
#include "loop/drive_side.hpp"
#include "sim/params.hpp"

namespace {
using namespace hddservo;
using hil::cpu_seconds;
using hil::monotonic_ns;
using hil::realtime_ns;
using Socket = hal::socketcan::CanSocket;
using Bus = hil::LoggedCan<Socket>;

// Waits until the socket is readable or the deadline passes, then takes one frame through the
// logging wrapper. False on timeout.
bool receive_until(const Socket& socket, Bus& bus, hal::CanFrame& f, std::int64_t deadline_ns) {
  for (;;) {
    if (bus.receive(f)) return true;
    const std::int64_t left = deadline_ns - monotonic_ns();
    if (left <= 0) return false;
    pollfd p{socket.fd(), POLLIN, 0};
    const timespec ts{static_cast<time_t>(left / 1000000000), static_cast<long>(left % 1000000000)};
    if (ppoll(&p, 1, &ts, nullptr) == 0) return bus.receive(f);
  }
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hil-plant: the simulated drive (rigid body + LuGre + modes) as a CAN node"};
  hostlib::setup_cli(app);
  std::string bus_name = "vcan0", plant_arg = "hdd", mode = "lockstep", out_path, log_path;
  int node = 1;
  double duration_s = 1.5, peer_timeout_s = 2;
  bool no_delay = false;
  hil::FaultInjection faults;
  app.add_option("--bus", bus_name, "CAN interface");
  app.add_option("--node", node, "node id 1..15")->check(hostlib::in_range(1, 15));
  app.add_option("--plant", plant_arg, "plant preset (hdd, classic) or plant file (TOML)");
  app.add_option("--duration-s", duration_s, "simulated time")->check(hostlib::in_range(1e-4, 86400, "s"));
  app.add_option("--mode", mode, "lockstep | realtime")->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--out", out_path, "plant trajectory CSV (k, counts, code, true state; docs/csv.md)")
      ->check(hostlib::output_file());
  app.add_option("--log", log_path, "candump-format log of every frame sent and received")
      ->check(hostlib::output_file());
  app.add_option("--peer-timeout-s", peer_timeout_s, "give up when the firmware is silent this long")
      ->check(hostlib::in_range(1e-3, 3600, "s"));
  app.add_flag("--no-delay", no_delay, "apply COMMAND k over period k (no one-sample computational delay)");
  app.add_option("--drop-from", faults.drop_from, "fault injection: first SAMPLE index not sent");
  app.add_option("--drop-count", faults.drop_count, "fault injection: how many SAMPLEs not sent");
  app.add_option("--duplicate-every", faults.duplicate_every, "fault injection: send every n-th SAMPLE twice");
  app.add_option("--stale-every", faults.stale_every,
                 "fault injection: after every n-th SAMPLE resend the previous one");
  app.add_option("--malformed-every", faults.malformed_every,
                 "fault injection: after every n-th SAMPLE a bad-length SAMPLE and an unknown id");
  if (const auto status = hostlib::parse_cli(app, argc, argv)) return *status;

  sim::PlantParams plant_params;
  try {
    plant_params = sim::load_plant(plant_arg);
  } catch (const std::exception& e) {
    fmt::print(stderr, "hil-plant: {}\n", e.what());
    return hostlib::code(hostlib::Exit::bad_input);
  }
  const auto samples = static_cast<std::uint32_t>(std::llround(duration_s * 1e4));
  if (faults.drop_count > 0 && faults.drop_from + faults.drop_count >= samples) {
    fmt::print(stderr, "hil-plant: --drop-from/--drop-count must leave the last sample in place\n");
    return hostlib::code(hostlib::Exit::bad_input);
  }

  std::unique_ptr<Socket> socket;
  std::unique_ptr<hal::socketcan::CandumpLog> log;
  try {
    hal::socketcan::CanSocketOptions o;
    o.filters = {hal::CanFilter{static_cast<std::uint32_t>(node), protocol::kNodeMask, false}};
    socket = std::make_unique<Socket>(bus_name, o);
    if (!log_path.empty()) log = std::make_unique<hal::socketcan::CandumpLog>(log_path);
  } catch (const std::exception& e) {
    fmt::print(stderr, "hil-plant: {}\n", e.what());
    return hostlib::code(hostlib::Exit::no_can);
  }
  Bus bus(*socket, bus_name, log.get());
  loop::DriveSide drive(plant_params, !no_delay);
  hil::PlantNode<Bus> plant(bus, drive, static_cast<std::uint8_t>(node), faults);
  // The trajectory is kept only for --out: a long run without it (a test's pace set by the host)
  // needs no memory per sample.
  std::vector<loop::PlantSample> rows;
  if (!out_path.empty()) rows.reserve(samples);
  std::size_t served = 0;
  hal::socketcan::LatencyHistogram latency;
  hal::socketcan::PeriodicTimer timer;

  fmt::print(stderr, "hil-plant: node {} on {}, {}, {} samples ({:.3f} s simulated)\n", node, bus_name, mode, samples,
             duration_s);
  const std::int64_t peer_timeout_ns = static_cast<std::int64_t>(peer_timeout_s * 1e9);
  // The firmware announces itself with a HEARTBEAT: start only then, so no SAMPLE is sent to a
  // firmware that is not listening yet.
  {
    hal::CanFrame f;
    const std::int64_t give_up = monotonic_ns() + peer_timeout_ns;
    while (plant.counters().heartbeats == 0 && receive_until(*socket, bus, f, give_up)) plant.on_frame(f);
    if (plant.counters().heartbeats == 0) {
      fmt::print(stderr,
                 "hil-plant: no HEARTBEAT from the firmware (node {}) within {:.1f} s: is servo-fw running on {}?\n",
                 node, peer_timeout_s, bus_name);
      return hostlib::code(hostlib::Exit::no_answer);
    }
  }
  const double cpu0 = cpu_seconds();
  const std::int64_t wall0 = monotonic_ns();
  std::int64_t last_command_ns = wall0;
  int status = 0;
  const bool realtime = mode == "realtime";
  if (realtime) timer.start();
  for (std::uint32_t k = 0; k < samples; ++k) {
    const bool last = k + 1 == samples;
    const std::int64_t sent_ns = monotonic_ns();
    const bool sent = plant.send_sample(last);
    hal::CanFrame f;
    if (!realtime) {
      // Lockstep: wait for COMMAND k (unless the sample was deliberately not sent).
      bool answered = !sent;
      while (!answered) {
        if (!receive_until(*socket, bus, f, sent_ns + peer_timeout_ns)) break;
        answered = plant.on_frame(f);
      }
      if (!answered) {
        fmt::print(stderr,
                   "hil-plant: the firmware (node {}) did not answer SAMPLE {} within {:.1f} s: servo-fw not running "
                   "or gone; exiting\n",
                   node, k, peer_timeout_s);
        status = hostlib::code(hostlib::Exit::no_answer);
        break;
      }
      latency.record_ns(monotonic_ns() - sent_ns);
    } else {
      // Real time: take what arrives until the next deadline; a late COMMAND is not applied.
      bool answered = false;
      while (receive_until(*socket, bus, f, timer.next_deadline_ns())) {
        if (plant.on_frame(f) && !answered) {
          answered = true;
          latency.record_ns(monotonic_ns() - sent_ns);
          last_command_ns = monotonic_ns();
        }
      }
      timer.wait_next();
      if (monotonic_ns() - last_command_ns > peer_timeout_ns) {
        fmt::print(
            stderr,
            "hil-plant: no COMMAND from the firmware (node {}) for {:.1f} s (sample {}): servo-fw gone; exiting\n",
            node, peer_timeout_s, k);
        status = hostlib::code(hostlib::Exit::no_answer);
        break;
      }
    }
    const loop::PlantSample row = plant.advance();
    ++served;
    if (!out_path.empty()) rows.push_back(row);
  }
  // Late frames of the last periods (and FAULT reports) are still counted.
  hal::CanFrame f;
  while (bus.receive(f)) plant.on_frame(f);
  const double wall = 1e-9 * static_cast<double>(monotonic_ns() - wall0);
  const double cpu = cpu_seconds() - cpu0;
  const auto& c = plant.counters();
  const auto l = latency.summary();
  fmt::print(stderr,
             "hil-plant: {} samples in {:.3f} s wall ({:.0f} samples/s, {:.2f}x real time); CPU {:.2f} us per sample\n"
             "hil-plant: COMMAND latency p50 {:.1f} us, p99 {:.1f} us, max {:.1f} us; {} missing/late, {} stale, {} "
             "malformed, "
             "{} FAULT reports, {} safe-zero commands\n",
             served, wall, static_cast<double>(served) / wall, static_cast<double>(served) * 1e-4 / wall,
             served == 0 ? 0.0 : 1e6 * cpu / static_cast<double>(served), 1e-3 * static_cast<double>(l.p50_ns),
             1e-3 * static_cast<double>(l.p99_ns), 1e-3 * static_cast<double>(l.max_ns), c.missing_commands,
             c.stale_commands, c.malformed, c.faults_reported, c.safe_zero_commands);
  if (realtime)
    fmt::print(stderr, "hil-plant: real time: {} deadline misses ({} periods skipped), latest wake-up {:.1f} us late\n",
               timer.deadline_misses(), timer.skipped_periods(), 1e-3 * static_cast<double>(timer.max_lateness_ns()));
  try {
    if (log) log->close();
    if (!out_path.empty()) hostlib::write_file_atomically(out_path, loop::plant_csv(rows));
  } catch (const std::exception& e) {
    fmt::print(stderr, "hil-plant: {}\n", e.what());
    return status ? status : hostlib::code(hostlib::Exit::bad_input);
  }
  return status;
}

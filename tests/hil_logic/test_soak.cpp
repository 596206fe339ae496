// The soak (issue 15): 10 minutes of simulated time - 6,000,000 samples at 10 kHz - of the HIL
// logic in lockstep over an in-memory bus: the plant (PlantNode over the hdd preset) and the
// firmware (FirmwareNode: ServoApp on the Linux board, NN controller on the sine200 scenario,
// write lock, parameter storage on a file-backed emulated flash), and a tuning host in servoctl's
// role that unlocks, streams telemetry (StreamAssembler), commits a parameter change every second
// and saves every minute. Injected faults: frames dropped and truncated (undecodable) on the way
// between the drive and the host, the bus blocked for a few periods while the host sends a burst
// (the drive's TX queue fills, its RX inbox overflows), one flash write failure (EIO), and the
// plant gone for 1.5 s (hold, safe zero, FAULT; the write lock closes) before it comes back.
//
// The bus (SoakBus): the drive's TX queue holds 8 frames; per 100 us period the bus carries at
// most 7 (about 1 Mbit/s in 135-bit frames), lowest id first (CAN arbitration). SAMPLE and
// COMMAND are never faulted by the medium (the loop's own frames: a lost one would be a missed
// sample, which the soak shows does not happen).
//
// What it asserts, from the counters (printed at the end; docs/hil.md has the figures):
//  - every frame the drive's TX queue took reached its receiver or was dropped / truncated by the
//    medium (counted); every send the queue refused is counted by the drive (response retries,
//    telemetry retries, COMMANDs refused) or, for status frames, by the driver (tx_dropped);
//  - every request the host sent was answered, or its request or answer was dropped / truncated
//    by the medium, or the drive's inbox had no room (inbox_overruns): no other loss;
//  - every commit acknowledged (retried when its request or answer was lost), the final commit
//    generation is the count of commits; the flash loads the last saved set;
//  - the host's stream: frames produced (STOP) = received + lost, lost = what the medium dropped
//    or truncated of TELEMETRY (+ ring overruns x frames per group, 0 here), no inconsistency;
//  - no SAMPLE missed, stale or malformed; COMMANDs the plant went without = COMMANDs the drive's
//    queue refused; NN estimates within their bounds and the position error bounded throughout.
// HDDSERVO_SOAK_SAMPLES overrides the length (a shorter run while working on it).
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/store_adapter.hpp"
#include "fakes/memory_epoch_store.hpp"
#include "file_flash/emulated_flash.hpp"
#include "hil/firmware_node.hpp"
#include "hil/plant_node.hpp"
#include "hil/telemetry_client.hpp"
#include "params/scenarios.hpp"
#include "protocol/param_frames.hpp"
#include "protocol/telemetry_frames.hpp"
#include "security/device_key.hpp"
#include "security/unlock_frames.hpp"
#include "sim/params.hpp"

namespace {
using namespace hddservo;
using hal::CanFrame;
using params::ParamId;
using params::ParamStatus;
using protocol::ParamCommand;

constexpr std::uint8_t kNode = 1;
constexpr std::uint32_t kDeviceId = 1;
constexpr std::int64_t kPeriod_ns = 100'000;
constexpr std::int64_t kMs = 1'000'000;

bool is(const CanFrame& f, std::uint32_t base) { return !f.extended && f.id == protocol::frame_id(base, kNode); }

// What the medium did, per kind of frame the drive sent.
struct KindCounters {
  std::uint64_t queued = 0, refused = 0, delivered = 0, dropped = 0, truncated = 0;
};
enum Kind : std::uint8_t { kCommand, kTelemetry, kResponse, kHeartbeat, kFault, kOther, kKinds };
const char* const kKindNames[kKinds] = {"COMMAND", "TELEMETRY", "response", "HEARTBEAT", "FAULT", "other"};
Kind kind_of(const CanFrame& f) {
  if (is(f, protocol::kCommandBase)) return kCommand;
  if (is(f, protocol::kTelemetryBase)) return kTelemetry;
  if (is(f, protocol::kParamResponseBase) || is(f, security::kChallengeBase)) return kResponse;
  if (is(f, protocol::kHeartbeatBase)) return kHeartbeat;
  if (is(f, protocol::kFaultBase)) return kFault;
  return kOther;
}

// The bus between the drive and the others. The drive's side is a hal::CanController with an
// 8-frame TX queue; carry() moves up to kFramesPerPeriod of it, lowest id first, applying the
// medium's faults to everything but COMMAND.
class SoakBus {
 public:
  static constexpr std::size_t kTxDepth = 8;
  static constexpr int kFramesPerPeriod = 7;

  struct DriveSide {
    SoakBus* bus;
    hal::CanSendStatus send(const CanFrame& f) { return bus->drive_send(f); }
    bool receive(CanFrame&) { return false; }  // FirmwareNode is handed its frames
    bool set_filters(const hal::CanFilter*, std::size_t) { return true; }
    hal::CanErrorState error_state() const { return hal::CanErrorState::active; }
    hal::CanCounters counters() const { return bus->drive_counters_; }
  };
  // The plant's and the host's side: what they send goes to the drive in order.
  struct ToDrive {
    SoakBus* bus;
    hal::CanSendStatus send(const CanFrame& f) {
      bus->to_drive_.push_back(f);
      return hal::CanSendStatus::ok;
    }
    bool receive(CanFrame&) { return false; }
    bool set_filters(const hal::CanFilter*, std::size_t) { return true; }
    hal::CanErrorState error_state() const { return hal::CanErrorState::active; }
    hal::CanCounters counters() const { return {}; }
  };

  DriveSide drive{this};
  ToDrive plant{this}, host{this};
  std::deque<CanFrame> to_drive_;
  KindCounters kinds[kKinds]{};
  std::uint64_t requests_dropped = 0, requests_truncated = 0;
  int blocked_periods = 0;                                 // the bus carries nothing (a babbling node, a cable pulled)
  std::uint64_t responses_held = 0, response_repeats = 0;  // refused responses: first refusal, the retries
  std::uint64_t drop_every = 0, truncate_every = 0;        // drive -> host frames, by their count
  std::uint64_t request_drop_every = 0, request_truncate_every = 0;  // host -> drive frames

  // A frame from the host to the drive, through the medium's faults.
  void host_send(const CanFrame& f) {
    CanFrame g = f;
    if (fault(g, host_count_, request_drop_every, request_truncate_every)) {
      ++requests_dropped;
      return;
    }
    if (g.length != f.length) ++requests_truncated;
    to_drive_.push_back(g);
  }

  // One period of bus time: up to kFramesPerPeriod of the drive's queue, lowest id first.
  template <class CommandSink, class HostSink>
  void carry(CommandSink&& plant_rx, HostSink&& host_rx) {
    if (blocked_periods > 0) {
      --blocked_periods;
      return;
    }
    for (int n = 0; n < kFramesPerPeriod && !queue_.empty(); ++n) {
      const auto it = std::min_element(queue_.begin(), queue_.end(),
                                       [](const CanFrame& a, const CanFrame& b) { return a.id < b.id; });
      CanFrame f = *it;
      queue_.erase(it);
      KindCounters& k = kinds[kind_of(f)];
      if (kind_of(f) == kCommand) {
        ++k.delivered;
        plant_rx(f);
        continue;
      }
      const std::uint8_t length = f.length;
      if (fault(f, drive_count_, drop_every, truncate_every)) {
        ++k.dropped;
        continue;
      }
      if (f.length != length) ++k.truncated;
      ++k.delivered;
      host_rx(f);
    }
  }
  bool idle() const { return queue_.empty(); }

 private:
  hal::CanSendStatus drive_send(const CanFrame& f) {
    KindCounters& k = kinds[kind_of(f)];
    if (queue_.size() >= kTxDepth) {
      ++k.refused;
      if (kind_of(f) == kResponse) {
        // The same response refused again (the drive holds it and retries) or a new one held.
        if (held_ && *held_ == f)
          ++response_repeats;
        else
          ++responses_held;
        held_ = f;
      }
      if (kind_of(f) == kHeartbeat || kind_of(f) == kFault) ++drive_counters_.tx_dropped;
      return hal::CanSendStatus::queue_full;
    }
    ++k.queued;
    if (kind_of(f) == kResponse) held_.reset();
    queue_.push_back(f);
    ++drive_counters_.tx_frames;
    return hal::CanSendStatus::ok;
  }
  // True: drop the frame; may truncate it instead (a receiver cannot decode it).
  static bool fault(CanFrame& f, std::uint64_t& count, std::uint64_t drop, std::uint64_t truncate) {
    ++count;
    if (drop && count % drop == 0) return true;
    if (truncate && count % truncate == truncate / 2) f.length = 3;
    return false;
  }
  std::vector<CanFrame> queue_;
  std::optional<CanFrame> held_;
  hal::CanCounters drive_counters_{};
  std::uint64_t host_count_ = 0, drive_count_ = 0;
};

// servoctl's role: one request at a time, a 20 ms timeout, retries.
class Host {
 public:
  struct Counters {
    std::uint64_t requests = 0, answers = 0, undecodable = 0, timeouts = 0, late_answers = 0;
    std::uint64_t commits_ok = 0, writes_ok = 0, saves_ok = 0, saves_failed = 0, unlocks = 0, locked_answers = 0;
    std::uint64_t burst_sent = 0, burst_answered = 0, heartbeats = 0, faults = 0, telemetry = 0, malformed_answers = 0;
    std::uint64_t commit_requests = 0;
  };
  explicit Host(SoakBus& bus) : bus_(bus) {}
  Counters c;
  std::optional<hil::StreamAssembler> stream;
  std::uint32_t produced_at_stop = 0;
  bool stream_stopped = false;

  // Frames the drive sent that reached the host.
  void on_frame(const CanFrame& f, std::int64_t now_ns) {
    if (is(f, protocol::kHeartbeatBase)) {
      ++c.heartbeats;
      return;
    }
    if (is(f, protocol::kFaultBase)) {
      ++c.faults;
      return;
    }
    if (is(f, protocol::kTelemetryBase)) {
      protocol::ValueFrame v;
      if (stream && protocol::decode(f.data.data(), f.length, v) == protocol::DecodeError::none) {
        ++c.telemetry;
        stream->add(v);
      }
      return;
    }
    if (!is(f, protocol::kParamResponseBase) && !is(f, security::kChallengeBase)) return;
    if (f.length < 2) {
      ++c.undecodable;
      return;
    }
    const std::uint8_t seq = is(f, security::kChallengeBase) ? 0 : f.data[1];
    if (burst_left_ > 0 && is(f, protocol::kParamResponseBase) && f.data[0] == (0x10 | protocol::kResponseFlag) &&
        seq >= kBurstSeq) {
      protocol::ParamResponse r;
      if (protocol::decode(f.data.data(), f.length, r) == protocol::DecodeError::none) {
        ++c.answers;
        ++c.burst_answered;
      } else {
        ++c.undecodable;
      }
      return;
    }
    if (!pending_) {
      ++c.late_answers;  // the answer to a request that had timed out
      return;
    }
    (void)now_ns;
    const bool challenge = is(f, security::kChallengeBase);
    const bool match = pending_unlock_
                           ? f.data[0] == static_cast<std::uint8_t>(security::SecurityCommand::unlock_result)
                           : challenge == pending_challenge_ && (challenge || seq == pending_->data[1]);
    if (!match) {
      ++c.late_answers;
      return;
    }
    answer_ = f;
  }

  // Requests (called once a period): true while a request is outstanding.
  bool busy() const { return pending_.has_value(); }
  // Sends `q` (a frame on 0x600+n) and waits for its answer; returns it, or nothing after the
  // timeout (counted). `run` advances the world one period.
  template <class Run>
  std::optional<CanFrame> request(CanFrame q, Run&& run, bool challenge = false) {
    q.data[1] = challenge ? q.data[1] : ++seq_;
    if (seq_ >= kBurstSeq) seq_ = 0;
    pending_ = q;
    pending_challenge_ = challenge;
    answer_.reset();
    ++c.requests;
    bus_.host_send(q);
    for (int t = 0; t < 200 && !answer_; ++t) run();  // 20 ms
    pending_.reset();
    if (!answer_) {
      ++c.timeouts;
      return std::nullopt;
    }
    if (answer_->length < 8) {
      ++c.undecodable;
      ++c.answers;
      return std::nullopt;
    }
    ++c.answers;
    return answer_;
  }

  template <class Run>
  std::optional<protocol::ParamResponse> param(protocol::ParamRequest q, Run&& run) {
    CanFrame f{};
    f.id = protocol::frame_id(protocol::kParamRequestBase, kNode);
    f.length = protocol::encode(q, f.data.data());
    const auto a = request(f, run);
    protocol::ParamResponse r;
    if (!a || protocol::decode(a->data.data(), a->length, r) != protocol::DecodeError::none) return std::nullopt;
    if (r.status == ParamStatus::locked) ++c.locked_answers;
    return r;
  }
  template <class Run>
  std::optional<protocol::TelemetryResponse> telemetry(protocol::TelemetryRequest q, Run&& run) {
    CanFrame f{};
    f.id = protocol::frame_id(protocol::kParamRequestBase, kNode);
    f.length = protocol::encode(q, f.data.data());
    const auto a = request(f, run);
    protocol::TelemetryResponse r;
    if (!a || protocol::decode(a->data.data(), a->length, r) != protocol::DecodeError::none) return std::nullopt;
    return r;
  }

  template <class Run>
  bool unlock(Run&& run) {
    for (int attempt = 0; attempt < 5; ++attempt) {
      CanFrame q{};
      q.id = protocol::frame_id(security::kSecurityRequestBase, kNode);
      q.length =
          security::encode(security::SecurityRequest{security::SecurityCommand::challenge_request, 1}, q.data.data());
      const auto a = request(q, run, true);
      security::Challenge ch;
      if (!a || !is(*a, security::kChallengeBase) ||
          security::decode_challenge(a->data.data(), a->length, ch) != protocol::DecodeError::none)
        continue;
      CanFrame r{};
      r.id = protocol::frame_id(security::kUnlockResponseBase, kNode);
      r.length = security::kUnlockResponseLength;
      security::encode_response(
          security::unlock_response(security::build_time_key(), ch, kDeviceId, security::Purpose::configure),
          r.data.data());
      // The ACK carries no sequence byte of ours: match on the command.
      pending_ = r;
      pending_challenge_ = false;
      pending_unlock_ = true;
      answer_.reset();
      ++c.requests;
      bus_.host_send(r);
      for (int t = 0; t < 200 && !answer_; ++t) run();
      pending_.reset();
      pending_unlock_ = false;
      if (!answer_) {
        ++c.timeouts;
        continue;
      }
      ++c.answers;
      security::SecurityAck ack;
      if (answer_->length == 8 &&
          security::decode(answer_->data.data(), answer_->length, ack) == protocol::DecodeError::none &&
          ack.status == ParamStatus::ok) {
        ++c.unlocks;
        return true;
      }
      if (answer_->length < 8) ++c.undecodable;
    }
    return false;
  }

  // A parameter request that must succeed: unlocks when answered locked, retries when lost.
  template <class Run>
  protocol::ParamResponse must(protocol::ParamRequest q, Run&& run) {
    for (int attempt = 0; attempt < 20; ++attempt) {
      const auto r = param(q, run);
      if (!r) continue;
      if (r->status == ParamStatus::locked) {
        unlock(run);
        continue;
      }
      if (r->status == ParamStatus::malformed) {  // the medium truncated the request
        ++c.malformed_answers;
        continue;
      }
      return *r;
    }
    ADD_FAILURE() << "request " << int(q.command) << " never answered";
    return {};
  }

  // A burst of READs sent at once (no waiting): their answers are counted as they come.
  void burst(int n) {
    for (int i = 0; i < n; ++i) {
      CanFrame f{};
      f.id = protocol::frame_id(protocol::kParamRequestBase, kNode);
      f.length = protocol::encode(protocol::ParamRequest{ParamCommand::read, static_cast<std::uint8_t>(kBurstSeq + i),
                                                         static_cast<std::uint8_t>(ParamId::nn_lambda), 0, 0},
                                  f.data.data());
      ++c.requests;
      ++c.burst_sent;
      bus_.host_send(f);
    }
    burst_left_ = n;
  }
  void burst_over() { burst_left_ = 0; }

  static constexpr std::uint8_t kBurstSeq = 200;

 private:
  SoakBus& bus_;
  std::optional<CanFrame> pending_, answer_;
  bool pending_challenge_ = false, pending_unlock_ = false;
  std::uint8_t seq_ = 0;
  int burst_left_ = 0;
};

std::string temp_flash() {
  return (std::filesystem::temp_directory_path() / ("hddservo_soak_" + std::to_string(::getpid()) + ".flash")).string();
}

TEST(Soak, TenMinutesOfSimulatedTimeWithStreamingCommitsSavesAndFaultsLoseNothingUncounted) {
  const std::uint64_t samples = [] {
    const char* s = std::getenv("HDDSERVO_SOAK_SAMPLES");
    return s ? std::strtoull(s, nullptr, 10) : 6'000'000ull;
  }();
  const std::uint64_t per_s = 10'000, commit_every = per_s;
  const std::uint64_t save_every = std::min<std::uint64_t>(60 * per_s, samples / 10);  // 10 saves
  const std::uint64_t vanish_at = samples / 2 + 1234, burst_at = samples / 3 + 567, flash_fail_save = 3;

  SoakBus bus;
  bus.drop_every = 997;             // ~0.1 % of the host <-> drive frames dropped
  bus.truncate_every = 1499;        // ~0.07 % truncated (undecodable)
  bus.request_drop_every = 101;     // the host's requests: ~1 % dropped,
  bus.request_truncate_every = 67;  // ~1.5 % truncated (answered malformed)
  loop::DriveSide drive(sim::load_preset("hdd"));
  hil::FirmwareNodeOptions fo;
  fo.hold_limit = std::chrono::milliseconds(1);
  fo.peer_timeout = std::chrono::seconds(2);
  auto fw = std::make_unique<hil::FirmwareNode<SoakBus::DriveSide>>(bus.drive, fo);
  hil::PlantNode<SoakBus::ToDrive> plant(bus.plant, drive, kNode);
  test::MemoryEpochStore epochs;
  security::UnlockSession lock(security::build_time_key(), kDeviceId);
  ASSERT_TRUE(lock.begin(epochs, 0));
  fw->set_write_lock(&lock);
  const std::string path = temp_flash();
  std::filesystem::remove(path);
  auto flash = hal::EmulatedFlash::open_file(path, 2048, 2);
  app::StoreAdapter<hal::EmulatedFlash> storage(flash);
  fw->set_storage(&storage);
  params::ParamSet set = params::default_params();
  params::apply_scenario(set, params::Scenario::sine200);
  set.set<ParamId::controller>(2);  // the NN: adaptation runs all along
  ASSERT_EQ(fw->loop().stage(set).status, ParamStatus::ok);
  Host host(bus);

  std::int64_t now = 0;
  std::uint64_t k = 0;
  std::int64_t e_max_raw = 0;
  bool plant_here = true;
  std::uint64_t nn_checks = 0;
  const auto deliver_to_drive = [&] {
    while (!bus.to_drive_.empty()) {
      const CanFrame f = bus.to_drive_.front();
      bus.to_drive_.pop_front();
      fw->on_frame(f, now);
    }
  };
  const auto carry = [&] {
    bus.carry([&](const CanFrame& f) { plant.on_frame(f); }, [&](const CanFrame& f) { host.on_frame(f, now); });
  };
  const auto check_nn = [&] {
    ++nn_checks;
    const auto& est = fw->loop().nn().estimates();
    const auto& cfg = fw->loop().active_config().nn;
    const std::int64_t phi_max = cfg.phi_max.raw ? cfg.phi_max.raw : cfg.estimate_max.raw;
    EXPECT_TRUE(est.c_hat.raw >= 0 && est.c_hat.raw <= cfg.estimate_max.raw) << "c^ at sample " << k;
    EXPECT_TRUE(est.theta_hat.raw >= -cfg.estimate_max.raw && est.theta_hat.raw <= cfg.estimate_max.raw)
        << "theta^ at sample " << k;
    EXPECT_TRUE(est.phi_hat.raw >= 0 && est.phi_hat.raw <= phi_max) << "phi^ at sample " << k;
    EXPECT_GE(est.w_scale, 1u << 31) << "weight scale at sample " << k;
  };
  // One period of the world: SAMPLE k (if the plant is there), what reached the drive, the bus.
  const auto period = [&] {
    if (plant_here) {
      if (k >= samples) {
        // The run is over: the drive only idles (the host's last requests still get answers).
        now += kPeriod_ns;
        (void)fw->on_idle(now);
        carry();
        deliver_to_drive();
        return;
      }
      plant.send_sample(false);
      deliver_to_drive();
      carry();
      plant.advance();
      const std::int64_t e = fw->loop().last().e.raw;
      // The first 2 s (the NN learning from zero) and the second after the plant came back.
      if (k > 2 * per_s && (k < vanish_at || k > vanish_at + per_s))
        e_max_raw = std::max<std::int64_t>(e_max_raw, e < 0 ? -e : e);
      ++k;
    } else {
      (void)fw->on_idle(now);
      deliver_to_drive();
      carry();
    }
    now += kPeriod_ns;
  };

  ASSERT_TRUE(host.unlock(period));
  const std::uint32_t generation0 = fw->loop().generation();  // the set staged above is running
  const std::uint16_t mask = (1u << static_cast<int>(protocol::Signal::e)) |
                             (1u << static_cast<int>(protocol::Signal::u)) |
                             (1u << static_cast<int>(protocol::Signal::m_hat));
  const std::uint16_t decimation = 20;  // 4 frames a group: 2,000 frames/s, within the stream budget
  std::optional<protocol::TelemetryResponse> started;
  for (int i = 0; i < 10 && !(started && started->status == ParamStatus::ok); ++i) {
    host.stream.emplace(mask, decimation);  // before the answer: the first frames may overtake it
    started = host.telemetry({protocol::TelemetryCommand::stream_start, 0, mask, decimation, 0, 0, 0}, period);
  }
  ASSERT_TRUE(started && started->status == ParamStatus::ok);

  const std::int32_t kc0 = set.get<ParamId::nn_k_c>();
  std::uint64_t commits = 0, saves = 0, burst_done_at = 0;
  std::uint32_t acked_generation = generation0;
  std::int64_t vanish_start = 0;
  while (k < samples) {
    period();
    if (k % per_s == 0) check_nn();
    if (k == burst_at) {
      bus.blocked_periods = 5;  // the drive's queue fills, responses are held
      host.burst(40);           // more than the drive's 16-frame inbox holds meanwhile
      burst_done_at = k + 2000;
    }
    if (burst_done_at && k == burst_done_at) {
      host.burst_over();
      burst_done_at = 0;
    }
    if (k == vanish_at) {  // the plant is gone for 1.5 s: hold, safe zero, FAULT, lock closed
      plant_here = false;
      vanish_start = now;
      while (now - vanish_start < 1500 * kMs) period();
      plant_here = true;
    }
    if (k % commit_every == commit_every / 2 && k > per_s) {
      // A gain change every second, alternating: WRITE then COMMIT, both acknowledged.
      const std::int32_t value = kc0 + ((commits & 1) ? 0 : kc0 / 8);
      const auto w = host.must({ParamCommand::write, 0, static_cast<std::uint8_t>(ParamId::nn_k_c), 0, value}, period);
      EXPECT_EQ(w.status, ParamStatus::ok) << "write at sample " << k;
      // A COMMIT whose answer was lost is sent again: it commits the same set once more (the
      // generation counts both); the host knows the generation from the last answer.
      const std::uint64_t requests_before = host.c.requests;
      const auto cm = host.must({ParamCommand::commit, 0, 0, 0, 0}, period);
      host.c.commit_requests += host.c.requests - requests_before;
      if (cm.status == ParamStatus::ok) {
        ++host.c.commits_ok;
        acked_generation = cm.data;
      } else {
        ADD_FAILURE() << "commit at sample " << k << " answered " << int(cm.status);
      }
      ++commits;
    }
    if (k % save_every == save_every - std::min(3 * per_s, save_every / 2)) {
      if (saves == flash_fail_save) flash.inject_file_error(EIO);
      const auto s = host.must({ParamCommand::save, 0, 0, 0, 0}, period);
      flash.inject_file_error(0);
      if (s.status == ParamStatus::ok) {
        ++host.c.saves_ok;
        EXPECT_NE(saves, flash_fail_save);
      } else {
        ++host.c.saves_failed;
        EXPECT_EQ(saves, flash_fail_save) << "SAVE answered " << int(s.status);
      }
      ++saves;
    }
  }
  const std::uint64_t safe_zero_in_run = fw->counters().safe_zero_events;  // (the plant stops after the run)
  // STOP: the count of frames produced; the drive's queue drains meanwhile.
  std::optional<protocol::TelemetryResponse> stop;
  for (int i = 0; i < 10 && !stop; ++i)
    stop = host.telemetry({protocol::TelemetryCommand::stream_stop, 0, 0, 0, 0, 0, 0}, period);
  ASSERT_TRUE(stop.has_value());
  for (int i = 0; i < 100; ++i) period();
  EXPECT_TRUE(bus.idle());
  host.stream->finish(stop->data);

  const hil::FirmwareCounters fc = fw->counters();
  const drive::ServiceCounters sc = fw->app().service_counters();
  const hil::PlantCounters& pc = plant.counters();
  const auto& K = bus.kinds;
  const persist::LoadResult stored = storage.store().load();
  std::filesystem::remove(path);

  std::printf("soak: %llu samples (%.1f s simulated) + 1.5 s without the plant\n", static_cast<unsigned long long>(k),
              static_cast<double>(k) / per_s);
  std::printf(
      "  drive: served %llu missed %llu stale %llu malformed %llu safe-zero %llu inbox overruns %llu "
      "COMMANDs refused %llu param %llu security %llu telemetry %llu requests, responses held %u retries %u, "
      "telemetry frames %u (retries %u), heartbeats %u, faults %u\n",
      (unsigned long long)fc.samples, (unsigned long long)fc.missed, (unsigned long long)fc.stale,
      (unsigned long long)fc.malformed, (unsigned long long)fc.safe_zero_events, (unsigned long long)fc.inbox_overruns,
      (unsigned long long)fc.command_send_failures, (unsigned long long)fc.param_requests,
      (unsigned long long)fc.security_requests, (unsigned long long)fc.telemetry_requests, sc.responses_held,
      sc.response_retries, sc.telemetry_frames, sc.telemetry_send_retries, sc.heartbeats, sc.faults_reported);
  for (int i = 0; i < kKinds; ++i)
    std::printf("  bus %-9s queued %llu refused %llu delivered %llu dropped %llu truncated %llu\n", kKindNames[i],
                (unsigned long long)K[i].queued, (unsigned long long)K[i].refused, (unsigned long long)K[i].delivered,
                (unsigned long long)K[i].dropped, (unsigned long long)K[i].truncated);
  std::printf(
      "  host: requests %llu answers %llu (undecodable %llu) timeouts %llu late %llu; requests dropped %llu "
      "truncated %llu; burst %llu sent %llu answered; unlocks %llu, locked answers %llu; commits %llu ok of "
      "%llu; saves %llu ok %llu failed; heartbeats %llu faults %llu\n",
      (unsigned long long)host.c.requests, (unsigned long long)host.c.answers, (unsigned long long)host.c.undecodable,
      (unsigned long long)host.c.timeouts, (unsigned long long)host.c.late_answers,
      (unsigned long long)bus.requests_dropped, (unsigned long long)bus.requests_truncated,
      (unsigned long long)host.c.burst_sent, (unsigned long long)host.c.burst_answered,
      (unsigned long long)host.c.unlocks, (unsigned long long)host.c.locked_answers,
      (unsigned long long)host.c.commits_ok, (unsigned long long)commits, (unsigned long long)host.c.saves_ok,
      (unsigned long long)host.c.saves_failed, (unsigned long long)host.c.heartbeats,
      (unsigned long long)host.c.faults);
  std::printf("  stream: produced %u received %llu lost %llu inconsistent %llu rows %zu; ring overruns %u\n",
              stop->data, (unsigned long long)host.stream->received(), (unsigned long long)host.stream->lost(),
              (unsigned long long)host.stream->inconsistent(), host.stream->rows().size(),
              fw->telemetry().telemetry().overruns());
  std::printf(
      "  plant: samples %llu commands %llu missing %llu stale %llu; NN checks %llu, |e| max %.4f um "
      "(after 2 s, outside the second after the plant came back); flash: generation %u\n",
      (unsigned long long)pc.samples_sent, (unsigned long long)pc.commands, (unsigned long long)pc.missing_commands,
      (unsigned long long)pc.stale_commands, (unsigned long long)nn_checks, static_cast<double>(e_max_raw) / (1 << 24),
      stored.generation);

  // The loop: no sample missed; every COMMAND the plant went without is one the queue refused.
  EXPECT_EQ(fc.samples, k);
  EXPECT_EQ(pc.samples_sent, k);
  EXPECT_EQ(fc.missed, 0u);
  EXPECT_EQ(fc.stale, 0u);
  EXPECT_EQ(fc.malformed, 0u);
  EXPECT_EQ(safe_zero_in_run, 1u);
  EXPECT_EQ(pc.missing_commands, fc.command_send_failures);
  EXPECT_EQ(K[kCommand].refused, fc.command_send_failures);
  EXPECT_EQ(pc.commands + pc.stale_commands, K[kCommand].delivered);
  // Everything the drive's queue took arrived or was dropped / truncated by the medium.
  for (int i = 0; i < kKinds; ++i) EXPECT_EQ(K[i].queued, K[i].delivered + K[i].dropped) << kKindNames[i];
  // Every refused send is counted where it was refused.
  EXPECT_EQ(bus.response_repeats, sc.response_retries + 0u);
  EXPECT_EQ(bus.responses_held, sc.responses_held + 0u);  // the drive counts the first refusal too
  EXPECT_EQ(K[kResponse].refused, bus.responses_held + bus.response_repeats);
  EXPECT_GT(bus.responses_held, 0u);  // the blocked bus did make the drive hold responses
  EXPECT_EQ(K[kTelemetry].refused, sc.telemetry_send_retries + 0u);
  EXPECT_EQ(K[kHeartbeat].refused + K[kFault].refused, fw->app().board().can.counters().tx_dropped);
  EXPECT_EQ(K[kHeartbeat].queued + K[kHeartbeat].refused, sc.heartbeats + 0u);
  EXPECT_EQ(host.c.heartbeats, K[kHeartbeat].delivered);
  // Requests: answered, or lost in a counted way (the medium, the inbox), nothing else.
  const std::uint64_t lost_requests = bus.requests_dropped + fc.inbox_overruns;
  const std::uint64_t lost_answers = K[kResponse].dropped;
  EXPECT_EQ(host.c.requests, host.c.answers + host.c.late_answers + lost_requests + lost_answers);
  EXPECT_EQ(host.c.timeouts + (host.c.burst_sent - host.c.burst_answered),
            lost_requests + lost_answers + host.c.late_answers);
  EXPECT_GT(fc.inbox_overruns, 0u);  // the burst did overflow the inbox
  // Commits and saves.
  EXPECT_EQ(host.c.commits_ok, commits);
  EXPECT_EQ(fw->loop().generation(), acked_generation);
  EXPECT_GE(acked_generation, generation0 + commits);
  EXPECT_LE(acked_generation, generation0 + host.c.commit_requests);
  EXPECT_EQ(host.c.saves_failed, 1u);
  EXPECT_TRUE(stored.from_flash());
  EXPECT_EQ(stored.generation, host.c.saves_ok);
  // The stream: every frame produced was received or is counted lost, and each loss is the medium's.
  EXPECT_EQ(host.stream->received() + host.stream->lost(), stop->data);
  EXPECT_EQ(host.stream->lost(), K[kTelemetry].dropped + K[kTelemetry].truncated +
                                     std::uint64_t{fw->telemetry().telemetry().overruns()} * 4u);
  EXPECT_EQ(host.stream->inconsistent(), 0u);
  EXPECT_EQ(host.c.telemetry, host.stream->received());
  // Bounded tracking: the sine200 scenario's error stays small once the NN has learnt.
  EXPECT_LT(static_cast<double>(e_max_raw) / (1 << 24), 1.0);
  EXPECT_GT(nn_checks, 0u);
}

}  // namespace

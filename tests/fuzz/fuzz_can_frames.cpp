// libFuzzer target: arbitrary CAN frames into the drive through the entry point servo-fw uses
// (hil::FirmwareNode::on_frame / on_idle), over a real ServoLoop, ParamService and UnlockSession,
// with invariants checked after every frame. Whatever commands the node learns (parameter
// protocol, security frames, persistence, telemetry config) are fuzzed by this target as soon as
// the node routes them: the target builds frames, not requests.
//
// Input: a sequence of records, each
//   [0] kind: bits 0-2 what (below), bit 3 FD frame, bit 4 extended id, bit 5 another node's id
//   [1] time step before the frame (0..127: ms; 128..255: (b - 127)^2 * 20 ms, up to 5.5 min)
//   [2] payload length (mod 65; a classic frame with more than 8 bytes is kept as the fuzzer's)
//   [3..] payload (missing bytes are zero)
// what: 0 request 0x600+n, 1 SAMPLE 0x100+n, 2 UNLOCK_RESPONSE 0x680+n, 3 the legitimate host
// unlocks (it has the key; uses the CAN frames when the node answers them, else the session),
// 4 any 11-bit id (payload bytes 0-1), 5 one of the drive's own output ids sent back at it,
// 6 idle (no frame: hold / safe zero), 7 a well-formed next SAMPLE (payload bytes 0-1: ADC counts).
// An idle record with payload byte 0 % 4 != 0 is a fault instead (payload bytes 1-3 its arguments):
// 1 the bus: byte 1 = 0 frees it, else it takes byte 1 - 1 more frames and then refuses every
// send (queue_full) until freed - held responses, a filling RX inbox that overflows, lost COMMANDs;
// 2 the flash (2 x 2 KiB emulated pages, the G4/G0 rules, behind SAVE / LOAD): its operation
// byte 1 % 8 from now fails, byte 2 % 8 < 2 refused with hardware_error (nothing written), else
// a power cut of model byte 2 % 8 - 2 (hal::CutModel) and the flash stays off; 3 flash power back.
//
// Invariants (a violation aborts with a message; the sanitizers catch the rest):
//  - every frame on 0x600+n gets exactly one answer (0x580+n, or a CHALLENGE 0x280+n for a
//    challenge request), classic, 8 bytes, that decodes with the protocol's own decoders and echoes
//    the command and sequence number; 0x680+n gets exactly one answer (SECURITY_ACK 0x53); no
//    other frame gets one; a STATUS ACK reports time left exactly when the session is unlocked;
//  - a refused request leaves the active set, the staged set, the generation and the pending
//    commit byte-identical;
//  - while the drive is locked, a decoded write / commit / rollback / discard / mode change is
//    answered `locked` and changes nothing;
//  - the active set always derives (passes validation);
//  - a SAMPLE that is served gives exactly one COMMAND with its index and the current commit
//    generation; heartbeats and faults decode;
//  - board scaling (stop-to-change parameters) never changes between two samples that both run a
//    controller;
//  - at the end of every input the loop still steps: a next SAMPLE gets its COMMAND.
// With the bus refusing sends: every request the RX inbox took is answered exactly once, in
// order, as soon as the bus takes frames again (at the latest on the first frame after it is
// freed); one the inbox had no room for is counted (inbox_overruns) and never answered; a
// COMMAND the bus refused is counted (command_send_failures).
// Storage: a SAVE answered ok is what the flash loads next (set and generation); after any
// failed SAVE the flash loads the last saved set or one of those tried since (never defaults
// once a SAVE succeeded); LOAD stages that set, DEFAULTS the table defaults.
// Adaptation and capture: after every sample, c^ in [0, u_max], |theta^| and phi^ within the
// largest bound the drive ran with, the weights' scale in [1/2, 1); the capture never records
// more than its buffer and every CAPTURE frame sent carries the buffer's word of a recorded
// sample and a captured signal.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <memory>
#include <new>
#include <vector>

#include "fakes/memory_epoch_store.hpp"
#include "app/loop_config.hpp"
#include "app/param_service.hpp"
#include "app/store_adapter.hpp"
#include "file_flash/emulated_flash.hpp"
#include "hal/interfaces.hpp"
#include "hil/firmware_node.hpp"
#include "params/param_table.hpp"
#include "protocol/frames.hpp"
#include "protocol/param_frames.hpp"
#include "protocol/telemetry_frames.hpp"
#include "security/device_key.hpp"
#include "security/unlock.hpp"
#include "security/unlock_frames.hpp"

namespace {
using namespace hddservo;
using hal::CanFrame;
namespace sec = security;

constexpr std::uint8_t kNode = 1;
constexpr std::uint32_t kDeviceId = kNode;

#define FUZZ_CHECK(cond, ...)                                       \
  do {                                                              \
    if (!(cond)) {                                                  \
      std::fprintf(stderr, "fuzz invariant failed: %s\n  ", #cond); \
      std::fprintf(stderr, __VA_ARGS__);                            \
      std::fprintf(stderr, "\n");                                   \
      std::abort();                                                 \
    }                                                               \
  } while (0)

// The firmware's CAN controller: everything sent is captured for the checks.
// accept_left < 0: the bus takes every frame; else it takes that many more, then refuses.
struct CaptureCan {
  std::vector<CanFrame>* tx = nullptr;
  int accept_left = -1;
  std::uint64_t refused = 0;
  hal::CanSendStatus send(const CanFrame& f) {
    if (accept_left == 0) {
      ++refused;
      return hal::CanSendStatus::queue_full;
    }
    if (accept_left > 0) --accept_left;
    tx->push_back(f);
    return hal::CanSendStatus::ok;
  }
  bool receive(CanFrame&) { return false; }
  bool set_filters(const hal::CanFilter*, std::size_t) { return true; }
  hal::CanErrorState error_state() const { return hal::CanErrorState::active; }
  hal::CanCounters counters() const { return {}; }
};
static_assert(hal::CanController<CaptureCan>);

using MemoryEpochStore = hddservo::test::MemoryEpochStore;  // tests/support/fakes

// The emulated flash with one more fault: operation `fail_in` from now refused with
// hardware_error, nothing written (a write-protected or locked controller). Power cuts are the
// emulation's own (cut_power_at).
struct FaultyFlash {
  hal::EmulatedFlash flash{2048, 2};
  int fail_in = -1;
  bool fail_now() { return fail_in >= 0 && fail_in-- == 0; }
  std::uint32_t page_size() const { return flash.page_size(); }
  std::uint32_t page_count() const { return flash.page_count(); }
  hal::FlashStatus erase(std::uint32_t page) {
    return fail_now() ? hal::FlashStatus::hardware_error : flash.erase(page);
  }
  hal::FlashStatus program(std::uint32_t offset, const std::uint64_t* words, std::size_t n) {
    return fail_now() ? hal::FlashStatus::hardware_error : flash.program(offset, words, n);
  }
  hal::FlashStatus read(std::uint32_t offset, std::uint64_t* out, std::size_t n) const {
    return flash.read(offset, out, n);
  }
};
static_assert(hal::Flash<FaultyFlash>);

// A request the RX inbox took and that has not been answered yet.
struct Outstanding {
  CanFrame frame;
  bool exact;  // delivered with nothing else outstanding and the bus free: the full checks apply
};

struct Snapshot {
  params::ParamSet active;
  params::ParamSet staged;
  std::uint32_t generation;
  bool pending;
  bool operator==(const Snapshot&) const = default;
};

class Harness {
 public:
  explicit Harness(std::vector<CanFrame>& tx) : tx_(tx), can_{&tx}, lock_(sec::build_time_key(), kDeviceId) {
    if (!lock_.begin(epochs_)) std::abort();
    node_->set_write_lock(&lock_);
    node_->set_storage(&storage_);
    prev_params_ = node_->loop().params();
    note_bounds();
  }
  ~Harness() { node_->~Node(); }
  Harness(const Harness&) = delete;
  Harness& operator=(const Harness&) = delete;

  void record(const std::uint8_t* in, std::size_t n) {
    const std::uint8_t kind = in[0];
    advance_time(n > 1 ? in[1] : 0);
    std::uint8_t length = static_cast<std::uint8_t>((n > 2 ? in[2] : 0) % 65);
    std::uint8_t payload[64] = {};
    if (n > 3) std::memcpy(payload, in + 3, n - 3 < 64 ? n - 3 : 64);

    const std::uint8_t node =
        (kind & 0x20) ? static_cast<std::uint8_t>(kNode + 1 + (payload[7] % protocol::kMaxNodeId)) : kNode;
    CanFrame f{};
    f.fd = (kind & 0x08) != 0;
    f.extended = (kind & 0x10) != 0;
    f.length = length;
    std::memcpy(f.data.data(), payload, sizeof payload);
    switch (kind & 7) {
      case 0:
        f.id = protocol::frame_id(protocol::kParamRequestBase, node);
        break;
      case 1:
        f.id = protocol::frame_id(protocol::kSampleBase, node);
        break;
      case 2:
        f.id = protocol::frame_id(sec::kUnlockResponseBase, node);
        break;
      case 3:
        legitimate_unlock();
        return;
      case 4:
        f.id = static_cast<std::uint32_t>(payload[0] | (payload[1] << 8)) & (f.extended ? 0x1FFFFFFFu : 0x7FFu);
        break;
      case 5: {
        static constexpr std::uint32_t kOwn[] = {protocol::kFaultBase, protocol::kCommandBase, protocol::kHeartbeatBase,
                                                 protocol::kParamResponseBase, sec::kChallengeBase};
        f.id = protocol::frame_id(kOwn[payload[6] % 5], node);
        break;
      }
      case 6:
        switch (length > 0 ? payload[0] % 4 : 0) {
          case 0:
            idle();
            return;
          case 1:
            can_.accept_left = payload[1] == 0 ? -1 : payload[1] - 1;
            return;
          case 2:
            arm_flash_fault(payload[1] % 8u, payload[2] % 8u);
            return;
          case 3:
            flash_power_on();
            return;
        }
        return;
      case 7:
        next_sample(static_cast<std::int16_t>(payload[0] | (payload[1] << 8)));
        return;
    }
    deliver(f);
  }

  // Run at the end of every input: the loop can still step, and once the bus is free every
  // request still held is answered.
  void finish() {
    can_.accept_left = -1;
    const std::uint64_t served = node_->counters().samples;
    next_sample(0);
    FUZZ_CHECK(node_->counters().samples == served + 1, "the final SAMPLE was not served");
    check_active_set_valid();
    static const bool summary = std::getenv("HDDSERVO_FUZZ_SUMMARY") != nullptr;  // what an input reached
    if (summary) {
      const hil::FirmwareCounters c = node_->counters();
      std::fprintf(stderr,
                   "summary: saves ok %u failed %u, loads ok %u, flash ops %llu, inbox overruns %llu, COMMANDs refused "
                   "%llu, sends refused %llu, adaptation checks %u, CAPTURE frames checked %u\n",
                   saves_ok_, saves_failed_, loads_ok_, static_cast<unsigned long long>(flash_.flash.steps()),
                   static_cast<unsigned long long>(c.inbox_overruns),
                   static_cast<unsigned long long>(c.command_send_failures),
                   static_cast<unsigned long long>(can_.refused), adaptation_checks_, capture_frames_);
    }
  }

 private:
  void advance_time(std::uint8_t b) {
    const std::uint64_t step_ms = b < 128 ? b : std::uint64_t{(b - 127u) * (b - 127u)} * 20u;
    now_ms_ += step_ms;
  }
  std::int64_t now_ns() const { return static_cast<std::int64_t>(now_ms_ * 1'000'000u); }

  Snapshot snapshot() const {
    return Snapshot{node_->loop().params(), node_->param_service().staged(), node_->loop().generation(),
                    node_->loop().commit_pending()};
  }

  // One frame into the node, then every check on what it sent and what it changed.
  void deliver(const CanFrame& f) {
    const Snapshot before = snapshot();
    const bool unlocked_before = lock_.unlocked(now_ms_);
    const hil::FirmwareCounters c0 = node_->counters();
    const bool quiet_before = outstanding_.empty();
    const bool saving = save_in_flight(&f);
    tx_.clear();
    node_->on_frame(f, now_ns());
    if (saving) {
      note_tried(before.active);
      note_tried(node_->loop().params());
    }
    const hil::FirmwareCounters c1 = node_->counters();
    const bool bus_free = can_.accept_left < 0;

    const bool ours = !f.extended;
    const bool request = ours && f.id == protocol::frame_id(protocol::kParamRequestBase, kNode);
    const bool unlock_response = ours && f.id == protocol::frame_id(sec::kUnlockResponseBase, kNode);
    const bool dropped = c1.inbox_overruns != c0.inbox_overruns;
    FUZZ_CHECK(c1.inbox_overruns - c0.inbox_overruns <= 1, "one frame, %u overruns",
               unsigned(c1.inbox_overruns - c0.inbox_overruns));
    if (dropped) FUZZ_CHECK(!quiet_before || !bus_free, "the inbox overflowed with the bus free and nothing held");
    if ((request || unlock_response) && !dropped) outstanding_.push_back({f, quiet_before && bus_free});

    std::size_t commands = 0, answers = 0;
    for (const CanFrame& out : tx_) {
      FUZZ_CHECK(!out.extended && !out.fd && out.length == 8, "id 0x%03x: sent a non-classic or short frame", out.id);
      if (out.id == protocol::frame_id(protocol::kParamResponseBase, kNode) ||
          out.id == protocol::frame_id(sec::kChallengeBase, kNode) ||
          out.id == protocol::frame_id(sec::kSecurityAckBase, kNode)) {
        FUZZ_CHECK(!outstanding_.empty(), "id 0x%03x: an answer with no request outstanding", out.id);
        const Outstanding o = outstanding_.front();
        outstanding_.pop_front();
        ++answers;
        const bool unlock = o.frame.id == protocol::frame_id(sec::kUnlockResponseBase, kNode);
        if (o.exact && outstanding_.empty()) {
          if (unlock)
            check_unlock_answer(out, before);
          else
            check_request_answer(o.frame, out, before, unlocked_before);
        } else {
          check_late_answer(o.frame, out, unlock);
        }
      } else if (out.id == protocol::frame_id(protocol::kCommandBase, kNode)) {
        check_command(out);
        ++commands;
      } else {
        check_other_output(out);
      }
    }
    const bool served = c1.samples != c0.samples;
    const std::uint64_t lost_commands = c1.command_send_failures - c0.command_send_failures;
    FUZZ_CHECK(commands + lost_commands == (served ? 1u : 0u), "%zu COMMAND frames (+%u refused) for %s SAMPLE",
               commands, unsigned(lost_commands), served ? "a served" : "no");
    if (bus_free) {
      FUZZ_CHECK(lost_commands == 0, "a COMMAND lost with the bus free");
      FUZZ_CHECK(outstanding_.empty(), "%zu requests unanswered with the bus free", outstanding_.size());
    }
    if (served) after_sample();
    check_capture();

    if (!request && !unlock_response && quiet_before) {
      FUZZ_CHECK(answers == 0 || !bus_free, "id 0x%03x ext %d: answered on the request/response ids", f.id, f.extended);
      if (!served)
        FUZZ_CHECK(snapshot() == before, "id 0x%03x: a frame that is no request changed the parameter sets", f.id);
    }
    if (snapshot().active != before.active) check_active_set_valid();  // derive is the costly part: only on a change
  }

  // A SAVE the bus holds up is served at some pass of a later call, with the active set of then:
  // every active set while one is outstanding may be the one saved.
  static bool is_save(const CanFrame& q) {
    return q.id == protocol::frame_id(protocol::kParamRequestBase, kNode) && !q.fd && q.length >= 1 &&
           q.data[0] == static_cast<std::uint8_t>(protocol::ParamCommand::save);
  }
  bool save_in_flight(const CanFrame* also) const {
    if (also && is_save(*also)) return true;
    for (const Outstanding& o : outstanding_)
      if (is_save(o.frame)) return true;
    return false;
  }
  void note_tried(const params::ParamSet& set) {
    if (!storable(set)) tried_.push_back(set);
  }

  void check_unlock_answer(const CanFrame& a, const Snapshot& before) {
    sec::SecurityAck ack;
    FUZZ_CHECK(a.id == protocol::frame_id(sec::kSecurityAckBase, kNode) &&
                   sec::decode(a.data.data(), a.length, ack) == protocol::DecodeError::none &&
                   ack.command == sec::SecurityCommand::unlock_result,
               "UNLOCK_RESPONSE answered with something other than an ACK 0x53");
    FUZZ_CHECK(snapshot() == before, "an UNLOCK_RESPONSE changed the parameter sets");
  }

  // An answer that came out later (the bus was full): it is the next outstanding request's,
  // decodes and echoes its command and sequence.
  void check_late_answer(const CanFrame& q, const CanFrame& a, bool unlock) {
    if (unlock) {
      sec::SecurityAck ack;
      FUZZ_CHECK(a.id == protocol::frame_id(sec::kSecurityAckBase, kNode) &&
                     sec::decode(a.data.data(), a.length, ack) == protocol::DecodeError::none &&
                     ack.command == sec::SecurityCommand::unlock_result,
                 "a held UNLOCK_RESPONSE answered with something other than an ACK 0x53");
      return;
    }
    const std::uint8_t cmd = q.length > 0 ? q.data[0] : 0;
    if (a.id == protocol::frame_id(sec::kChallengeBase, kNode)) {
      FUZZ_CHECK(cmd == static_cast<std::uint8_t>(sec::SecurityCommand::challenge_request),
                 "a held CHALLENGE for command %02x", cmd);
      return;
    }
    FUZZ_CHECK(a.id == protocol::frame_id(protocol::kParamResponseBase, kNode) ||
                   a.id == protocol::frame_id(sec::kSecurityAckBase, kNode),
               "held answer on 0x%03x", a.id);
    if ((a.data[0] & protocol::kResponseFlag) == 0) {
      FUZZ_CHECK(a.data[0] == cmd, "held ACK echoes %02x for command %02x", a.data[0], cmd);
      return;
    }
    if (!q.fd && protocol::is_telemetry_command(cmd)) {
      protocol::TelemetryResponse t;
      FUZZ_CHECK(protocol::decode(a.data.data(), a.length, t) == protocol::DecodeError::none &&
                     t.command == (cmd | protocol::kTelemetryResponseFlag),
                 "held telemetry answer to [%02x] does not decode or echo", cmd);
    } else {
      protocol::ParamResponse r;
      FUZZ_CHECK(protocol::decode(a.data.data(), a.length, r) == protocol::DecodeError::none,
                 "held answer to [%02x] does not decode", cmd);
      if (is_save(q) && r.status == params::ParamStatus::ok) {
        saved_ = true;  // one of the sets noted while it was outstanding
        note_tried(node_->loop().params());
      }
      const std::uint8_t echo = protocol::known_command(cmd) ? static_cast<std::uint8_t>(cmd | protocol::kResponseFlag)
                                                             : protocol::kResponseFlag;
      FUZZ_CHECK(r.command == echo, "held answer command %02x to command %02x", r.command, cmd);
    }
    if (q.length >= 2) FUZZ_CHECK(a.data[1] == q.data[1], "held answer: seq %02x echoed as %02x", q.data[1], a.data[1]);
  }

  void check_request_answer(const CanFrame& f, const CanFrame& a, const Snapshot& before, bool unlocked_before) {
    const std::uint8_t cmd = f.length > 0 ? f.data[0] : 0;
    const Snapshot after = snapshot();
    if (a.id == protocol::frame_id(sec::kChallengeBase, kNode)) {
      FUZZ_CHECK(cmd == static_cast<std::uint8_t>(sec::SecurityCommand::challenge_request),
                 "a CHALLENGE for command %02x", cmd);
      FUZZ_CHECK(after == before, "a challenge request changed the parameter sets");
      return;
    }
    if ((a.data[0] & protocol::kResponseFlag) == 0) {  // a SECURITY_ACK
      sec::SecurityAck ack;
      FUZZ_CHECK(sec::decode(a.data.data(), a.length, ack) == protocol::DecodeError::none,
                 "an ACK that does not decode");
      FUZZ_CHECK(a.data[0] == cmd, "ACK echoes %02x for command %02x", a.data[0], cmd);
      if (ack.command == sec::SecurityCommand::status && ack.status == params::ParamStatus::ok)
        FUZZ_CHECK((ack.unlock_left_100ms > 0) == lock_.unlocked(now_ms_), "STATUS says %u x 100 ms left, session %s",
                   ack.unlock_left_100ms, lock_.unlocked(now_ms_) ? "unlocked" : "locked");
      FUZZ_CHECK(after == before, "a security request changed the parameter sets");
      return;
    }
    if (!f.fd && protocol::is_telemetry_command(cmd)) {  // telemetry / capture (0x30-0x3F): only reads
      protocol::TelemetryResponse t;
      FUZZ_CHECK(protocol::decode(a.data.data(), a.length, t) == protocol::DecodeError::none,
                 "telemetry answer to [%02x] does not decode", cmd);
      FUZZ_CHECK(t.command == (cmd | protocol::kTelemetryResponseFlag), "telemetry answer %02x to command %02x",
                 t.command, cmd);
      if (f.length >= 2) FUZZ_CHECK(t.seq == f.data[1], "seq %02x echoed as %02x", f.data[1], t.seq);
      protocol::TelemetryRequest tq;
      if (protocol::decode(f.data.data(), f.length, tq) != protocol::DecodeError::none)
        FUZZ_CHECK(t.status == params::ParamStatus::malformed, "an undecodable telemetry request answered %u",
                   unsigned(t.status));
      FUZZ_CHECK(after == before, "telemetry command %02x changed the parameter sets", cmd);
      return;
    }
    protocol::ParamResponse r;
    FUZZ_CHECK(protocol::decode(a.data.data(), a.length, r) == protocol::DecodeError::none,
               "answer %02x %02x %02x .. to [%02x] does not decode", a.data[0], a.data[1], a.data[2], cmd);
    const std::uint8_t echo = protocol::known_command(cmd) ? static_cast<std::uint8_t>(cmd | protocol::kResponseFlag)
                                                           : protocol::kResponseFlag;
    FUZZ_CHECK(r.command == echo, "answer command %02x to command %02x", r.command, cmd);
    if (f.length >= 2) FUZZ_CHECK(r.seq == f.data[1], "seq %02x echoed as %02x", f.data[1], r.seq);

    protocol::ParamRequest q;
    const bool decoded = !f.fd && protocol::decode(f.data.data(), f.length, q) == protocol::DecodeError::none;
    if (!decoded)
      FUZZ_CHECK(r.status == params::ParamStatus::malformed, "an undecodable request answered %u", unsigned(r.status));
    if (r.status != params::ParamStatus::ok)
      FUZZ_CHECK(after == before, "refused request [%02x] (status %u) changed the parameter sets", cmd,
                 unsigned(r.status));
    if (decoded) check_storage_answer(q, r, before, after);
    if (decoded && !unlocked_before) {
      const bool gated = q.command == protocol::ParamCommand::write || q.command == protocol::ParamCommand::commit ||
                         q.command == protocol::ParamCommand::rollback ||
                         q.command == protocol::ParamCommand::discard || q.command == protocol::ParamCommand::mode ||
                         q.command == protocol::ParamCommand::save || q.command == protocol::ParamCommand::load ||
                         q.command == protocol::ParamCommand::defaults;
      if (gated)
        FUZZ_CHECK(r.status == params::ParamStatus::locked, "locked drive answered %u to command %02x",
                   unsigned(r.status), cmd);
      FUZZ_CHECK(after == before, "command %02x changed the parameter sets while locked", cmd);
    }
  }

  // SAVE / LOAD / DEFAULTS against what the flash holds (see the header).
  void check_storage_answer(const protocol::ParamRequest& q, const protocol::ParamResponse& r, const Snapshot& before,
                            const Snapshot& after) {
    if (q.command == protocol::ParamCommand::defaults && r.status == params::ParamStatus::ok)
      FUZZ_CHECK(after.staged == params::default_params(), "DEFAULTS answered ok, the staged set is not the defaults");
    if (q.command == protocol::ParamCommand::load && r.status == params::ParamStatus::ok) {
      ++loads_ok_;
      FUZZ_CHECK(storable(after.staged), "LOAD staged a set that was never saved nor tried");
      FUZZ_CHECK(after.active == before.active, "LOAD changed the active set");
    }
    if (q.command != protocol::ParamCommand::save || r.status == params::ParamStatus::locked) return;
    if (r.status == params::ParamStatus::ok) {
      ++saves_ok_;
      saved_ = true;
      tried_.clear();
      tried_.push_back(before.active);
      saved_generation_ = r.data;
    } else {
      ++saves_failed_;
      tried_.push_back(before.active);  // old or new: the two slots' promise
    }
    if (!flash_.flash.powered()) return;
    const persist::LoadResult l = storage_.store().load();
    if (r.status == params::ParamStatus::ok)
      FUZZ_CHECK(l.from_flash() && l.set == before.active && l.generation == saved_generation_,
                 "SAVE answered ok (generation %u), the flash loads status %u generation %u", unsigned(r.data),
                 unsigned(l.status), unsigned(l.generation));
    check_flash_holds(l);
  }

  bool storable(const params::ParamSet& set) const {
    for (const params::ParamSet& t : tried_)
      if (t == set) return true;
    return false;
  }
  void check_flash_holds(const persist::LoadResult& l) {
    if (l.from_flash())
      FUZZ_CHECK(storable(l.set), "the flash loads a set that was never saved nor tried (generation %u)",
                 unsigned(l.generation));
    else
      FUZZ_CHECK(!saved_, "a SAVE succeeded, and now the flash loads nothing (status %u)", unsigned(l.status));
  }

  void arm_flash_fault(unsigned op, unsigned what) {
    if (!flash_.flash.powered()) return;
    if (what < 2) {
      flash_.fail_in = static_cast<int>(op);
    } else {
      flash_.flash.cut_power_at(op, hal::kAllCutModels[what - 2], now_ms_);
    }
  }
  void flash_power_on() {
    if (flash_.flash.powered()) return;
    flash_.flash.power_on();
    check_flash_holds(storage_.store().load());
  }

  // The adaptation state stays inside its projections (c^: [0, u_max], theta^: +-u_max, phi^:
  // [0, phi_max]) - bounds of the largest set the drive ran with: a commit that lowers them
  // leaves theta^ and phi^ where they were until their next update.
  void note_bounds() {
    const auto& nn = node_->loop().active_config().nn;
    if (nn.estimate_max.raw > estimate_max_raw_) estimate_max_raw_ = nn.estimate_max.raw;
    const std::int64_t phi_max = nn.phi_max.raw ? nn.phi_max.raw : nn.estimate_max.raw;
    if (phi_max > phi_max_raw_) phi_max_raw_ = phi_max;
  }
  void check_adaptation() {
    ++adaptation_checks_;
    note_bounds();
    const auto& est = node_->loop().nn().estimates();
    const std::int64_t now_max = node_->loop().active_config().nn.estimate_max.raw;
    FUZZ_CHECK(est.c_hat.raw >= 0 && est.c_hat.raw <= now_max, "c^ %lld outside [0, %lld]",
               static_cast<long long>(est.c_hat.raw), static_cast<long long>(now_max));
    FUZZ_CHECK(est.theta_hat.raw >= -estimate_max_raw_ && est.theta_hat.raw <= estimate_max_raw_,
               "theta^ %lld outside +-%lld", static_cast<long long>(est.theta_hat.raw),
               static_cast<long long>(estimate_max_raw_));
    FUZZ_CHECK(est.phi_hat.raw >= 0 && est.phi_hat.raw <= phi_max_raw_, "phi^ %lld outside [0, %lld]",
               static_cast<long long>(est.phi_hat.raw), static_cast<long long>(phi_max_raw_));
    FUZZ_CHECK(est.w_scale >= (1u << 31), "weight scale %u below 1/2", est.w_scale);
  }

  void check_capture() {
    const app::CaptureCore& cap = node_->telemetry().capture();
    FUZZ_CHECK(std::uint64_t{cap.recorded()} * cap.signal_count() <= cap.words(),
               "the capture recorded %u samples of %u signals in %u words", cap.recorded(), cap.signal_count(),
               cap.words());
    FUZZ_CHECK(cap.upload_frames_left() <= std::uint64_t{cap.recorded()} * cap.signal_count(),
               "%u upload frames left of %u samples", cap.upload_frames_left(), cap.recorded());
    for (const CanFrame& out : tx_) {
      if (out.id != protocol::frame_id(protocol::kCaptureDataBase, kNode)) continue;
      protocol::ValueFrame v;
      FUZZ_CHECK(protocol::decode(out.data.data(), out.length, v) == protocol::DecodeError::none,
                 "a CAPTURE frame that does not decode");
      ++capture_frames_;
      std::uint8_t slot = cap.signal_count();
      for (std::uint8_t i = 0; i < cap.signal_count(); ++i)
        if (cap.slot_signal(i) == v.signal) slot = i;
      FUZZ_CHECK(v.seq < cap.recorded() && slot < cap.signal_count() && v.tag == 0 && cap.word(v.seq, slot) == v.value,
                 "CAPTURE frame sample %u signal %u is not the buffer's (recorded %u)", v.seq, unsigned(v.signal),
                 cap.recorded());
    }
  }

  void check_command(const CanFrame& out) {
    protocol::CommandFrame c;
    FUZZ_CHECK(protocol::decode(out.data.data(), out.length, c) == protocol::DecodeError::none,
               "a COMMAND that does not decode");
    FUZZ_CHECK(c.generation == static_cast<std::uint8_t>(node_->loop().generation()), "COMMAND generation %u, loop %u",
               c.generation, node_->loop().generation());
    FUZZ_CHECK(c.index == node_->last_index() || (c.status & protocol::kStatusSafeZero), "COMMAND index %u, sample %u",
               c.index, node_->last_index());
  }

  void check_other_output(const CanFrame& out) {
    if (out.id == protocol::frame_id(protocol::kHeartbeatBase, kNode)) {
      protocol::HeartbeatFrame h;
      FUZZ_CHECK(protocol::decode(out.data.data(), out.length, h) == protocol::DecodeError::none,
                 "a HEARTBEAT that does not decode");
    } else if (out.id == protocol::frame_id(protocol::kFaultBase, kNode)) {
      protocol::FaultFrame fault;
      FUZZ_CHECK(protocol::decode(out.data.data(), out.length, fault) == protocol::DecodeError::none,
                 "a FAULT that does not decode");
    }
    // Other outputs (telemetry, ...) are checked by their own tests; they must only be classic.
  }

  void after_sample() {
    if (node_->loop().last().mode == app::ControllerMode::adaptive_nn) check_adaptation();
    const params::ParamSet& now = node_->loop().params();
    FUZZ_CHECK(node_->loop().last().generation == node_->loop().generation(),
               "the sample ran with generation %u, loop is at %u", node_->loop().last().generation,
               node_->loop().generation());
    const bool ran_before = prev_params_.get<params::ParamId::controller>() != 0;
    const bool runs_now = now.get<params::ParamId::controller>() != 0;
    if (ran_before && runs_now) {
      for (std::size_t i = 0; i < params::kParamCount; ++i)
        if (params::kParamTable[i].flags & params::kFlagStopToChange)
          FUZZ_CHECK(now.raw[i] == prev_params_.raw[i], "%.*s changed while the controller ran",
                     static_cast<int>(params::kParamTable[i].name.size()), params::kParamTable[i].name.data());
    }
    prev_params_ = now;
  }

  void check_active_set_valid() {
    const params::SetCheck st = app::derive_loop_config(node_->loop().params(), scratch_config_);
    FUZZ_CHECK(st.ok(), "the active set does not derive (status %u, index %zu)", unsigned(st.status), st.bad_index);
  }

  void next_sample(std::int16_t adc) {
    CanFrame f{};
    f.id = protocol::frame_id(protocol::kSampleBase, kNode);
    f.length = protocol::kSampleLength;
    const std::uint32_t index = node_->started() ? node_->last_index() + 1 : 0;
    protocol::encode(protocol::SampleFrame{index, adc, 0}, f.data.data());
    const std::uint64_t served = node_->counters().samples;
    deliver(f);
    FUZZ_CHECK(node_->counters().samples == served + 1, "a well-formed next SAMPLE %u was not served", index);
  }

  void idle() {
    const Snapshot before = snapshot();
    const bool quiet_before = outstanding_.empty();
    if (save_in_flight(nullptr)) note_tried(before.active);
    tx_.clear();
    (void)node_->on_idle(now_ns());
    check_capture();
    for (const CanFrame& out : tx_) {
      if (out.id == protocol::frame_id(protocol::kParamResponseBase, kNode) ||
          out.id == protocol::frame_id(sec::kChallengeBase, kNode)) {
        FUZZ_CHECK(!outstanding_.empty(), "idle sent an answer with no request outstanding");
        const Outstanding o = outstanding_.front();
        outstanding_.pop_front();
        check_late_answer(o.frame, out, o.frame.id == protocol::frame_id(sec::kUnlockResponseBase, kNode));
      } else if (out.id == protocol::frame_id(protocol::kCommandBase, kNode)) {
        protocol::CommandFrame c;
        FUZZ_CHECK(protocol::decode(out.data.data(), out.length, c) == protocol::DecodeError::none && c.dac_code == 0 &&
                       (c.status & protocol::kStatusSafeZero),
                   "idle sent a COMMAND that is not a safe zero");
      } else {
        check_other_output(out);
      }
    }
    if (can_.accept_left < 0)
      FUZZ_CHECK(outstanding_.empty(), "%zu requests unanswered after idle with the bus free", outstanding_.size());
    if (quiet_before) FUZZ_CHECK(snapshot() == before, "idle changed the parameter sets");
  }

  // The tuning host, which has the key: over CAN when the node answers the security frames
  // (FirmwareNode does), else straight on the session the node gates with.
  void legitimate_unlock() {
    // The host waits for a bus that takes frames and for the answers still due (else its
    // challenge request may find the inbox full, and the CHALLENGE it sees be an older one that
    // a queued UNLOCK_RESPONSE has used up).
    can_.accept_left = -1;
    if (!outstanding_.empty()) idle();
    CanFrame q{};
    q.id = protocol::frame_id(sec::kSecurityRequestBase, kNode);
    q.length = sec::encode(sec::SecurityRequest{sec::SecurityCommand::challenge_request, 1}, q.data.data());
    deliver(q);
    sec::Challenge challenge{};
    bool have = false, over_can = false;
    for (const CanFrame& out : tx_)
      if (out.id == protocol::frame_id(sec::kChallengeBase, kNode))
        have = over_can = sec::decode_challenge(out.data.data(), out.length, challenge) == protocol::DecodeError::none;
    if (!over_can) {
      const auto reply = lock_.request_challenge(now_ms_);
      have = reply.result == sec::UnlockResult::ok;
      challenge = reply.challenge;
    }
    if (!have) return;  // backing off
    const sec::Tag tag = sec::unlock_response(sec::build_time_key(), challenge, kDeviceId, sec::Purpose::configure);
    if (over_can) {
      CanFrame r{};
      r.id = protocol::frame_id(sec::kUnlockResponseBase, kNode);
      r.length = sec::kUnlockResponseLength;
      sec::encode_response(tag, r.data.data());
      deliver(r);
    } else {
      FUZZ_CHECK(lock_.submit_response(now_ms_, tag) == sec::UnlockResult::ok,
                 "the right response to a fresh challenge failed");
    }
    FUZZ_CHECK(lock_.unlocked(now_ms_), "not unlocked after the right response");
  }

  std::vector<CanFrame>& tx_;
  CaptureCan can_;
  FaultyFlash flash_;
  app::StoreAdapter<FaultyFlash> storage_{flash_};
  std::deque<Outstanding> outstanding_;
  bool saved_ = false;  // a SAVE was answered ok
  std::uint32_t saved_generation_ = 0;
  std::vector<params::ParamSet> tried_;  // the last set saved and every one tried since
  std::int64_t estimate_max_raw_ = 0, phi_max_raw_ = 0;
  unsigned saves_ok_ = 0, saves_failed_ = 0, loads_ok_ = 0, adaptation_checks_ = 0, capture_frames_ = 0;
  MemoryEpochStore epochs_;
  sec::UnlockSession lock_;
  using Node = hil::FirmwareNode<CaptureCan>;
  // A fresh node per input in static storage: a large heap block per input costs ASan an mmap.
  alignas(Node) static inline unsigned char node_storage_[sizeof(Node)];
  Node* node_ = new (node_storage_) Node(can_, hil::FirmwareNodeOptions{});
  std::uint64_t now_ms_ = 1000;
  params::ParamSet prev_params_{};
  app::LoopConfig scratch_config_{};
};

// Records are 3 header bytes and up to 8 payload bytes (64 for FD); the payload length byte
// decides how many the record consumes.
void run(const std::uint8_t* data, std::size_t size) {
  static std::vector<CanFrame> tx;  // kept between inputs: no allocation per frame
  Harness h(tx);
  std::size_t at = 0;
  while (at < size) {
    const std::size_t left = size - at;
    const std::uint8_t len = left > 2 ? static_cast<std::uint8_t>(data[at + 2] % 65) : 0;
    const std::size_t take = left < std::size_t{3} + len ? left : std::size_t{3} + len;
    h.record(data + at, take);
    at += take;
  }
  h.finish();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  run(data, size);
  return 0;
}

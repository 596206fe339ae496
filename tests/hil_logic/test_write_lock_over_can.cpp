// The write lock over the bus: FirmwareNode routes the unlock frames (0x600 + n [50..52],
// 0x680 + n, answers on 0x280 + n / 0x580 + n) to an UnlockSession, and every parameter write,
// commit, rollback and mode change made without a valid unlock is refused with `locked` while the
// active set (what the samples run with) and the staged set stay exactly as they were.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fake_bus.hpp"
#include "hil/firmware_node.hpp"
#include "params/scenarios.hpp"
#include "security/device_key.hpp"
#include "security/unlock_frames.hpp"

namespace {
using namespace hddservo;
using params::ParamId;
using params::ParamStatus;
using protocol::ParamCommand;
using protocol::ParamRequest;
using protocol::ParamResponse;
using security::SecurityAck;
using security::SecurityCommand;
using security::UnlockResult;
using testing_support::FakeBus;
using testing_support::FakeEndpoint;

constexpr std::uint8_t kNode = 1;
constexpr std::uint32_t kDeviceId = 1;
constexpr std::int64_t kMs = 1'000'000;

struct MemoryEpochStore final : security::NonceEpochStore {
  std::uint32_t value = 0;
  bool load(std::uint32_t& epoch) override {
    epoch = value;
    return true;
  }
  bool store(std::uint32_t epoch) override {
    value = epoch;
    return true;
  }
};

// The drive on one side of an in-memory bus, the host (servoctl's role) on the other. Samples
// are fed directly (ADC counts 0); the test looks at what the firmware sends back.
struct LockRig {
  FakeBus bus;
  MemoryEpochStore epochs;
  security::UnlockSession session{security::build_time_key(), kDeviceId};
  std::unique_ptr<hil::FirmwareNode<FakeEndpoint>> fw = std::make_unique<hil::FirmwareNode<FakeEndpoint>>(bus.firmware, opts());
  std::int64_t now_ns = 1000 * kMs;
  std::uint32_t next_index = 0;
  std::uint8_t seq = 0;

  static hil::FirmwareNodeOptions opts() {
    hil::FirmwareNodeOptions o;
    o.hold_limit = std::chrono::milliseconds(500);
    o.peer_timeout = std::chrono::hours(1);
    return o;
  }
  LockRig() {
    auto set = params::default_params();
    params::apply_scenario(set, params::Scenario::sine200);
    set.set<ParamId::controller>(1);
    std::size_t bad = 0;
    EXPECT_EQ(fw->loop().stage(set, bad), ParamStatus::ok);
    EXPECT_TRUE(session.begin(epochs, 0));
    fw->set_write_lock(&session);
    run_samples(10);
  }

  // Delivers f to the firmware, returns everything it sent back (COMMANDs included).
  std::vector<hal::CanFrame> deliver(const hal::CanFrame& f) {
    bus.plant.send(f);
    hal::CanFrame in;
    while (bus.firmware.receive(in)) fw->on_frame(in, now_ns);
    std::vector<hal::CanFrame> out;
    while (bus.plant.receive(in)) out.push_back(in);
    return out;
  }
  // One SAMPLE; returns the COMMAND's generation byte.
  std::uint8_t sample() {
    hal::CanFrame f{};
    f.id = protocol::frame_id(protocol::kSampleBase, kNode);
    f.length = protocol::kSampleLength;
    protocol::encode(protocol::SampleFrame{next_index++, 0, 0}, f.data.data());
    now_ns += 100'000;
    std::optional<std::uint8_t> gen;
    for (const auto& r : deliver(f)) {
      protocol::CommandFrame c;
      if (r.id == protocol::frame_id(protocol::kCommandBase, kNode) &&
          protocol::decode(r.data.data(), r.length, c) == protocol::DecodeError::none)
        gen = c.generation;
    }
    EXPECT_TRUE(gen.has_value());
    return gen.value_or(0xFF);
  }
  void run_samples(int n) {
    for (int i = 0; i < n; ++i) sample();
  }
  void advance_ms(std::int64_t ms) { now_ns += ms * kMs; }

  ParamResponse param(ParamRequest q) {
    q.seq = ++seq;
    hal::CanFrame f{};
    f.id = protocol::frame_id(protocol::kParamRequestBase, kNode);
    f.length = protocol::encode(q, f.data.data());
    std::optional<ParamResponse> r;
    for (const auto& out : deliver(f)) {
      ParamResponse p;
      if (out.id == protocol::frame_id(protocol::kParamResponseBase, kNode) &&
          protocol::decode(out.data.data(), out.length, p) == protocol::DecodeError::none && p.seq == q.seq)
        r = p;
    }
    EXPECT_TRUE(r.has_value()) << "no parameter response";
    return r.value_or(ParamResponse{});
  }

  // A security request or response; exactly one answer: a CHALLENGE or an ACK.
  struct Answer {
    std::optional<security::Challenge> challenge;
    std::optional<SecurityAck> ack;
  };
  Answer security_frame(std::uint32_t base, std::initializer_list<std::uint8_t> bytes) {
    hal::CanFrame f{};
    f.id = protocol::frame_id(base, kNode);
    f.length = static_cast<std::uint8_t>(bytes.size());
    std::uint8_t i = 0;
    for (auto b : bytes) f.data[i++] = b;
    return collect(deliver(f));
  }
  Answer collect(const std::vector<hal::CanFrame>& frames) {
    Answer a;
    int answers = 0;
    for (const auto& out : frames) {
      if (out.id == protocol::frame_id(security::kChallengeBase, kNode)) {
        security::Challenge c;
        EXPECT_EQ(security::decode_challenge(out.data.data(), out.length, c), protocol::DecodeError::none);
        a.challenge = c;
        ++answers;
      } else if (out.id == protocol::frame_id(security::kSecurityAckBase, kNode)) {
        SecurityAck ack;
        EXPECT_EQ(security::decode(out.data.data(), out.length, ack), protocol::DecodeError::none);
        a.ack = ack;
        ++answers;
      }
    }
    EXPECT_EQ(answers, 1);
    return a;
  }
  security::Challenge challenge() {
    const auto a = security_frame(security::kSecurityRequestBase, {0x50, 0x01});
    EXPECT_TRUE(a.challenge.has_value()) << (a.ack ? security::to_string(a.ack->detail) : "no answer");
    return a.challenge.value_or(security::Challenge{});
  }
  SecurityAck respond(const security::Tag& t) {
    hal::CanFrame f{};
    f.id = protocol::frame_id(security::kUnlockResponseBase, kNode);
    f.length = 8;
    security::encode_response(t, f.data.data());
    const auto a = collect(deliver(f));
    EXPECT_TRUE(a.ack.has_value());
    return a.ack.value_or(SecurityAck{});
  }
  static security::Tag answer(const security::Challenge& c, const security::DeviceKey& key = security::build_time_key(),
                              std::uint32_t id = kDeviceId) {
    return security::unlock_response(key, c, id, security::Purpose::configure);
  }
  // The whole host-side unlock; returns the response that was used.
  security::Tag unlock() {
    const auto t = answer(challenge());
    const auto a = respond(t);
    EXPECT_EQ(a.status, ParamStatus::ok);
    EXPECT_EQ(a.detail, UnlockResult::ok);
    return t;
  }
};

std::int32_t kp_raw(double v_per_um) { return static_cast<std::int32_t>(std::lround(v_per_um * (1 << 28))); }
ParamRequest write_kp(double v) { return {ParamCommand::write, 0, static_cast<std::uint8_t>(ParamId::pid_kp), 0, kp_raw(v)}; }
ParamRequest simple(ParamCommand c) { return {c, 0, 0, 0, 0}; }

TEST(WriteLockOverCan, UnlockThenAGainChangeLandsOnTheNextSample) {
  LockRig rig;
  const std::uint8_t gen = rig.sample();
  rig.unlock();
  const auto st = rig.security_frame(security::kSecurityRequestBase, {0x52});
  ASSERT_TRUE(st.ack);
  EXPECT_EQ(st.ack->unlock_left_100ms, 300);  // 30 s, nothing elapsed on the drive's clock
  EXPECT_EQ(rig.param(write_kp(0.05)).status, ParamStatus::ok);
  const auto c = rig.param(simple(ParamCommand::commit));
  ASSERT_EQ(c.status, ParamStatus::ok);
  EXPECT_EQ(rig.sample(), static_cast<std::uint8_t>(gen + 1));
  EXPECT_EQ(rig.fw->loop().active_config().pid.kp.raw, kp_raw(0.05));
  // LOCK ends it at once.
  const auto l = rig.security_frame(security::kSecurityRequestBase, {0x51});
  ASSERT_TRUE(l.ack);
  EXPECT_EQ(l.ack->status, ParamStatus::ok);
  EXPECT_EQ(l.ack->unlock_left_100ms, 0);
  EXPECT_EQ(rig.param(write_kp(0.03)).status, ParamStatus::locked);
}

// Every way of not being unlocked: for each, a write, a commit of something staged while a valid
// unlock existed, a rollback and a mode change are all refused with `locked`, and neither the
// active set, nor the staged set, nor the generation the samples run with moves.
TEST(WriteLockOverCan, EveryUnauthorizedWriteIsRefusedAndChangesNothing) {
  struct Case {
    std::string name;
    std::function<void(LockRig&)> setup;  // leaves the drive not unlocked, in its own way
    UnlockResult expected_detail;         // what the drive said about the last response (ok: n/a)
  };
  UnlockResult last_detail = UnlockResult::ok;
  const std::vector<Case> cases = {
      {"never unlocked", [](LockRig&) {}, UnlockResult::ok},
      {"wrong response (one bit flipped)",
       [&](LockRig& r) {
         auto t = LockRig::answer(r.challenge());
         t[5] ^= 0x04;
         last_detail = r.respond(t).detail;
       },
       UnlockResult::wrong_response},
      {"response computed with another key",
       [&](LockRig& r) {
         last_detail = r.respond(LockRig::answer(r.challenge(), *security::parse_key_hex("00112233445566778899aabbccddeeff"))).detail;
       },
       UnlockResult::wrong_response},
      {"response for another device id",
       [&](LockRig& r) { last_detail = r.respond(LockRig::answer(r.challenge(), security::build_time_key(), 2)).detail; },
       UnlockResult::wrong_response},
      {"replayed response, no challenge outstanding",
       [&](LockRig& r) {
         const auto t = r.unlock();
         r.security_frame(security::kSecurityRequestBase, {0x51});  // LOCK
         last_detail = r.respond(t).detail;
       },
       UnlockResult::no_challenge},
      {"replayed response to a fresh challenge",
       [&](LockRig& r) {
         const auto t = r.unlock();
         r.security_frame(security::kSecurityRequestBase, {0x51});
         r.challenge();
         last_detail = r.respond(t).detail;
       },
       UnlockResult::wrong_response},
      {"answer to a replaced challenge",
       [&](LockRig& r) {
         const auto first = r.challenge();
         r.challenge();
         last_detail = r.respond(LockRig::answer(first)).detail;
       },
       UnlockResult::wrong_response},
      {"challenge answered after its 5 s lifetime",
       [&](LockRig& r) {
         const auto c = r.challenge();
         r.advance_ms(5000);
         last_detail = r.respond(LockRig::answer(c)).detail;
       },
       UnlockResult::challenge_expired},
      {"unlock expired after 30 s idle",
       [](LockRig& r) {
         r.unlock();
         r.advance_ms(30'000);
       },
       UnlockResult::ok},
      {"explicit LOCK", [](LockRig& r) {
         r.unlock();
         r.security_frame(security::kSecurityRequestBase, {0x51});
       },
       UnlockResult::ok},
      {"back-off after 3 wrong responses",
       [&](LockRig& r) {
         for (int i = 0; i < 3; ++i) {
           auto t = LockRig::answer(r.challenge());
           t[0] ^= 1;
           r.respond(t);
         }
         const auto a = r.security_frame(security::kSecurityRequestBase, {0x50, 0x01});
         ASSERT_TRUE(a.ack.has_value());
         last_detail = a.ack->detail;
         EXPECT_EQ(a.ack->status, ParamStatus::wrong_state);
         EXPECT_EQ(a.ack->backoff_left_100ms, 100);  // 10 s
       },
       UnlockResult::backing_off},
      {"unlock ended by a fault (samples stopped: safe zero)",
       [](LockRig& r) {
         r.unlock();
         r.advance_ms(600);
         EXPECT_EQ(r.fw->on_idle(r.now_ns), hil::NodeEvent::safe_zero);
         hal::CanFrame f;
         while (r.bus.plant.receive(f)) {
         }
       },
       UnlockResult::ok},
  };
  int refused = 0;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    LockRig rig;
    // Something staged under a valid unlock, and one commit so a rollback would have a target:
    // a commit or rollback that got through now would visibly change the active set.
    rig.unlock();
    ASSERT_EQ(rig.param(write_kp(0.04)).status, ParamStatus::ok);
    ASSERT_EQ(rig.param(simple(ParamCommand::commit)).status, ParamStatus::ok);
    rig.sample();
    ASSERT_EQ(rig.param(write_kp(0.06)).status, ParamStatus::ok);
    rig.security_frame(security::kSecurityRequestBase, {0x51});  // LOCK: the case starts locked
    last_detail = UnlockResult::ok;
    c.setup(rig);
    EXPECT_EQ(last_detail, c.expected_detail);

    const auto active = rig.fw->loop().params();
    const auto staged = rig.fw->param_service().staged();
    const std::uint32_t generation = rig.fw->loop().generation();
    for (const ParamRequest& q :
         {write_kp(0.07), simple(ParamCommand::commit), simple(ParamCommand::rollback),
          ParamRequest{ParamCommand::mode, 0, protocol::kModeAdaptation, protocol::kAdaptationFreeze, 0},
          ParamRequest{ParamCommand::write, 0, static_cast<std::uint8_t>(ParamId::controller), 0, 0}}) {
      const auto r = rig.param(q);
      EXPECT_EQ(r.status, ParamStatus::locked) << "command " << int(q.command);
      refused += r.status == ParamStatus::locked;
    }
    rig.run_samples(3);
    EXPECT_EQ(rig.fw->loop().params(), active);
    EXPECT_EQ(rig.fw->param_service().staged(), staged);
    EXPECT_EQ(rig.fw->loop().generation(), generation);
    EXPECT_EQ(rig.fw->loop().last().generation, generation);
    // Reads still work while locked.
    EXPECT_EQ(rig.param({ParamCommand::read, 0, static_cast<std::uint8_t>(ParamId::pid_kp), 0, 0}).data,
              static_cast<std::uint32_t>(kp_raw(0.04)));
  }
  EXPECT_EQ(refused, static_cast<int>(cases.size()) * 5);
  std::printf("[   INFO   ] %zu ways of not being unlocked x 5 gated requests = %d refusals, active set unchanged each time\n",
              cases.size(), refused);
}

TEST(WriteLockOverCan, RefusalsWhileUnlockedCarryTheRightCode) {
  LockRig rig;
  rig.unlock();
  const auto active = rig.fw->loop().params();
  const auto id = [](ParamId p) { return static_cast<std::uint8_t>(p); };
  // pid_kp max is 7.9 V/um: 7.95 is out of range (raw just above the max as well).
  EXPECT_EQ(rig.param(write_kp(7.95)).status, ParamStatus::out_of_range);
  EXPECT_EQ(rig.param({ParamCommand::write, 0, id(ParamId::pid_kp), 0, params::kParamTable[params::kIndex<ParamId::pid_kp>].max_raw + 1}).status,
            ParamStatus::out_of_range);
  EXPECT_EQ(rig.param({ParamCommand::write, 0, id(ParamId::pid_kp), 0, -1}).status, ParamStatus::out_of_range);
  EXPECT_EQ(rig.param({ParamCommand::write, 0, id(ParamId::controller), 0, 3}).status, ParamStatus::out_of_range);
  EXPECT_EQ(rig.param({ParamCommand::write, 0, 99, 0, 1}).status, ParamStatus::unknown_id);
  // Board scaling while the controller runs.
  EXPECT_EQ(rig.param({ParamCommand::write, 0, id(ParamId::dac_full_scale), 0, 2 << 24}).status, ParamStatus::wrong_state);
  EXPECT_EQ(rig.param(simple(ParamCommand::commit)).status, ParamStatus::ok);  // nothing staged: same set again
  rig.run_samples(2);
  EXPECT_EQ(rig.fw->loop().params(), active);
  // A malformed security frame changes nothing: a CHALLENGE_REQUEST without its purpose, a host
  // sending 0x53, a 7-byte response.
  for (auto bytes : {std::vector<std::uint8_t>{0x50}, std::vector<std::uint8_t>{0x53}, std::vector<std::uint8_t>{0x51, 0x00}}) {
    hal::CanFrame f{};
    f.id = protocol::frame_id(security::kSecurityRequestBase, kNode);
    f.length = static_cast<std::uint8_t>(bytes.size());
    std::copy(bytes.begin(), bytes.end(), f.data.begin());
    const auto a = rig.collect(rig.deliver(f));
    ASSERT_TRUE(a.ack);
    EXPECT_EQ(a.ack->status, ParamStatus::malformed);
  }
  const auto seven = rig.security_frame(security::kUnlockResponseBase, {1, 2, 3, 4, 5, 6, 7});
  ASSERT_TRUE(seven.ack);
  EXPECT_EQ(seven.ack->status, ParamStatus::malformed);
  EXPECT_TRUE(rig.session.unlocked(static_cast<std::uint64_t>(rig.now_ns / kMs)));  // still unlocked
}

TEST(WriteLockOverCan, WithoutALockEveryRequestIsAnsweredOpen) {
  FakeBus bus;
  hil::FirmwareNode<FakeEndpoint> fw(bus.firmware, {});
  for (auto bytes : {std::vector<std::uint8_t>{0x50, 0x01}, std::vector<std::uint8_t>{0x52}, std::vector<std::uint8_t>{0x51}}) {
    hal::CanFrame f{};
    f.id = protocol::frame_id(security::kSecurityRequestBase, kNode);
    f.length = static_cast<std::uint8_t>(bytes.size());
    std::copy(bytes.begin(), bytes.end(), f.data.begin());
    bus.plant.send(f);
    hal::CanFrame in;
    while (bus.firmware.receive(in)) fw.on_frame(in, 0);
    SecurityAck a{};
    bool got = false;
    while (bus.plant.receive(in))
      if (in.id == protocol::frame_id(security::kSecurityAckBase, kNode))
        got = security::decode(in.data.data(), in.length, a) == protocol::DecodeError::none;
    ASSERT_TRUE(got);
    EXPECT_EQ(a.status, ParamStatus::ok);
    EXPECT_EQ(a.unlock_left_100ms, security::kNoWriteLock);
  }
}

}  // namespace

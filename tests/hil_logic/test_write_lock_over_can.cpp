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

#include "drive_rig.hpp"

namespace {
using namespace hddservo;
using namespace testing_support;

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
         last_detail =
             r.respond(LockRig::answer(r.challenge(), *security::parse_key_hex("00112233445566778899aabbccddeeff")))
                 .detail;
       },
       UnlockResult::wrong_response},
      {"response for another device id",
       [&](LockRig& r) {
         last_detail = r.respond(LockRig::answer(r.challenge(), security::build_time_key(), 2)).detail;
       },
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
      {"explicit LOCK",
       [](LockRig& r) {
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
         {write_kp(0.07), simple(ParamCommand::commit), simple(ParamCommand::rollback), simple(ParamCommand::discard),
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
  EXPECT_EQ(refused, static_cast<int>(cases.size()) * 6);
  std::printf(
      "[   INFO   ] %zu ways of not being unlocked x 6 gated requests = %d refusals, active and staged sets unchanged "
      "each time\n",
      cases.size(), refused);
}

TEST(WriteLockOverCan, RefusalsWhileUnlockedCarryTheRightCode) {
  LockRig rig;
  rig.unlock();
  const auto active = rig.fw->loop().params();
  const auto id = [](ParamId p) { return static_cast<std::uint8_t>(p); };
  // pid_kp max is 7.9 V/um: 7.95 is out of range (raw just above the max as well).
  EXPECT_EQ(rig.param(write_kp(7.95)).status, ParamStatus::out_of_range);
  EXPECT_EQ(rig.param({ParamCommand::write, 0, id(ParamId::pid_kp), 0,
                       params::kParamTable[params::kIndex<ParamId::pid_kp>].max_raw + 1})
                .status,
            ParamStatus::out_of_range);
  EXPECT_EQ(rig.param({ParamCommand::write, 0, id(ParamId::pid_kp), 0, -1}).status, ParamStatus::out_of_range);
  EXPECT_EQ(rig.param({ParamCommand::write, 0, id(ParamId::controller), 0, 5}).status, ParamStatus::out_of_range);
  EXPECT_EQ(rig.param({ParamCommand::write, 0, 99, 0, 1}).status, ParamStatus::unknown_id);
  // Board scaling while the controller runs.
  EXPECT_EQ(rig.param({ParamCommand::write, 0, id(ParamId::dac_full_scale), 0, 2 << 24}).status,
            ParamStatus::wrong_state);
  EXPECT_EQ(rig.param(simple(ParamCommand::commit)).status, ParamStatus::ok);  // nothing staged: same set again
  rig.run_samples(2);
  EXPECT_EQ(rig.fw->loop().params(), active);
  // A malformed security frame changes nothing: a CHALLENGE_REQUEST without its purpose, a host
  // sending 0x53, a LOCK with a non-zero byte after it (zero padding up to 8 bytes is a LOCK), a
  // 7-byte response.
  for (auto bytes :
       {std::vector<std::uint8_t>{0x50}, std::vector<std::uint8_t>{0x53}, std::vector<std::uint8_t>{0x51, 0x01}}) {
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
  for (auto bytes :
       {std::vector<std::uint8_t>{0x50, 0x01}, std::vector<std::uint8_t>{0x52}, std::vector<std::uint8_t>{0x51}}) {
    hal::CanFrame f{};
    f.id = protocol::frame_id(security::kSecurityRequestBase, kNode);
    f.length = static_cast<std::uint8_t>(bytes.size());
    std::copy(bytes.begin(), bytes.end(), f.data.begin());
    EXPECT_EQ(bus.plant.send(f), hal::CanSendStatus::ok);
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

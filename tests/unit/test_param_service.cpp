// The CAN parameter service: staged writes, commit on a sample boundary, rollback, reason codes,
// and the write lock - every unauthorized write, commit and mode change is refused and leaves the
// active and staged sets unchanged.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "fakes/memory_epoch_store.hpp"
#include "app/param_service.hpp"
#include "params/table_hash.hpp"
#include "params/scenarios.hpp"
#include "protocol/param_frames.hpp"
#include "security/device_key.hpp"
#include "security/unlock.hpp"

namespace {
using namespace hddservo;
using params::ParamId;
using params::ParamStatus;
using protocol::ParamCommand;
using protocol::ParamRequest;

constexpr std::uint8_t id_of(ParamId id) { return static_cast<std::uint8_t>(id); }

using MemoryEpochStore = hddservo::test::MemoryEpochStore;  // tests/support/fakes

ParamRequest write(std::uint8_t id, std::int32_t value) { return ParamRequest{ParamCommand::write, 7, id, 0, value}; }
ParamRequest simple(ParamCommand c) { return ParamRequest{c, 9, 0, 0, 0}; }

TEST(ParamService, StagedWritesCommitAtTheNextSampleBoundaryAndRollBack) {
  app::ServoLoop loop;
  app::ParamService service(loop, nullptr);
  const auto before = loop.params();
  auto r = service.handle(write(id_of(ParamId::nn_lambda), 600 << 16), 0);
  EXPECT_EQ(r.status, ParamStatus::ok);
  EXPECT_EQ(r.seq, 7);
  EXPECT_EQ(r.command, 0x91);
  EXPECT_EQ(loop.params(), before);  // staged only
  EXPECT_EQ(service.handle(ParamRequest{ParamCommand::read, 1, id_of(ParamId::nn_lambda), 1, 0}, 0).data, 600u << 16);
  EXPECT_EQ(service.handle(ParamRequest{ParamCommand::read, 1, id_of(ParamId::nn_lambda), 0, 0}, 0).data, 1200u << 16);

  loop.step(0);
  r = service.handle(simple(ParamCommand::commit), 0);
  ASSERT_EQ(r.status, ParamStatus::ok);
  EXPECT_EQ(r.data, 1u);  // the generation the next sample runs with
  EXPECT_EQ(loop.last().generation, 0u);
  loop.step(0);
  EXPECT_EQ(loop.last().generation, 1u);
  EXPECT_EQ(loop.params().get<ParamId::nn_lambda>(), 600 << 16);

  r = service.handle(simple(ParamCommand::rollback), 0);
  ASSERT_EQ(r.status, ParamStatus::ok);
  loop.step(0);
  EXPECT_EQ(loop.params(), before);
  EXPECT_EQ(loop.last().generation, 2u);
}

TEST(ParamService, RefusalsCarryTheRightCodeAndChangeNothing) {
  app::ServoLoop loop;
  app::ParamService service(loop, nullptr);
  const auto active = loop.params();
  const auto staged = service.staged();
  const auto lambda = *params::index_of(ParamId::nn_lambda);
  EXPECT_EQ(service.handle(write(id_of(ParamId::nn_lambda), params::kParamTable[lambda].max_raw + 1), 0).status,
            ParamStatus::out_of_range);
  EXPECT_EQ(service.handle(write(99, 0), 0).status, ParamStatus::unknown_id);
  EXPECT_EQ(service.handle(ParamRequest{ParamCommand::read, 1, 99, 0, 0}, 0).status, ParamStatus::unknown_id);
  // Board scaling only while the controller is off (the default controller is the NN law: running).
  EXPECT_EQ(service.handle(write(id_of(ParamId::dac_full_scale), 2 << 24), 0).status, ParamStatus::wrong_state);
  EXPECT_EQ(service.handle(simple(ParamCommand::rollback), 0).status,
            ParamStatus::wrong_state);  // nothing to roll back to
  EXPECT_EQ(service.handle(ParamRequest{ParamCommand::mode, 1, 9, 0, 0}, 0).status, ParamStatus::malformed);
  EXPECT_EQ(loop.params(), active);
  EXPECT_EQ(service.staged(), staged);
  // An inconsistent staged set is refused at commit, naming the parameter; the active set stays.
  ASSERT_EQ(service.handle(write(id_of(ParamId::rbf_x_max), service.staged().get<ParamId::rbf_x_min>()), 0).status,
            ParamStatus::ok);
  const auto r = service.handle(simple(ParamCommand::commit), 0);
  EXPECT_EQ(r.status, ParamStatus::inconsistent);
  EXPECT_EQ(r.arg, id_of(ParamId::rbf_x_max));
  loop.step(0);
  EXPECT_EQ(loop.params(), active);
  EXPECT_EQ(service.handle(simple(ParamCommand::discard), 0).status, ParamStatus::ok);
  EXPECT_EQ(service.staged(), active);
}

TEST(ParamService, DescribeGivesTheWholeTable) {
  app::ServoLoop loop;
  app::ParamService service(loop, nullptr);
  const auto info = service.handle(simple(ParamCommand::get_info), 0);
  ASSERT_EQ(info.arg, params::kParamCount);
  for (std::uint8_t i = 0; i < info.arg; ++i) {
    const auto& p = params::kParamTable[i];
    const auto h = service.handle(ParamRequest{ParamCommand::describe, 0, i, protocol::kDescribeHeader, 0}, 0).data;
    EXPECT_EQ(h & 0xFF, static_cast<std::uint32_t>(p.id));
    EXPECT_EQ(static_cast<std::int8_t>((h >> 8) & 0xFF), p.frac_bits);
    std::string name;
    for (std::uint8_t k = 0; k < protocol::kMaxNameChunks; ++k) {
      const auto c = service
                         .handle(ParamRequest{ParamCommand::describe, 0, i,
                                              static_cast<std::uint8_t>(protocol::kDescribeNameChunk + k), 0},
                                 0)
                         .data;
      for (int b = 0; b < 4; ++b)
        if (const char ch = static_cast<char>((c >> (8 * b)) & 0xFF)) name += ch;
    }
    EXPECT_EQ(name, p.name);
    EXPECT_EQ(static_cast<std::int32_t>(
                  service.handle(ParamRequest{ParamCommand::describe, 0, i, protocol::kDescribeMax, 0}, 0).data),
              p.max_raw);
  }
  EXPECT_EQ(service.handle(ParamRequest{ParamCommand::describe, 0, info.arg, 0, 0}, 0).status, ParamStatus::unknown_id);
}

// STATE which = 2: the count and the hash of everything DESCRIBE answers (servoctl caches the
// table under it); asked with the lock closed too (reading is never gated).
TEST(ParamService, StateTableGivesTheCountAndTheDescribeHash) {
  security::UnlockSession lock(security::build_time_key(), 1);
  MemoryEpochStore epochs;
  ASSERT_TRUE(lock.begin(epochs));
  app::ServoLoop loop;
  app::ParamService service(loop, &lock);
  const auto r = service.handle(ParamRequest{ParamCommand::state, 4, protocol::kStateTable, 0, 0}, 0);
  EXPECT_EQ(r.status, ParamStatus::ok);
  EXPECT_EQ(r.arg, params::kParamCount);
  EXPECT_EQ(r.data, params::kDescribeHash);
  EXPECT_NE(params::kDescribeHash, params::kLayoutHash) << "two fingerprints of different things";
  EXPECT_EQ(service.handle(ParamRequest{ParamCommand::state, 5, 3, 0, 0}, 0).status, ParamStatus::malformed)
      << "which = 3 is not defined";
}

// STATE says which kind of key the lock runs with (servo-fw --dev-key; issue 15).
TEST(ParamService, StateSaysWhetherTheKeyIsTheDevelopmentKey) {
  security::UnlockSession lock(security::build_time_key(), 1);
  MemoryEpochStore epochs;
  ASSERT_TRUE(lock.begin(epochs));
  app::ServoLoop loop;
  app::ParamService service(loop, nullptr);
  const ParamRequest state{ParamCommand::state, 3, protocol::kStateGeneral, 0, 0};
  service.set_development_key(true);  // no lock: no key at all, the flag stays clear
  EXPECT_EQ(service.handle(state, 0).arg & (protocol::kStateWriteLock | protocol::kStateDevelopmentKey), 0);
  service.set_lock(&lock);
  EXPECT_EQ(service.handle(state, 0).arg & (protocol::kStateWriteLock | protocol::kStateDevelopmentKey),
            protocol::kStateWriteLock | protocol::kStateDevelopmentKey);
  service.set_development_key(false);
  EXPECT_EQ(service.handle(state, 0).arg & (protocol::kStateWriteLock | protocol::kStateDevelopmentKey),
            protocol::kStateWriteLock);
}

TEST(ParamService, UnauthorizedWritesAreRejectedEveryTime) {
  const security::DeviceKey key = security::build_time_key();
  security::UnlockConfig config;
  config.inactivity_timeout_ms = 30'000;
  security::UnlockSession lock(key, 1, config);
  MemoryEpochStore epochs;
  ASSERT_TRUE(lock.begin(epochs));
  app::ServoLoop loop;
  app::ParamService service(loop, &lock);
  const auto active = loop.params();
  const auto staged = service.staged();
  const auto refused_and_unchanged = [&](std::uint64_t now, const char* why) {
    EXPECT_EQ(service.handle(write(id_of(ParamId::nn_k), 1 << 20), now).status, ParamStatus::locked) << why;
    EXPECT_EQ(service.handle(simple(ParamCommand::commit), now).status, ParamStatus::locked) << why;
    EXPECT_EQ(
        service
            .handle(ParamRequest{ParamCommand::mode, 1, protocol::kModeAdaptation, protocol::kAdaptationFreeze, 0}, now)
            .status,
        ParamStatus::locked)
        << why;
    loop.step(0);
    EXPECT_EQ(loop.params(), active) << why;
    EXPECT_EQ(service.staged(), staged) << why;
  };
  // 1. Still locked.
  refused_and_unchanged(1000, "locked");
  // Reads need no unlock.
  EXPECT_EQ(service.handle(ParamRequest{ParamCommand::read, 1, id_of(ParamId::nn_k), 0, 0}, 1000).status,
            ParamStatus::ok);
  // 2. A wrong response (one bit flipped).
  auto c = lock.request_challenge(2000);
  ASSERT_EQ(c.result, security::UnlockResult::ok);
  auto tag = security::unlock_response(key, c.challenge, 1, security::Purpose::configure);
  auto wrong = tag;
  wrong[3] ^= 0x10;
  EXPECT_EQ(lock.submit_response(2001, wrong), security::UnlockResult::wrong_response);
  refused_and_unchanged(2002, "wrong response");
  // 3. The right response to a fresh challenge unlocks; a replay of it later fails.
  c = lock.request_challenge(3000);
  tag = security::unlock_response(key, c.challenge, 1, security::Purpose::configure);
  ASSERT_EQ(lock.submit_response(3001, tag), security::UnlockResult::ok);
  EXPECT_EQ(service.handle(write(id_of(ParamId::nn_lambda), 600 << 16), 3002).status, ParamStatus::ok);
  EXPECT_EQ(service.handle(simple(ParamCommand::discard), 3003).status, ParamStatus::ok);
  lock.lock();
  EXPECT_NE(lock.submit_response(3004, tag), security::UnlockResult::ok);
  refused_and_unchanged(3005, "replayed response");
  // 4. Expired: unlock, stay idle past the inactivity timeout.
  c = lock.request_challenge(10'000);
  ASSERT_EQ(lock.submit_response(10'001, security::unlock_response(key, c.challenge, 1, security::Purpose::configure)),
            security::UnlockResult::ok);
  refused_and_unchanged(10'001 + config.inactivity_timeout_ms + 1, "expired unlock");
}

// Found by the fuzz target (tests/fuzz/regressions/locked_write_unknown_id_answers_locked): a
// locked drive answered `unknown_id` to a write of an unknown id, i.e. checked the request before
// the lock. The lock comes first (docs/security.md): every gated command answers `locked`.
TEST(ParamService, ALockedDriveAnswersLockedBeforeLookingAtTheRequest) {
  security::UnlockSession lock(security::build_time_key(), 1);
  MemoryEpochStore epochs;
  ASSERT_TRUE(lock.begin(epochs));
  app::ServoLoop loop;
  app::ParamService service(loop, &lock);
  EXPECT_EQ(service.handle(write(99, 0), 0).status, ParamStatus::locked);
  EXPECT_EQ(service.handle(write(id_of(ParamId::nn_lambda), -1), 0).status, ParamStatus::locked);  // out of range too
  EXPECT_EQ(service.handle(ParamRequest{ParamCommand::mode, 1, 9, 0, 0}, 0).status, ParamStatus::locked);
  // Unlocked, the same requests get their own reasons.
  app::ParamService open(loop, nullptr);
  EXPECT_EQ(open.handle(write(99, 0), 0).status, ParamStatus::unknown_id);
  EXPECT_EQ(open.handle(write(id_of(ParamId::nn_lambda), -1), 0).status, ParamStatus::out_of_range);
}

// The answer to an unknown command (0x80, malformed) decodes; 0x80 with another status does not.
TEST(ParamFrames, UnknownCommandAnswerDecodes) {
  std::uint8_t b[8];
  protocol::encode(protocol::ParamResponse{protocol::kUnknownCommandResponse, 5, ParamStatus::malformed, 0, 0}, b);
  protocol::ParamResponse r;
  ASSERT_EQ(protocol::decode(b, 8, r), protocol::DecodeError::none);
  EXPECT_EQ(r.command, protocol::kUnknownCommandResponse);
  EXPECT_EQ(r.seq, 5);
  b[2] = static_cast<std::uint8_t>(ParamStatus::ok);
  EXPECT_EQ(protocol::decode(b, 8, r), protocol::DecodeError::bad_value);
  b[0] = 0xFF;  // not a known command | 0x80
  b[2] = static_cast<std::uint8_t>(ParamStatus::malformed);
  EXPECT_EQ(protocol::decode(b, 8, r), protocol::DecodeError::bad_value);
}

// The cansend examples of docs/hil.md and param_frames.hpp decode to what they say.
TEST(ParamFrames, DocumentedCansendExamplesDecode) {
  const std::uint8_t kp[8] = {0x11, 0x01, 0x3C, 0xCD, 0xCC, 0xCC, 0x00, 0x00};  // 601#11013CCDCCCC0000
  ParamRequest q;
  ASSERT_EQ(protocol::decode(kp, 8, q), protocol::DecodeError::none);
  EXPECT_EQ(q, (ParamRequest{ParamCommand::write, 1, id_of(ParamId::pid_kp), 0,
                             static_cast<std::int32_t>(std::lround(0.05 * (1 << 28)))}));
  const std::uint8_t lambda[8] = {0x11, 0x01, 0x14, 0x00, 0x00, 0x58, 0x02, 0x00};  // 601#1101140000580200
  ASSERT_EQ(protocol::decode(lambda, 8, q), protocol::DecodeError::none);
  EXPECT_EQ(q.arg0, id_of(ParamId::nn_lambda));
  EXPECT_EQ(q.value, 600 << 16);
  const std::uint8_t commit[2] = {0x12, 0x02};  // 601#1202
  ASSERT_EQ(protocol::decode(commit, 2, q), protocol::DecodeError::none);
  EXPECT_EQ(q.command, ParamCommand::commit);
  const std::uint8_t padded_bad[8] = {0x12, 0x02, 0, 0, 1, 0, 0, 0};  // non-zero padding
  EXPECT_EQ(protocol::decode(padded_bad, 8, q), protocol::DecodeError::bad_value);
}

// Random bytes through the request decoder and the service: never a crash, every answer well
// formed, and nothing applied without the lock (a short deterministic fuzz; libFuzzer comes with
// the command decoder's fuzz target).
TEST(ParamService, RandomRequestsAreAnsweredAndNeverApplyWithoutTheLock) {
  const security::DeviceKey key = security::build_time_key();
  security::UnlockSession lock(key, 1);
  MemoryEpochStore epochs;
  ASSERT_TRUE(lock.begin(epochs));
  app::ServoLoop loop;
  app::ParamService service(loop, &lock);
  const auto active = loop.params();
  std::mt19937 rng(5);
  for (int n = 0; n < 200000; ++n) {
    std::uint8_t b[8];
    for (auto& x : b) x = static_cast<std::uint8_t>(rng());
    if (n % 4 == 0) b[0] = static_cast<std::uint8_t>(0x10 + rng() % 5);  // steer towards real commands
    const auto len = static_cast<std::uint8_t>(rng() % 10);
    ParamRequest q;
    if (protocol::decode(b, len, q) != protocol::DecodeError::none) continue;
    const auto r = service.handle(q, static_cast<std::uint64_t>(n));
    std::uint8_t out[8];
    protocol::encode(r, out);
    protocol::ParamResponse back;
    ASSERT_EQ(protocol::decode(out, 8, back), protocol::DecodeError::none);
    ASSERT_EQ(back, r);
  }
  loop.step(0);
  EXPECT_EQ(loop.params(), active);
}

}  // namespace

// The proposed unlock frames: codecs, a whole exchange carried in frames, and the key never
// appearing in any of them.
#include <gtest/gtest.h>

#include <vector>

#include "security/unlock_frames.hpp"
#include "session_fixture.hpp"

namespace sec = hddservo::security;
using hddservo::params::ParamStatus;
using hddservo::protocol::DecodeError;
using sec::SecurityCommand;
using sec::UnlockResult;
using namespace sec_test;

TEST(UnlockFrames, Identifiers) {
  EXPECT_EQ(hddservo::protocol::frame_id(sec::kSecurityRequestBase, 1), 0x601u);
  EXPECT_EQ(hddservo::protocol::frame_id(sec::kSecurityAckBase, 1), 0x581u);
  EXPECT_EQ(hddservo::protocol::frame_id(sec::kChallengeBase, 1), 0x281u);
  EXPECT_EQ(hddservo::protocol::frame_id(sec::kUnlockResponseBase, 1), 0x681u);
  // Function codes of their own, clear of FAULT/SAMPLE/COMMAND/HEARTBEAT.
  for (std::uint32_t base :
       {sec::kSecurityRequestBase, sec::kSecurityAckBase, sec::kChallengeBase, sec::kUnlockResponseBase}) {
    EXPECT_EQ(base & hddservo::protocol::kNodeMask, 0u);
    for (std::uint32_t used : {hddservo::protocol::kFaultBase, hddservo::protocol::kSampleBase,
                               hddservo::protocol::kCommandBase, hddservo::protocol::kHeartbeatBase})
      EXPECT_NE(base, used);
  }
}

TEST(UnlockFrames, RequestRoundTripAndRejects) {
  std::uint8_t b[8]{};
  for (const sec::SecurityRequest r :
       {sec::SecurityRequest{SecurityCommand::challenge_request, 1}, sec::SecurityRequest{SecurityCommand::lock, 0},
        sec::SecurityRequest{SecurityCommand::status, 0}}) {
    const std::uint8_t len = sec::encode(r, b);
    EXPECT_EQ(len, 8) << "the DBC's PARAM_REQUEST length";
    sec::SecurityRequest back{};
    ASSERT_EQ(sec::decode(b, len, back), DecodeError::none);
    EXPECT_EQ(back, r);
  }
  sec::SecurityRequest r{};
  const std::uint8_t challenge_req[] = {0x50, 0x01};
  EXPECT_EQ(sec::decode(challenge_req, 1, r), DecodeError::wrong_length);
  EXPECT_EQ(sec::decode(challenge_req, 0, r), DecodeError::wrong_length);
  // Zero padding up to the DBC's 8 bytes is what encode() sends; anything else after the command is refused.
  const std::uint8_t lock_padded[8] = {0x51};
  EXPECT_EQ(sec::decode(lock_padded, 8, r), DecodeError::none);
  EXPECT_EQ(r.command, SecurityCommand::lock);
  const std::uint8_t lock_junk[] = {0x51, 0x01};
  EXPECT_EQ(sec::decode(lock_junk, 2, r), DecodeError::bad_value);
  const std::uint8_t challenge_padded[8] = {0x50, 0x01};
  EXPECT_EQ(sec::decode(challenge_padded, 8, r), DecodeError::none);
  EXPECT_EQ(r.purpose, 1);
  const std::uint8_t challenge_junk[8] = {0x50, 0x01, 0, 0, 0, 0, 0, 0x7};
  EXPECT_EQ(sec::decode(challenge_junk, 8, r), DecodeError::bad_value);
  EXPECT_EQ(sec::decode(lock_padded, 9, r), DecodeError::wrong_length);
  const std::uint8_t ack_only[] = {0x53};
  EXPECT_EQ(sec::decode(ack_only, 1, r), DecodeError::bad_value);  // 0x53 is never a request
  const std::uint8_t other[] = {0x10};
  EXPECT_EQ(sec::decode(other, 1, r), DecodeError::bad_value);
}

TEST(UnlockFrames, AckRoundTripAndLayout) {
  const sec::SecurityAck a{
      SecurityCommand::unlock_result, ParamStatus::locked, UnlockResult::wrong_response, 2, 0x0102, 0x0304};
  std::uint8_t b[8]{};
  sec::encode(a, b);
  const std::uint8_t expected[8] = {0x53, 5, 6, 2, 0x02, 0x01, 0x04, 0x03};
  for (int i = 0; i < 8; ++i) EXPECT_EQ(b[i], expected[i]) << i;
  sec::SecurityAck back{};
  ASSERT_EQ(sec::decode(b, 8, back), DecodeError::none);
  EXPECT_EQ(back, a);
  EXPECT_EQ(sec::decode(b, 7, back), DecodeError::wrong_length);
  b[2] = 8;
  EXPECT_EQ(sec::decode(b, 8, back), DecodeError::bad_value);
  b[2] = 6;
  b[1] = 8;
  EXPECT_EQ(sec::decode(b, 8, back), DecodeError::bad_value);
  EXPECT_EQ(sec::to_100ms(0), 0);
  EXPECT_EQ(sec::to_100ms(1), 1);
  EXPECT_EQ(sec::to_100ms(30'000), 300);
  EXPECT_EQ(sec::to_100ms(100'000'000), 0xFFFF);
}

TEST(UnlockFrames, StatusMapping) {
  EXPECT_EQ(sec::to_param_status(UnlockResult::ok), ParamStatus::ok);
  EXPECT_EQ(sec::to_param_status(UnlockResult::wrong_response), ParamStatus::locked);
  EXPECT_EQ(sec::to_param_status(UnlockResult::no_challenge), ParamStatus::locked);
  EXPECT_EQ(sec::to_param_status(UnlockResult::challenge_expired), ParamStatus::locked);
  EXPECT_EQ(sec::to_param_status(UnlockResult::backing_off), ParamStatus::wrong_state);
  EXPECT_EQ(sec::to_param_status(UnlockResult::not_ready), ParamStatus::wrong_state);
  EXPECT_EQ(sec::to_param_status(UnlockResult::exhausted), ParamStatus::wrong_state);
  EXPECT_EQ(sec::to_param_status(UnlockResult::bad_purpose), ParamStatus::malformed);
}

namespace {
struct Frame {
  std::uint32_t id;
  std::uint8_t len;
  std::uint8_t data[8];
};

// A minimal drive-side dispatcher over the frames, as the parameter service would do it.
struct Drive {
  sec::UnlockSession& s;
  std::uint8_t node;
  std::vector<Frame> out;

  void on_frame(const Frame& f, std::uint64_t now) {
    if (f.id == sec::kSecurityRequestBase + node) {
      sec::SecurityRequest r{};
      if (sec::decode(f.data, f.len, r) != DecodeError::none) return;
      if (r.command == SecurityCommand::challenge_request) {
        const auto reply = s.request_challenge(now, r.purpose);
        if (reply.result == UnlockResult::ok) {
          Frame c{sec::kChallengeBase + node, sec::kChallengeLength, {}};
          sec::encode(reply.challenge, c.data);
          out.push_back(c);
        } else {
          ack(sec::make_ack(SecurityCommand::challenge_request, reply.result, s, now));
        }
      } else if (r.command == SecurityCommand::lock) {
        s.lock();
        ack(sec::make_ack(SecurityCommand::lock, UnlockResult::ok, s, now));
      } else {
        ack(sec::make_ack(SecurityCommand::status, UnlockResult::ok, s, now));
      }
    } else if (f.id == sec::kUnlockResponseBase + node) {
      sec::Tag t{};
      if (sec::decode_response(f.data, f.len, t) != DecodeError::none) return;
      ack(sec::make_ack(SecurityCommand::unlock_result, s.submit_response(now, t), s, now));
    }
  }
  void ack(const sec::SecurityAck& a) {
    Frame f{sec::kSecurityAckBase + node, sec::kSecurityAckLength, {}};
    sec::encode(a, f.data);
    out.push_back(f);
  }
};
}  // namespace

TEST(UnlockFrames, WholeExchangeAndTheKeyNeverOnTheBus) {
  MemoryEpochStore store;
  sec::UnlockSession s(test_key(), kDeviceId);
  ASSERT_TRUE(s.begin(store));
  Drive drive{s, 1, {}};
  std::vector<Frame> bus;  // every frame in either direction

  auto host_send = [&](const Frame& f, std::uint64_t now) {
    bus.push_back(f);
    drive.out.clear();
    drive.on_frame(f, now);
    bus.insert(bus.end(), drive.out.begin(), drive.out.end());
    return drive.out;
  };

  Frame req{0x601, 0, {}};
  req.len = sec::encode(sec::SecurityRequest{SecurityCommand::challenge_request, 1}, req.data);
  auto got = host_send(req, 100);
  ASSERT_EQ(got.size(), 1u);
  ASSERT_EQ(got[0].id, 0x281u);
  sec::Challenge c{};
  ASSERT_EQ(sec::decode_challenge(got[0].data, got[0].len, c), DecodeError::none);

  Frame resp{0x681, 8, {}};
  sec::encode_response(answer(c), resp.data);
  got = host_send(resp, 150);
  ASSERT_EQ(got.size(), 1u);
  sec::SecurityAck a{};
  ASSERT_EQ(sec::decode(got[0].data, got[0].len, a), DecodeError::none);
  EXPECT_EQ(a.command, SecurityCommand::unlock_result);
  EXPECT_EQ(a.status, ParamStatus::ok);
  EXPECT_EQ(a.unlock_left_100ms, 300);
  EXPECT_EQ(s.authorize_write(200), ParamStatus::ok);

  // The same response frame replayed: refused on the wire too.
  got = host_send(resp, 300);
  ASSERT_EQ(sec::decode(got.at(0).data, got.at(0).len, a), DecodeError::none);
  EXPECT_EQ(a.status, ParamStatus::locked);
  EXPECT_EQ(a.detail, UnlockResult::no_challenge);

  Frame lock{0x601, 0, {}};
  lock.len = sec::encode(sec::SecurityRequest{SecurityCommand::lock, 0}, lock.data);
  got = host_send(lock, 400);
  ASSERT_EQ(sec::decode(got.at(0).data, got.at(0).len, a), DecodeError::none);
  EXPECT_EQ(a.unlock_left_100ms, 0);
  EXPECT_EQ(s.authorize_write(401), ParamStatus::locked);

  // No 4-byte run of the key appears anywhere in any payload.
  const auto key = test_key();
  for (const Frame& f : bus)
    for (int i = 0; i + 4 <= f.len; ++i)
      for (std::size_t k = 0; k + 4 <= key.bytes.size(); ++k)
        EXPECT_FALSE(f.data[i] == key.bytes[k] && f.data[i + 1] == key.bytes[k + 1] &&
                     f.data[i + 2] == key.bytes[k + 2] && f.data[i + 3] == key.bytes[k + 3])
            << "frame 0x" << std::hex << f.id;
}

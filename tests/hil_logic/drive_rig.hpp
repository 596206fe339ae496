// A drive (FirmwareNode with a write lock) on one side of an in-memory bus, the host (servoctl's
// role) on the other, for the tests of the CAN services: unlock, parameter requests, samples.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <vector>

#include "fakes/memory_epoch_store.hpp"
#include "fake_bus.hpp"
#include "hil/firmware_node.hpp"
#include "params/scenarios.hpp"
#include "security/device_key.hpp"
#include "security/unlock_frames.hpp"

namespace testing_support {
using namespace hddservo;
using params::ParamId;
using params::ParamStatus;
using protocol::ParamCommand;
using protocol::ParamRequest;
using protocol::ParamResponse;
using security::SecurityAck;
using security::SecurityCommand;
using security::UnlockResult;

inline constexpr std::uint8_t kNode = 1;
inline constexpr std::uint32_t kDeviceId = 1;
inline constexpr std::int64_t kMs = 1'000'000;

using MemoryEpochStore = hddservo::test::MemoryEpochStore;  // tests/support/fakes

// The drive on one side of an in-memory bus, the host (servoctl's role) on the other. Samples
// are fed directly (ADC counts 0); the test looks at what the firmware sends back.
struct LockRig {
  FakeBus bus;
  MemoryEpochStore epochs;
  security::UnlockSession session{security::build_time_key(), kDeviceId};
  std::unique_ptr<hil::FirmwareNode<FakeEndpoint>> fw =
      std::make_unique<hil::FirmwareNode<FakeEndpoint>>(bus.firmware, opts());
  std::int64_t now_ns = 1000 * kMs;
  std::uint32_t next_index = 0;
  std::uint8_t seq = 0;

  static hil::FirmwareNodeOptions opts() {
    hil::FirmwareNodeOptions o;
    o.hold_limit = std::chrono::milliseconds(500);
    o.peer_timeout = std::chrono::hours(1);
    return o;
  }
  static params::ParamSet pid_sine() {
    auto set = params::default_params();
    params::apply_scenario(set, params::Scenario::sine200);
    set.set<ParamId::controller>(1);
    return set;
  }
  explicit LockRig(const params::ParamSet& set = pid_sine()) {
    EXPECT_EQ(fw->loop().stage(set).status, ParamStatus::ok);
    EXPECT_TRUE(session.begin(epochs, 0));
    fw->set_write_lock(&session);
    run_samples(10);
  }

  // Delivers f to the firmware, returns everything it sent back (COMMANDs included).
  std::vector<hal::CanFrame> deliver(const hal::CanFrame& f) {
    EXPECT_EQ(bus.plant.send(f), hal::CanSendStatus::ok);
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

inline std::int32_t kp_raw(double v_per_um) { return static_cast<std::int32_t>(std::lround(v_per_um * (1 << 28))); }
inline ParamRequest write_kp(double v) {
  return {ParamCommand::write, 0, static_cast<std::uint8_t>(ParamId::pid_kp), 0, kp_raw(v)};
}
inline ParamRequest simple(ParamCommand c) { return {c, 0, 0, 0, 0}; }

}  // namespace testing_support

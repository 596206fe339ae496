// The HIL node logic over an in-memory bus: lockstep gives the in-process trajectory bit for bit;
// every fault of the protocol is counted and handled as docs/hil.md says.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <memory>
#include <vector>

#include "fake_bus.hpp"
#include "hil/firmware_node.hpp"
#include "hil/plant_node.hpp"
#include "loop/trajectory.hpp"
#include "params/scenarios.hpp"
#include "sim/params.hpp"

namespace {
using namespace hddservo;
using testing_support::FakeBus;
using testing_support::FakeEndpoint;

params::ParamSet scenario_set(int controller, params::Scenario s) {
  auto set = params::default_params();
  params::apply_scenario(set, s);
  set.set<params::ParamId::controller>(controller);
  return set;
}

struct Rig {
  FakeBus bus;
  loop::DriveSide drive;
  std::unique_ptr<hil::FirmwareNode<FakeEndpoint>> fw;
  hil::PlantNode<FakeEndpoint> plant;
  Rig(const params::ParamSet& set, const hil::FaultInjection& faults = {}, hil::FirmwareNodeOptions fo = {})
      : drive(sim::load_preset("hdd")),
        fw(std::make_unique<hil::FirmwareNode<FakeEndpoint>>(bus.firmware, fo)),
        plant(bus.plant, drive, 1, faults) {
    EXPECT_EQ(fw->loop().stage(set).status, params::ParamStatus::ok);
  }
  // One lockstep sample: SAMPLE out, everything the firmware has delivered, COMMAND back.
  loop::PlantSample sample(bool last, std::int64_t now_ns) {
    plant.send_sample(last);
    hal::CanFrame f;
    while (bus.firmware.receive(f)) fw->on_frame(f, now_ns);
    while (bus.plant.receive(f)) plant.on_frame(f);
    return plant.advance();
  }
};

TEST(HilNodes, LockstepIsBitIdenticalToTheInProcessLoop) {
  for (int controller : {1, 2}) {
    const auto set = scenario_set(controller, params::Scenario::step5);
    const auto reference = loop::run_in_process(sim::load_preset("hdd"), set, 3000);
    Rig rig(set);
    std::vector<loop::PlantSample> rows;
    for (std::uint32_t k = 0; k < 3000; ++k) rows.push_back(rig.sample(k == 2999, k * 100000));
    EXPECT_EQ(loop::plant_csv(rows), loop::plant_csv(reference.plant)) << "controller " << controller;
    EXPECT_EQ(rig.plant.counters().commands, 3000u);
    EXPECT_EQ(rig.fw->counters().samples, 3000u);
    EXPECT_EQ(rig.plant.counters().missing_commands, 0u);
  }
}

TEST(HilNodes, GapsDuplicatesStaleAndMalformedFramesAreCountedNotApplied) {
  hil::FaultInjection faults;
  faults.drop_from = 100;
  faults.drop_count = 5;
  faults.duplicate_every = 50;
  faults.stale_every = 70;
  faults.malformed_every = 30;
  Rig rig(scenario_set(2, params::Scenario::sine200), faults);
  for (std::uint32_t k = 0; k < 1000; ++k) rig.sample(false, k * 100000);
  const auto& c = rig.fw->counters();
  EXPECT_EQ(c.missed, 5u);  // one gap of five
  EXPECT_EQ(c.samples, 1000u - 5u);
  EXPECT_EQ(c.stale, 1000u / 50 + (1000u / 70));         // duplicates and out-of-order resends
  EXPECT_EQ(c.malformed, 1000u / 30);                    // the 7-byte SAMPLEs
  EXPECT_EQ(c.unknown_ids, 1000u / 30);                  // the unknown id
  EXPECT_EQ(rig.plant.counters().missing_commands, 5u);  // the plant held its code over the gap
  EXPECT_EQ(rig.plant.counters().stale_commands, 0u);    // nothing answered twice
}

TEST(HilNodes, MissingSamplesHoldThenSafeZeroThenPeerLost) {
  hil::FirmwareNodeOptions fo;
  fo.hold_limit = std::chrono::milliseconds(1);
  fo.peer_timeout = std::chrono::milliseconds(50);
  Rig rig(scenario_set(1, params::Scenario::step5), {}, fo);
  std::int64_t t = 0;
  for (std::uint32_t k = 0; k < 200; ++k, t += 100000) rig.sample(false, t);
  const std::int64_t last_sample = t - 100000;
  ASSERT_NE(rig.fw->loop().last().dac_counts, 0);
  // The plant goes quiet: within the hold limit nothing happens (the DAC holds its last code).
  EXPECT_EQ(rig.fw->on_idle(last_sample + 900000), hil::NodeEvent::none);
  EXPECT_FALSE(rig.fw->in_safe_zero());
  // At the limit: a COMMAND with code 0 and the safe-zero bit, and a FAULT frame.
  EXPECT_EQ(rig.fw->on_idle(last_sample + 1000000), hil::NodeEvent::safe_zero);
  hal::CanFrame f;
  ASSERT_TRUE(rig.bus.plant.receive(f));
  protocol::CommandFrame c;
  ASSERT_EQ(protocol::decode(f.data.data(), f.length, c), protocol::DecodeError::none);
  EXPECT_EQ(c.dac_code, 0);
  EXPECT_TRUE(c.status & protocol::kStatusSafeZero);
  ASSERT_TRUE(rig.bus.plant.receive(f));
  EXPECT_EQ(f.id, protocol::frame_id(protocol::kFaultBase, 1));
  protocol::FaultFrame fault;
  ASSERT_EQ(protocol::decode(f.data.data(), f.length, fault), protocol::DecodeError::none);
  EXPECT_EQ(fault.code, protocol::kFaultSamplesStopped);
  EXPECT_EQ(fault.last_index, 199u);
  EXPECT_EQ(rig.fw->on_idle(last_sample + 2000000), hil::NodeEvent::none);  // reported once
  // Much later: the plant is gone.
  EXPECT_EQ(rig.fw->on_idle(last_sample + 49000000), hil::NodeEvent::none);
  EXPECT_EQ(rig.fw->on_idle(last_sample + 50000000), hil::NodeEvent::peer_lost);
}

TEST(HilNodes, SafeZeroCommandIsObeyedByThePlantAndControlResumes) {
  hil::FirmwareNodeOptions fo;
  fo.hold_limit = std::chrono::milliseconds(1);
  Rig rig(scenario_set(1, params::Scenario::step5), {}, fo);
  std::int64_t t = 0;
  for (std::uint32_t k = 0; k < 50; ++k, t += 100000) rig.sample(false, t);
  ASSERT_EQ(rig.fw->on_idle(t + 2000000), hil::NodeEvent::safe_zero);
  hal::CanFrame f;
  while (rig.bus.plant.receive(f)) rig.plant.on_frame(f);
  EXPECT_EQ(rig.plant.counters().safe_zero_commands, 1u);
  // The plant, stalled, advances one period without a COMMAND: it now holds zero.
  EXPECT_EQ(rig.plant.advance().dac_code, 0);
  // Samples come back: the firmware serves them, the gap is counted, the fault stays reported.
  rig.plant.send_sample(false);
  while (rig.bus.firmware.receive(f)) rig.fw->on_frame(f, t + 3000000);
  while (rig.bus.plant.receive(f)) rig.plant.on_frame(f);
  ASSERT_TRUE(rig.plant.command().has_value());
  EXPECT_TRUE(rig.plant.command()->status & protocol::kStatusSafeZero);
  EXPECT_TRUE(rig.plant.command()->status & protocol::kStatusSampleMissed);
  EXPECT_FALSE(rig.fw->in_safe_zero());
  EXPECT_EQ(rig.fw->counters().missed, 1u);
}

TEST(HilNodes, AGainChangedOverCanMidRunLandsOnASampleBoundary) {
  Rig rig(scenario_set(1, params::Scenario::sine200));
  std::int64_t t = 0;
  for (std::uint32_t k = 0; k < 500; ++k, t += 100000) rig.sample(false, t);
  const std::uint8_t generation_before =
      rig.plant.counters().commands ? static_cast<std::uint8_t>(rig.fw->loop().generation()) : 0;
  // The host (on the plant's side of the bus) writes pid_kp = 0.05 V/um and commits, between samples.
  const auto send_request = [&](const protocol::ParamRequest& q) {
    hal::CanFrame f{};
    f.id = protocol::frame_id(protocol::kParamRequestBase, 1);
    f.length = protocol::encode(q, f.data.data());
    EXPECT_EQ(rig.bus.plant.send(f), hal::CanSendStatus::ok);
    hal::CanFrame in;
    while (rig.bus.firmware.receive(in)) rig.fw->on_frame(in, t);
    protocol::ParamResponse r{};
    while (rig.bus.plant.receive(in)) {
      if (in.id == protocol::frame_id(protocol::kParamResponseBase, 1)) {
        EXPECT_EQ(protocol::decode(in.data.data(), in.length, r), protocol::DecodeError::none);
      }
    }
    return r;
  };
  const std::int32_t kp_raw = static_cast<std::int32_t>(std::lround(0.05 * (1 << 28)));
  EXPECT_EQ(
      send_request({protocol::ParamCommand::write, 1, static_cast<std::uint8_t>(params::ParamId::pid_kp), 0, kp_raw})
          .status,
      params::ParamStatus::ok);
  const auto committed = send_request({protocol::ParamCommand::commit, 2, 0, 0, 0});
  ASSERT_EQ(committed.status, params::ParamStatus::ok);
  EXPECT_EQ(committed.data, rig.fw->loop().generation() + 1);
  // The very next sample runs with the new set: its COMMAND carries the new generation and a
  // command computed with the new kp.
  rig.plant.send_sample(false);
  hal::CanFrame in;
  while (rig.bus.firmware.receive(in)) rig.fw->on_frame(in, t);
  while (rig.bus.plant.receive(in)) rig.plant.on_frame(in);
  ASSERT_TRUE(rig.plant.command().has_value());
  EXPECT_EQ(rig.plant.command()->generation, static_cast<std::uint8_t>(generation_before + 1));
  EXPECT_EQ(rig.fw->loop().last().generation, committed.data);
  EXPECT_EQ(rig.fw->loop().active_config().pid.kp.raw, kp_raw);
  EXPECT_EQ(rig.fw->loop().last().index, 500u);
  EXPECT_EQ(rig.fw->counters().param_requests, 2u);
  // A malformed request is answered with `malformed`, nothing changes.
  EXPECT_EQ(send_request({protocol::ParamCommand::write, 3, 99, 0, 1}).status, params::ParamStatus::unknown_id);
}

// FirmwareNode is ServoApp over the Linux board: HEARTBEAT, FAULT and the answers come from
// ServoApp::service(), the code the MCU images run. The heartbeat's state follows the drive
// (waiting, running, safe zero, running again), an ADC over-range is reported as the images
// report it, and a response the bus refuses is held and sent on a later pass, not dropped.
struct DirectRig {
  // A bus endpoint that refuses every send while `full` (a full TX queue).
  struct Endpoint {
    FakeEndpoint inner;
    bool full = false;
    hal::CanSendStatus send(const hal::CanFrame& f) { return full ? hal::CanSendStatus::queue_full : inner.send(f); }
    bool receive(hal::CanFrame& out) { return inner.receive(out); }
    bool set_filters(const hal::CanFilter* f, std::size_t n) { return inner.set_filters(f, n); }
    hal::CanErrorState error_state() const { return inner.error_state(); }
    hal::CanCounters counters() const { return inner.counters(); }
  };
  FakeBus bus;
  Endpoint endpoint{bus.firmware};
  hil::FirmwareNode<Endpoint> fw{endpoint, options()};
  std::uint32_t next = 0;
  static hil::FirmwareNodeOptions options() {
    hil::FirmwareNodeOptions o;
    o.hold_limit = std::chrono::milliseconds(1);
    o.peer_timeout = std::chrono::hours(1);
    return o;
  }
  hil::NodeEvent sample(std::int64_t now_ns, std::int16_t adc = 0, std::uint8_t flags = 0) {
    hal::CanFrame f{};
    f.id = protocol::frame_id(protocol::kSampleBase, 1);
    f.length = protocol::kSampleLength;
    protocol::encode(protocol::SampleFrame{next++, adc, flags}, f.data.data());
    return fw.on_frame(f, now_ns);
  }
  std::vector<hal::CanFrame> sent(std::uint32_t base) {
    std::vector<hal::CanFrame> out;
    hal::CanFrame f;
    while (bus.plant.receive(f))
      if (f.id == protocol::frame_id(base, 1)) out.push_back(f);
    return out;
  }
  std::vector<protocol::DriveState> heartbeat_states() {
    std::vector<protocol::DriveState> states;
    for (const auto& f : sent(protocol::kHeartbeatBase)) {
      protocol::HeartbeatFrame h;
      EXPECT_EQ(protocol::decode(f.data.data(), f.length, h), protocol::DecodeError::none);
      states.push_back(h.state);
    }
    return states;
  }
};

TEST(HilNodes, HeartbeatAndFaultsAreServoAppsOwn) {
  using S = protocol::DriveState;
  DirectRig rig;
  EXPECT_EQ(rig.fw.on_idle(0), hil::NodeEvent::none);
  EXPECT_EQ(rig.heartbeat_states(), std::vector<S>{S::waiting_for_samples});
  std::int64_t t = 0;
  for (int k = 0; k < 1000; ++k) rig.sample(t += 100000);  // 100 ms: one more heartbeat
  EXPECT_EQ(rig.heartbeat_states(), std::vector<S>{S::running});
  ASSERT_EQ(rig.fw.on_idle(t + 1000000), hil::NodeEvent::safe_zero);
  EXPECT_EQ(rig.fw.on_idle(t += 150000000), hil::NodeEvent::none);  // 150 ms quiet: heartbeat
  EXPECT_EQ(rig.heartbeat_states(), std::vector<S>{S::safe_zero});
  rig.sample(t += 100000);
  // 100 ms on: the pass reports the resumed drive, then the watchdog trips again.
  EXPECT_EQ(rig.fw.on_idle(t += 100000000), hil::NodeEvent::safe_zero);
  EXPECT_EQ(rig.heartbeat_states(), std::vector<S>{S::running});
  EXPECT_EQ(rig.fw.heartbeats_sent(), 4u);
  // An over-range sample: FAULT adc_over_range carrying the SAMPLE's index, as the images send it.
  const std::uint32_t index = rig.next;
  rig.sample(t += 100000, 32767, protocol::kSampleOverRange);
  const auto faults = rig.sent(protocol::kFaultBase);
  ASSERT_EQ(faults.size(), 1u);
  protocol::FaultFrame fault;
  ASSERT_EQ(protocol::decode(faults[0].data.data(), faults[0].length, fault), protocol::DecodeError::none);
  EXPECT_EQ(fault.code, protocol::kFaultAdcOverRangeCode);
  EXPECT_EQ(fault.last_index, index);
}

TEST(HilNodes, AResponseTheBusRefusesIsHeldAndSentLaterNotDropped) {
  DirectRig rig;
  rig.sample(100000);
  (void)rig.sent(protocol::kParamResponseBase);
  rig.endpoint.full = true;
  hal::CanFrame q{};
  q.id = protocol::frame_id(protocol::kParamRequestBase, 1);
  q.length = protocol::encode(protocol::ParamRequest{protocol::ParamCommand::get_info, 7, 0, 0, 0}, q.data.data());
  rig.fw.on_frame(q, 200000);
  q.data[1] = 8;  // a second request waits in the board's inbox behind the held response
  rig.fw.on_frame(q, 200000);
  EXPECT_TRUE(rig.sent(protocol::kParamResponseBase).empty());
  EXPECT_GE(rig.fw.app().service_counters().response_retries, 1u);
  rig.endpoint.full = false;
  rig.fw.on_idle(300000);
  std::vector<int> seqs;
  for (const auto& f : rig.sent(protocol::kParamResponseBase)) {
    protocol::ParamResponse r;
    ASSERT_EQ(protocol::decode(f.data.data(), f.length, r), protocol::DecodeError::none);
    seqs.push_back(r.seq);
  }
  EXPECT_EQ(seqs, (std::vector<int>{7, 8}));
  EXPECT_EQ(rig.fw.counters().param_requests, 2u);
}

// Found by the fuzz target (tests/fuzz/regressions/response_code_as_request_is_unknown): a
// response code sent as a request (0xA0 = MODE | 0x80) was answered as a malformed MODE, and an
// unknown command's answer (0x80) did not decode with the protocol's own decoder. Every frame on
// the request id gets one answer that decodes: the command echoed when known, 0x80 otherwise.
TEST(HilNodes, EveryRequestFrameGetsOneAnswerThatDecodes) {
  Rig rig(scenario_set(1, params::Scenario::step5));
  const auto answer = [&](std::initializer_list<std::uint8_t> bytes) {
    hal::CanFrame f{};
    f.id = protocol::frame_id(protocol::kParamRequestBase, 1);
    f.length = static_cast<std::uint8_t>(bytes.size());
    std::copy(bytes.begin(), bytes.end(), f.data.begin());
    rig.fw->on_frame(f, 0);
    std::vector<protocol::ParamResponse> answers;
    hal::CanFrame in;
    while (rig.bus.plant.receive(in)) {
      if (in.id != protocol::frame_id(protocol::kParamResponseBase, 1)) continue;
      protocol::ParamResponse r{};
      EXPECT_EQ(protocol::decode(in.data.data(), in.length, r), protocol::DecodeError::none) << int(in.data[0]);
      answers.push_back(r);
    }
    EXPECT_EQ(answers.size(), 1u);
    return answers.empty() ? protocol::ParamResponse{} : answers[0];
  };
  for (std::uint8_t unknown : {0x00, 0x7F, 0xA0, 0x91, 0xFF}) {
    const auto r = answer({unknown, 0x42});
    EXPECT_EQ(r.command, protocol::kUnknownCommandResponse) << int(unknown);
    EXPECT_EQ(r.seq, 0x42);
    EXPECT_EQ(r.status, params::ParamStatus::malformed);
  }
  const auto short_write = answer({0x11, 0x43, 0x3C});  // known, too short: echoed
  EXPECT_EQ(short_write.command, 0x91);
  EXPECT_EQ(short_write.status, params::ParamStatus::malformed);
  EXPECT_EQ(answer({}).command, protocol::kUnknownCommandResponse);
}

}  // namespace

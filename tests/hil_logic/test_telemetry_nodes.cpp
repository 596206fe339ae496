// Telemetry and capture end to end over the in-memory bus: the host's view (StreamAssembler,
// CaptureAssembler) against the firmware's own per-sample words, frames dropped on purpose.
#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <set>

#include "fake_bus.hpp"
#include "hil/firmware_node.hpp"
#include "hil/plant_node.hpp"
#include "hil/telemetry_client.hpp"
#include "params/scenarios.hpp"
#include "sim/params.hpp"

namespace {
using namespace hddservo;
using protocol::Signal;
using protocol::TelemetryCommand;
using testing_support::FakeBus;
using testing_support::FakeEndpoint;

struct TelemetryRig {
  FakeBus bus;
  loop::DriveSide drive;
  std::unique_ptr<hil::FirmwareNode<FakeEndpoint>> fw;
  hil::PlantNode<FakeEndpoint> plant;
  std::map<std::uint32_t, app::TelemetrySample> truth;  // index -> the firmware's words after that sample
  std::vector<protocol::ValueFrame> telemetry, capture;
  std::vector<protocol::TelemetryResponse> responses;
  std::uint8_t seq = 0;

  TelemetryRig(int controller, params::Scenario scenario)
      : drive(sim::load_preset("hdd")),
        fw(std::make_unique<hil::FirmwareNode<FakeEndpoint>>(bus.firmware, hil::FirmwareNodeOptions{})),
        plant(bus.plant, drive, 1, {}) {
    auto set = params::default_params();
    params::apply_scenario(set, scenario);
    set.set<params::ParamId::controller>(controller);
    EXPECT_EQ(fw->loop().stage(set).status, params::ParamStatus::ok);
  }
  // Frames the firmware sent, sorted to the plant and to the host.
  void deliver() {
    hal::CanFrame f;
    while (bus.plant.receive(f)) {
      protocol::ValueFrame v;
      if (f.id == protocol::frame_id(protocol::kTelemetryBase, 1)) {
        ASSERT_EQ(protocol::decode(f.data.data(), f.length, v), protocol::DecodeError::none);
        telemetry.push_back(v);
      } else if (f.id == protocol::frame_id(protocol::kCaptureDataBase, 1)) {
        ASSERT_EQ(protocol::decode(f.data.data(), f.length, v), protocol::DecodeError::none);
        capture.push_back(v);
      } else if (f.id == protocol::frame_id(protocol::kParamResponseBase, 1)) {
        protocol::TelemetryResponse r;
        ASSERT_EQ(protocol::decode(f.data.data(), f.length, r), protocol::DecodeError::none);
        responses.push_back(r);
      } else {
        plant.on_frame(f);
      }
    }
  }
  void sample(std::int64_t now_ns) {
    plant.send_sample(false);
    hal::CanFrame f;
    while (bus.firmware.receive(f)) fw->on_frame(f, now_ns);
    auto words = app::telemetry_sample(fw->loop());
    words.v[static_cast<std::uint8_t>(Signal::w_hat_max)] = app::w_hat_max_raw(fw->loop());
    truth[words.v[0]] = words;
    deliver();
    plant.advance();
  }
  protocol::TelemetryResponse ask(protocol::TelemetryRequest q) {
    q.seq = ++seq;
    hal::CanFrame f{};
    f.id = protocol::frame_id(protocol::kParamRequestBase, 1);
    f.length = protocol::encode(q, f.data.data());
    EXPECT_EQ(bus.plant.send(f), hal::CanSendStatus::ok);
    hal::CanFrame in;
    while (bus.firmware.receive(in)) fw->on_frame(in, 0);
    responses.clear();
    deliver();
    EXPECT_EQ(responses.size(), 1u);
    return responses.empty() ? protocol::TelemetryResponse{} : responses.back();
  }
  // Background passes with no sample (an upload spreads over them).
  void idle(int passes) {
    for (int i = 0; i < passes; ++i) {
      fw->service();
      deliver();
    }
  }
};

constexpr std::uint16_t kAllStreamable = protocol::kSelectableMask;

TEST(Telemetry, StreamCarriesTheFirmwaresOwnWordsForEveryDecimatedSample) {
  TelemetryRig rig(2, params::Scenario::sine200);
  for (int k = 0; k < 300; ++k) rig.sample(std::int64_t{k} * 100000);  // adaptation under way
  constexpr std::uint16_t kDecimation = 30;  // the fastest all ten signals get within the bus budget
  const auto r = rig.ask({TelemetryCommand::stream_start, 0, kAllStreamable, kDecimation, 0, 0, 0});
  ASSERT_EQ(r.status, params::ParamStatus::ok);
  EXPECT_EQ(r.arg, 11u);  // k + 10 signals
  for (int k = 300; k < 300 + 100 * kDecimation; ++k) rig.sample(std::int64_t{k} * 100000);
  const auto stop = rig.ask({TelemetryCommand::stream_stop, 0, 0, 0, 0, 0, 0});
  EXPECT_EQ(stop.data, rig.telemetry.size());
  hil::StreamAssembler host(kAllStreamable, kDecimation);
  for (const auto& f : rig.telemetry) host.add(f);
  host.finish(stop.data);
  EXPECT_EQ(host.lost(), 0u);
  EXPECT_EQ(host.inconsistent(), 0u);
  ASSERT_EQ(host.rows().size(), 100u);
  std::uint32_t expected_k = 300;
  bool some_nonzero_estimate = false;
  for (const auto& row : host.rows()) {
    ASSERT_TRUE(row.complete(kAllStreamable));
    EXPECT_EQ(row.k, expected_k);
    const auto& t = rig.truth.at(row.k);
    for (std::uint8_t s = 1; s < protocol::kSignalCount; ++s)
      EXPECT_EQ(row.raw[s], t.v[s]) << "k " << row.k << " signal " << int(s);
    some_nonzero_estimate = some_nonzero_estimate || (t[Signal::m_hat] != 0 && t[Signal::w_hat_max] != 0);
    expected_k += kDecimation;
  }
  EXPECT_TRUE(some_nonzero_estimate);  // the comparison covered live estimates, not zeros
  // Stopped: no more frames.
  const auto before = rig.telemetry.size();
  for (int k = 3300; k < 3400; ++k) rig.sample(std::int64_t{k} * 100000);
  EXPECT_EQ(rig.telemetry.size(), before);
}

// A stream over the bus budget (half of 1 Mbit/s in 135-bit frames: 3703 frames/s) would outrank
// the parameter, lock and heartbeat frames: refused, with the smallest decimation that fits.
TEST(Telemetry, AStreamOverTheBusBudgetIsRefusedWithTheDecimationThatFits) {
  TelemetryRig rig(1, params::Scenario::step5);
  auto r = rig.ask({TelemetryCommand::stream_start, 0, kAllStreamable, 1, 0, 0, 0});  // 110000 frames/s
  EXPECT_EQ(r.status, params::ParamStatus::out_of_range);
  EXPECT_EQ(r.arg, 11u);
  EXPECT_EQ(r.data, 30u);
  r = rig.ask({TelemetryCommand::stream_start, 0, kAllStreamable, 29, 0, 0, 0});  // 3793 frames/s
  EXPECT_EQ(r.status, params::ParamStatus::out_of_range);
  EXPECT_EQ(r.data, 30u);
  for (int k = 0; k < 100; ++k) rig.sample(std::int64_t{k} * 100000);
  EXPECT_TRUE(rig.telemetry.empty()) << "a refused stream sends nothing";
  EXPECT_EQ(rig.ask({TelemetryCommand::stream_start, 0, 1u << 1, 5, 0, 0, 0}).data, 6u);  // e: 2 frames, 4000/s > 3703
  EXPECT_EQ(rig.ask({TelemetryCommand::stream_start, 0, 1u << 1, 6, 0, 0, 0}).status, params::ParamStatus::ok);
  EXPECT_EQ(rig.ask({TelemetryCommand::stream_start, 0, kAllStreamable, 30, 0, 0, 0}).status, params::ParamStatus::ok);
  for (int k = 100; k < 160; ++k) rig.sample(std::int64_t{k} * 100000);
  EXPECT_GE(rig.telemetry.size(), 11u);  // whole groups of 11
  EXPECT_EQ(rig.telemetry.size() % 11, 0u);
}

TEST(Telemetry, EveryDroppedFrameIsCountedAndTheRestStillLandsInItsRow) {
  TelemetryRig rig(1, params::Scenario::step5);
  const std::uint16_t mask = (1u << 1) | (1u << 4) | (1u << 10);  // e, u, generation: 4 frames per group
  // 20000 frames/s, over a 1 Mbit/s bus budget: lifted (the in-memory bus has no bit rate) so
  // that the 16-bit sequence wraps within a short test.
  rig.fw->telemetry().set_stream_budget_frames_per_s(20000);
  ASSERT_EQ(rig.ask({TelemetryCommand::stream_start, 0, mask, 2, 0, 0, 0}).status, params::ParamStatus::ok);
  // 40000 samples: 20000 groups, 80000 frames, so the 16-bit sequence wraps.
  for (int k = 0; k < 40000; ++k) rig.sample(std::int64_t{k} * 100000);
  const auto stop = rig.ask({TelemetryCommand::stream_stop, 0, 0, 0, 0, 0, 0});
  ASSERT_EQ(stop.data, rig.telemetry.size());
  ASSERT_GT(stop.data, 65536u);
  hil::StreamAssembler host(mask, 2);
  std::set<std::size_t> dropped;
  for (std::size_t i = 0; i < rig.telemetry.size(); ++i) {
    const bool drop =
        i % 13 == 5 || (i >= 1000 && i < 1020) || (i >= 65500 && i < 65800) || i + 3 >= rig.telemetry.size();
    if (drop) {
      dropped.insert(i);
      continue;
    }
    host.add(rig.telemetry[i]);
  }
  host.finish(stop.data);
  EXPECT_EQ(host.lost(), dropped.size());
  EXPECT_EQ(host.inconsistent(), 0u);
  ASSERT_EQ(host.rows().size(), 20000u);
  for (std::size_t g = 0; g < host.rows().size(); ++g) {
    const auto& row = host.rows()[g];
    ASSERT_TRUE(row.have_k);  // lost k frames are reconstructed from the decimation
    EXPECT_EQ(row.k, 2u * g);
    const auto& t = rig.truth.at(row.k);
    for (std::uint8_t slot = 1; slot <= 3; ++slot) {
      const Signal s = hil::signals_of(mask)[slot - 1];
      const bool lost = dropped.count(g * 4 + slot) != 0;
      EXPECT_EQ(row.have[static_cast<std::uint8_t>(s)], !lost);
      if (!lost) {
        EXPECT_EQ(row.raw[static_cast<std::uint8_t>(s)], t[s]);
      }
    }
  }
  // A CSV row with a lost value has an empty field there.
  const std::string csv = hil::telemetry_csv(host.rows(), mask);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "k,t_s,e_um,u_V,generation");
  EXPECT_NE(csv.find(",,"), std::string::npos);
}

TEST(Telemetry, TriggeredCaptureUploadsTheFirmwaresWordsBitForBit) {
  TelemetryRig rig(2, params::Scenario::step5);
  const std::uint16_t mask = protocol::kCapturableMask;  // every capturable signal (ten, d included)
  const auto n_signals = static_cast<std::uint32_t>(protocol::popcount16(mask));
  ASSERT_EQ(n_signals, 10u);
  const std::uint16_t samples = 1500;
  ASSERT_EQ(rig.ask({TelemetryCommand::capture_level, 0, 0, 0, 0, 0, hil::raw_value(Signal::x_d, 0.25)}).status,
            params::ParamStatus::ok);
  const auto arm = rig.ask(
      {TelemetryCommand::capture_arm, 0, mask, samples, static_cast<std::uint8_t>(protocol::Trigger::step), 0, 0});
  ASSERT_EQ(arm.status, params::ParamStatus::ok);
  EXPECT_EQ(arm.data, app::kCaptureWords / n_signals);
  EXPECT_EQ(rig.ask({TelemetryCommand::capture_status, 0, 0, 0, 0, 0, 0}).arg,
            static_cast<std::uint8_t>(protocol::CaptureState::armed));
  for (int k = 0; k < 6000; ++k) rig.sample(std::int64_t{k} * 100000);
  const auto st = rig.ask({TelemetryCommand::capture_status, 0, 0, 0, 0, 0, 0});
  ASSERT_EQ(st.arg, static_cast<std::uint8_t>(protocol::CaptureState::done));
  EXPECT_EQ(st.data, samples);
  const std::uint32_t first = rig.ask({TelemetryCommand::capture_index, 0, 0, 0, 0, 0, 0}).data;
  // The trigger: the first sample whose reference jumped (step5: 5 um square wave).
  ASSERT_GT(first, 0u);
  EXPECT_GE(std::abs(rig.truth.at(first)[Signal::x_d] - rig.truth.at(first - 1)[Signal::x_d]),
            hil::raw_value(Signal::x_d, 0.25));
  for (std::uint32_t k = 1; k < first; ++k) EXPECT_EQ(rig.truth.at(k)[Signal::x_d], rig.truth.at(k - 1)[Signal::x_d]);
  // Upload in chunks of 100 samples, dropping some frames of the second chunk on the way: the
  // assembler sees the gap and the chunk is asked for again.
  hil::CaptureAssembler host(mask, samples);
  for (std::uint16_t at = 0; at < samples; at = static_cast<std::uint16_t>(at + 100)) {
    const auto up = rig.ask({TelemetryCommand::capture_upload, 0, at, 100, 0, 0, 0});
    ASSERT_EQ(up.status, params::ParamStatus::ok);
    EXPECT_EQ(up.data, 100u * n_signals);
    rig.idle(100);
    std::size_t n = 0;
    for (const auto& f : rig.capture)
      if (!(at == 100 && n++ % 17 == 3)) host.add(f);
    if (at == 100) {
      EXPECT_GT(host.missing_in(at, 100), 0u);
      rig.capture.clear();
      ASSERT_EQ(rig.ask({TelemetryCommand::capture_upload, 0, at, 100, 0, 0, 0}).status, params::ParamStatus::ok);
      rig.idle(100);
      for (const auto& f : rig.capture) host.add(f);
    }
    EXPECT_EQ(host.missing_in(at, 100), 0u);
    rig.capture.clear();
  }
  EXPECT_EQ(host.inconsistent(), 0u);
  for (std::uint32_t i = 0; i < samples; ++i) {
    const auto& t = rig.truth.at(first + i);
    for (std::size_t slot = 0; slot < host.signals().size(); ++slot)
      ASSERT_EQ(host.raw(i, slot), t[host.signals()[slot]])
          << "sample " << i << " signal " << int(host.signals()[slot]);
  }
  const std::string csv = host.csv(first);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "k,t_s,e_um,x_um,x_d_um,u_V,sigma_hat_V_s_per_um,m_hat_V_s2_per_um,phi_hat_V,faults,generation,d_V");
}

TEST(Telemetry, BadRequestsAreRefusedNamingWhatAndChangeNothing) {
  TelemetryRig rig(1, params::Scenario::sine200);
  // decimation 0, undefined signal bits, no signals
  EXPECT_EQ(rig.ask({TelemetryCommand::stream_start, 0, 1u << 1, 0, 0, 0, 0}).status,
            params::ParamStatus::out_of_range);
  EXPECT_EQ(rig.ask({TelemetryCommand::stream_start, 0, 1u << 12, 10, 0, 0, 0}).status,
            params::ParamStatus::unknown_id);
  EXPECT_EQ(rig.ask({TelemetryCommand::stream_start, 0, 0, 10, 0, 0, 0}).status, params::ParamStatus::malformed);
  for (int k = 0; k < 50; ++k) rig.sample(std::int64_t{k} * 100000);
  EXPECT_TRUE(rig.telemetry.empty());
  // A capture bigger than the buffer: refused with the capacity for that mask; nothing armed.
  const std::uint16_t four = (1u << 1) | (1u << 2) | (1u << 3) | (1u << 4);
  const auto big = rig.ask({TelemetryCommand::capture_arm, 0, four, 4097, 0, 0, 0});
  EXPECT_EQ(big.status, params::ParamStatus::out_of_range);
  EXPECT_EQ(big.data, 4096u);
  EXPECT_EQ(rig.ask({TelemetryCommand::capture_status, 0, 0, 0, 0, 0, 0}).arg,
            static_cast<std::uint8_t>(protocol::CaptureState::idle));
  EXPECT_EQ(rig.ask({TelemetryCommand::capture_arm, 0, 1u << 8, 10, 0, 0, 0}).status,
            params::ParamStatus::unknown_id);  // w_hat_max
  EXPECT_EQ(rig.ask({TelemetryCommand::capture_arm, 0, four, 10, 9, 0, 0}).status,
            params::ParamStatus::malformed);  // trigger 9
  EXPECT_EQ(rig.ask({TelemetryCommand::capture_upload, 0, 0, 10, 0, 0, 0}).status,
            params::ParamStatus::wrong_state);  // nothing captured
  // Malformed frames: short, padding not zero, a free command of the range.
  const auto raw = [&](std::initializer_list<std::uint8_t> bytes) {
    hal::CanFrame f{};
    f.id = protocol::frame_id(protocol::kParamRequestBase, 1);
    for (auto b : bytes) f.data[f.length++] = b;
    EXPECT_EQ(rig.bus.plant.send(f), hal::CanSendStatus::ok);
    hal::CanFrame in;
    while (rig.bus.firmware.receive(in)) rig.fw->on_frame(in, 0);
    rig.responses.clear();
    rig.deliver();
    return rig.responses.size() == 1 ? rig.responses[0].status : params::ParamStatus::ok;
  };
  EXPECT_EQ(raw({0x30, 7, 2, 0}), params::ParamStatus::malformed);
  EXPECT_EQ(raw({0x31, 7, 1}), params::ParamStatus::malformed);
  EXPECT_EQ(raw({0x3F, 7}), params::ParamStatus::malformed);
  // The host refuses names before anything is sent.
  try {
    (void)hil::signal_mask("e,bogus", false);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown signal 'bogus'"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)hil::signal_mask("w_hat_max", true), std::invalid_argument);
  EXPECT_EQ(hil::signal_mask("u,e", false), (1u << 1) | (1u << 4));
}

}  // namespace

namespace {
// A STOP answer far beyond the frames seen (a drive's bug, a corrupted frame: up to 2^32) used to
// make servoctl's assembler allocate a row per claimed group, gigabytes (found by fuzz_host_decoders).
TEST(Telemetry, AnUnbelievableStopCountCostsBoundedMemory) {
  hil::StreamAssembler host(1u << 1, 20);  // e: 2 frames per group
  host.add({0, Signal::k, 0, 0});
  host.add({1, Signal::e, 0, 5});
  host.finish(0xFFFFFFFFull);
  EXPECT_EQ(host.lost(), 0xFFFFFFFFull - 2);
  EXPECT_LE(host.rows().size(), 1 + hil::StreamAssembler::kMaxRowsBeyondReceived);
  EXPECT_EQ(host.inconsistent(), 1u);
  hil::StreamAssembler normal(1u << 1, 20);
  normal.add({0, Signal::k, 0, 0});
  normal.finish(10);  // a believable count: every group gets its row
  EXPECT_EQ(normal.rows().size(), 5u);
  EXPECT_EQ(normal.inconsistent(), 0u);
}
}  // namespace

namespace {
// A drive that skips 2^15 - 1 frames with every frame it sends (hostile, or a corrupted bus)
// used to grow servoctl's rows by ~16,000 per frame received, without end: the row limit of the
// stream's duration stops it, and the frames beyond it count as inconsistent.
TEST(Telemetry, ASequenceThatRunsAheadCostsBoundedMemory) {
  hil::StreamAssembler host(1u << 1, 20);  // e: 2 frames per group
  const std::uint64_t limit = hil::stream_row_limit(1.0, 20);
  EXPECT_EQ(limit, 30001u);  // 10 x 10 kHz / 20 x (1 s + 5 s), + 1
  host.limit_rows(limit);
  std::uint16_t seq = 0;
  for (int i = 0; i < 1000; ++i, seq = static_cast<std::uint16_t>(seq + 0x7FFF))
    host.add({seq, (seq & 1) ? Signal::e : Signal::k, 0, 0});
  EXPECT_LE(host.rows().size(), limit);
  EXPECT_GT(host.inconsistent(), 900u);
  host.finish(0xFFFFFFFFull);
  EXPECT_LE(host.rows().size(), limit);
  // A believable stream under the same limit keeps every row.
  hil::StreamAssembler normal(1u << 1, 20);
  normal.limit_rows(limit);
  for (std::uint16_t k = 0; k < 200; ++k) normal.add({k, (k & 1) ? Signal::e : Signal::k, 0, 0});
  normal.finish(200);
  EXPECT_EQ(normal.rows().size(), 100u);
  EXPECT_EQ(normal.inconsistent(), 0u);
}
}  // namespace

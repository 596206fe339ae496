// ServoApp::service() over the real FDCAN driver and register fakes (FDCAN registers and message
// RAM in host memory): the MCU images' background path. A parameter request frame placed in RX
// FIFO 0 is answered in the TX buffer (the same ParamService and frame codec servo-fw uses), a
// COMMIT lands at the next sample interrupt, a full RX FIFO is counted and nothing in it is
// overwritten, a response that meets a full TX FIFO is held, never dropped; security frames are
// routed like servo-fw does (open without a lock, writes refused with one); telemetry and capture
// commands (0x30-0x3F) are answered and their TELEMETRY / CAPTURE frames go out of the TX FIFO.
#include <gtest/gtest.h>

#include <array>
#include <initializer_list>
#include <vector>
#include <cstdint>

#include "drive/servo_app.hpp"
#include "fakes/fdcan_bus.hpp"
#include "params/param_table.hpp"
#include "protocol/param_frames.hpp"
#include "protocol/telemetry_frames.hpp"
#include "security/device_key.hpp"
#include "security/unlock.hpp"
#include "security/unlock_frames.hpp"
#include "stm32_common/fdcan.hpp"
#include "stm32g4/chip.hpp"

namespace s = hddservo::stm32;
namespace f = hddservo::stm32::fdcan;
namespace protocol = hddservo::protocol;
using hddservo::hal::AdcSample;
using hddservo::hal::CanFrame;
using hddservo::params::ParamId;
using hddservo::params::ParamStatus;

namespace {

using hddservo::test::BusFdcan;
using hddservo::test::FixedAdc;
using hddservo::test::IdleTimer;
using hddservo::test::RecordingDac;

// The board of the images with the FDCAN driver over fakes, the converters and timer stubbed.
struct FdcanBoard {
  using Adc = FixedAdc;
  using Dac = RecordingDac;
  using Can = BusFdcan;
  using Timer = IdleTimer;
  static constexpr bool kWriteLockFitted = true;       // as a board with a nonce store would
  static constexpr std::uint32_t kCaptureWords = 512;  // as the images (stm32_common/board.hpp)
  FdcanBoard(s::FdcanRegs* regs, std::uint32_t* ram, s::FdcanConfigRegs* config)
      : can({regs, ram, config, hddservo::stm32g4::G474::kCanTiming, true}, regs, ram) {}
  Adc adc;
  Dac dac;
  Can can;
  Timer timer;
};
static_assert(hddservo::hal::Board<FdcanBoard>);

constexpr std::uint8_t kNode = 1;

struct ServiceFixture : ::testing::Test {
  s::FdcanRegs regs{};
  std::array<std::uint32_t, f::kRamWords> ram{};
  s::FdcanConfigRegs config{};
  FdcanBoard board{&regs, ram.data(), &config};
  hddservo::drive::ServoApp<FdcanBoard> app{board, kNode};

  void SetUp() override {
    ASSERT_TRUE(board.can.init());
    app.service();  // the first pass sends the first HEARTBEAT (TX element 0)
    ASSERT_EQ(app.service_counters().heartbeats, 1u);
    ASSERT_EQ(tx_frame(0).id, protocol::frame_id(protocol::kHeartbeatBase, kNode));
    set_tx_put(1);  // the hardware's put index after one queued frame
  }

  // The hardware side of RX FIFO 0: an element with a classic frame, and the fill level / get index.
  void put_rx(std::uint32_t element, const protocol::ParamRequest& q, std::uint32_t id = 0x601) {
    std::array<std::uint8_t, 8> data{};
    const std::uint8_t length = protocol::encode(q, data.data());
    std::uint32_t* e = &ram[f::kRxFifo0Word + element * f::kElementWords];
    e[0] = id << f::kStdIdPos;
    e[1] = static_cast<std::uint32_t>(length) << f::kDlcPos;
    for (std::uint32_t w = 0; w < 2; ++w) {
      std::uint32_t word = 0;
      for (std::uint32_t b = 0; b < 4; ++b) word |= static_cast<std::uint32_t>(data[4 * w + b]) << (8 * b);
      e[2 + w] = word;
    }
  }
  void put_rx_raw(std::uint32_t element, std::initializer_list<std::uint8_t> bytes, std::uint32_t id) {
    std::array<std::uint8_t, 8> data{};
    std::uint8_t length = 0;
    for (std::uint8_t b : bytes) data[length++] = b;
    std::uint32_t* e = &ram[f::kRxFifo0Word + element * f::kElementWords];
    e[0] = id << f::kStdIdPos;
    e[1] = static_cast<std::uint32_t>(length) << f::kDlcPos;
    for (std::uint32_t w = 0; w < 2; ++w) {
      std::uint32_t word = 0;
      for (std::uint32_t b = 0; b < 4; ++b) word |= static_cast<std::uint32_t>(data[4 * w + b]) << (8 * b);
      e[2 + w] = word;
    }
  }
  void put_rx_telemetry(std::uint32_t element, const protocol::TelemetryRequest& q) {
    std::array<std::uint8_t, 8> data{};
    const std::uint8_t length = protocol::encode(q, data.data());
    std::uint32_t* e = &ram[f::kRxFifo0Word + element * f::kElementWords];
    e[0] = 0x601u << f::kStdIdPos;
    e[1] = static_cast<std::uint32_t>(length) << f::kDlcPos;
    for (std::uint32_t w = 0; w < 2; ++w) {
      std::uint32_t word = 0;
      for (std::uint32_t b = 0; b < 4; ++b) word |= static_cast<std::uint32_t>(data[4 * w + b]) << (8 * b);
      e[2 + w] = word;
    }
  }
  // One telemetry request through RX FIFO element `element` (the FIFO otherwise empty), the pass
  // that answers it; returns the decoded answer from the bus.
  protocol::TelemetryResponse telemetry_request(std::vector<CanFrame>& bus, std::uint32_t element,
                                                const protocol::TelemetryRequest& q) {
    put_rx_telemetry(element, q);
    set_rx_fifo(1, element);
    const std::size_t before = bus.size();
    app.service();
    set_rx_fifo(0, (element + 1) % f::kRxElements);
    protocol::TelemetryResponse r;
    EXPECT_GT(bus.size(), before);
    if (bus.size() <= before) return r;
    const CanFrame& fr = bus[before];
    EXPECT_EQ(fr.id, protocol::frame_id(protocol::kParamResponseBase, kNode));
    EXPECT_EQ(protocol::decode(fr.data.data(), fr.length, r), protocol::DecodeError::none);
    EXPECT_EQ(r.command, static_cast<std::uint8_t>(q.command) | protocol::kTelemetryResponseFlag);
    EXPECT_EQ(r.seq, q.seq);
    return r;
  }
  void set_rx_fifo(std::uint32_t fill, std::uint32_t get) {
    regs.RXF0S = fill | (get << f::kRxf0sGetPos) | (fill == f::kRxElements ? f::kRxf0sFull : 0u);
  }
  void set_tx_put(std::uint32_t put, bool full = false) {
    regs.TXFQS = (put << f::kTxfqsPutPos) | (full ? f::kTxfqsFull : 0u);
  }
  CanFrame tx_frame(std::uint32_t element) const {
    const std::uint32_t* e = &ram[f::kTxBufferWord + element * f::kElementWords];
    CanFrame fr = f::rx_header(e[0], e[1]);  // T0/T1 have the R0/R1 layout for these fields
    for (std::uint8_t i = 0; i < fr.length; ++i) fr.data[i] = static_cast<std::uint8_t>(e[2 + i / 4] >> (8 * (i % 4)));
    return fr;
  }
  protocol::ParamResponse tx_response(std::uint32_t element) const {
    const CanFrame fr = tx_frame(element);
    EXPECT_EQ(fr.id, protocol::frame_id(protocol::kParamResponseBase, kNode));
    EXPECT_EQ(fr.length, protocol::kParamFrameLength);
    protocol::ParamResponse r;
    EXPECT_EQ(protocol::decode(fr.data.data(), fr.length, r), protocol::DecodeError::none);
    return r;
  }
};

protocol::ParamRequest request(protocol::ParamCommand c, std::uint8_t seq, std::uint8_t arg0 = 0,
                               std::int32_t value = 0) {
  protocol::ParamRequest q;
  q.command = c;
  q.seq = seq;
  q.arg0 = arg0;
  q.value = value;
  return q;
}

}  // namespace

TEST_F(ServiceFixture, RequestInRxFifoIsAnsweredInTheTxBuffer) {
  put_rx(0, request(protocol::ParamCommand::get_info, 0x2A));
  set_rx_fifo(1, 0);
  regs.RXF0A = 0xFFu;
  app.service();
  EXPECT_EQ(regs.RXF0A, 0u) << "element 0 acknowledged";
  EXPECT_EQ(regs.TXBAR, 1u << 1) << "the response was queued in TX element 1";
  const protocol::ParamResponse r = tx_response(1);
  EXPECT_EQ(r.command, 0x81);
  EXPECT_EQ(r.seq, 0x2A);
  EXPECT_EQ(r.status, ParamStatus::ok);
  EXPECT_EQ(r.arg, hddservo::params::kParamCount);
  EXPECT_EQ(r.data, app.loop().generation());
  EXPECT_EQ(app.service_counters().param_requests, 1u);
  EXPECT_EQ(board.can.counters().rx_frames, 1u);
  EXPECT_EQ(board.can.counters().tx_frames, 2u);  // HEARTBEAT + response
}

TEST_F(ServiceFixture, FramesForOtherIdsAreTakenAndNotAnswered) {
  put_rx(0, request(protocol::ParamCommand::get_info, 1), 0x602);  // another node's request
  set_rx_fifo(1, 0);
  regs.TXBAR = 0;
  app.service();
  EXPECT_EQ(regs.TXBAR, 0u);
  EXPECT_EQ(app.service_counters().other_frames, 1u);
  EXPECT_EQ(app.service_counters().param_requests, 0u);
}

TEST_F(ServiceFixture, WriteAndCommitOverCanLandAtTheNextSampleInterrupt) {
  const std::int32_t lambda = 600 << 16;  // 600 1/s in Q16
  ASSERT_NE(app.loop().params().get<ParamId::nn_lambda>(), lambda);
  put_rx(0, request(protocol::ParamCommand::write, 7, static_cast<std::uint8_t>(ParamId::nn_lambda), lambda));
  set_rx_fifo(1, 0);
  app.service();
  EXPECT_EQ(tx_response(1).status, ParamStatus::ok);
  EXPECT_EQ(app.loop().params().get<ParamId::nn_lambda>(), 1200 << 16) << "a write only stages";

  set_tx_put(2);
  put_rx(1, request(protocol::ParamCommand::commit, 8));
  set_rx_fifo(1, 1);
  const std::uint32_t generation = app.loop().generation();
  app.service();
  const protocol::ParamResponse c = tx_response(2);
  EXPECT_EQ(c.seq, 8);
  EXPECT_EQ(c.status, ParamStatus::ok);
  EXPECT_TRUE(app.loop().commit_pending()) << "derived by the background, not yet active";
  EXPECT_EQ(app.loop().generation(), generation);
  app.on_sample_interrupt();
  EXPECT_EQ(app.loop().generation(), generation + 1) << "swapped in at the sample boundary";
  EXPECT_EQ(app.loop().last().generation, generation + 1) << "that very sample ran with it";
  EXPECT_EQ(app.loop().params().get<ParamId::nn_lambda>(), lambda);
}

TEST_F(ServiceFixture, FullRxFifoIsCountedAndNothingInItIsOverwritten) {
  for (std::uint8_t i = 0; i < 3; ++i)
    put_rx(i, request(protocol::ParamCommand::get_info, static_cast<std::uint8_t>(10 + i)));
  set_rx_fifo(3, 0);
  const auto fifo_before = ram;
  // A fourth frame arrives: blocking mode discards it and raises RF0L; line 0 counts it.
  regs.IR = f::kIrRf0l;
  board.can.on_interrupt();
  EXPECT_EQ(board.can.counters().rx_overruns, 1u);
  EXPECT_EQ(regs.IR, f::kIrRf0l) << "write 1 to clear";
  for (std::uint32_t k = 0; k < 3; ++k) {
    set_tx_put((1 + k) % f::kTxElements);  // the put index wraps over the 3 TX buffers
    app.service();
    EXPECT_EQ(regs.RXF0A, k);
    EXPECT_EQ(tx_response((1 + k) % f::kTxElements).seq, 10 + k) << "the three frames that were in the FIFO, in order";
    set_rx_fifo(2 - k, k + 1);  // the hardware: one element fewer, get index moves on
  }
  for (std::uint32_t w = f::kRxFifo0Word; w < f::kRxFifo1Word; ++w) EXPECT_EQ(ram[w], fifo_before[w]);
  EXPECT_EQ(board.can.counters().rx_frames, 3u);
  EXPECT_EQ(board.can.counters().rx_overruns, 1u);
  EXPECT_EQ(app.service_counters().param_requests, 3u);
}

TEST_F(ServiceFixture, ResponseMeetingAFullTxFifoIsHeldNotDropped) {
  put_rx(0, request(protocol::ParamCommand::get_info, 21));
  set_rx_fifo(1, 0);
  set_tx_put(1, true);
  regs.TXBAR = 0;
  app.service();
  EXPECT_EQ(regs.RXF0A, 0u) << "taken";
  EXPECT_EQ(regs.TXBAR, 0u) << "nothing queued: the TX FIFO is full";
  EXPECT_EQ(app.service_counters().responses_held, 1u) << "the first refusal is counted";
  EXPECT_EQ(app.service_counters().response_retries, 0u);
  // The next request waits in the RX FIFO while the response is held.
  put_rx(1, request(protocol::ParamCommand::get_info, 22));
  set_rx_fifo(1, 1);
  regs.RXF0A = 0xFFu;
  app.service();
  EXPECT_EQ(regs.RXF0A, 0xFFu) << "no new request taken while a response is held";
  EXPECT_EQ(app.service_counters().response_retries, 1u);
  EXPECT_EQ(app.service_counters().responses_held, 1u) << "one response held, retried once";
  set_tx_put(2);  // room again
  app.service();
  EXPECT_EQ(regs.TXBAR, 1u << 2);
  EXPECT_EQ(tx_response(2).seq, 21);
  EXPECT_EQ(regs.RXF0A, 0xFFu) << "one response per pass";
  set_tx_put(0);
  app.service();
  EXPECT_EQ(regs.RXF0A, 1u);
  EXPECT_EQ(tx_response(0).seq, 22);
  EXPECT_EQ(app.service_counters().param_requests, 2u);
}

TEST_F(ServiceFixture, HeartbeatEveryThousandSamplesAndFaultOnChange) {
  set_tx_put(1);
  for (int i = 0; i < 999; ++i) app.on_sample_interrupt();
  regs.TXBAR = 0;
  app.service();
  EXPECT_EQ(regs.TXBAR, 0u) << "999 samples: not due yet";
  app.on_sample_interrupt();
  app.service();
  EXPECT_EQ(regs.TXBAR, 1u << 1);
  EXPECT_EQ(tx_frame(1).id, protocol::frame_id(protocol::kHeartbeatBase, kNode));
  EXPECT_EQ(app.service_counters().heartbeats, 2u);
  EXPECT_EQ(app.now_ms(), 100u) << "the background clock: 10 samples per ms";
  set_tx_put(2);
  board.adc.next = {32767, true};
  app.on_sample_interrupt();
  app.service();
  EXPECT_EQ(tx_frame(2).id, protocol::frame_id(protocol::kFaultBase, kNode));
  EXPECT_EQ(app.service_counters().faults_reported, 1u);
}

TEST_F(ServiceFixture, SecurityRequestWithoutALockIsAnsweredOpenLikeServoFw) {
  put_rx_raw(0, {static_cast<std::uint8_t>(hddservo::security::SecurityCommand::status)}, 0x601);
  set_rx_fifo(1, 0);
  app.service();
  const CanFrame fr = tx_frame(1);
  EXPECT_EQ(fr.id, protocol::frame_id(hddservo::security::kSecurityAckBase, kNode));
  hddservo::security::SecurityAck ack;
  ASSERT_EQ(hddservo::security::decode(fr.data.data(), fr.length, ack), protocol::DecodeError::none);
  EXPECT_EQ(ack.command, hddservo::security::SecurityCommand::status);
  EXPECT_EQ(ack.status, ParamStatus::ok);
  EXPECT_EQ(ack.unlock_left_100ms, hddservo::security::kNoWriteLock) << "no write lock fitted";
}

TEST_F(ServiceFixture, WithAWriteLockAttachedWritesAreRefusedUntilUnlocked) {
  hddservo::security::UnlockSession session{hddservo::security::build_time_key(), 7};
  app.set_write_lock(&session);
  put_rx(0, request(protocol::ParamCommand::write, 9, static_cast<std::uint8_t>(ParamId::nn_lambda), 600 << 16));
  set_rx_fifo(1, 0);
  app.service();
  const protocol::ParamResponse r = tx_response(1);
  EXPECT_EQ(r.seq, 9);
  EXPECT_EQ(r.status, ParamStatus::locked);
  EXPECT_EQ(app.params().staged().get<ParamId::nn_lambda>(), 1200 << 16) << "nothing staged";
  // An unlock response without a challenge: refused, answered on the ACK id.
  set_tx_put(2);
  put_rx_raw(1, {1, 2, 3, 4, 5, 6, 7, 8}, protocol::frame_id(hddservo::security::kUnlockResponseBase, kNode));
  set_rx_fifo(1, 1);
  app.service();
  hddservo::security::SecurityAck ack;
  const CanFrame fr = tx_frame(2);
  EXPECT_EQ(fr.id, protocol::frame_id(hddservo::security::kSecurityAckBase, kNode));
  ASSERT_EQ(hddservo::security::decode(fr.data.data(), fr.length, ack), protocol::DecodeError::none);
  EXPECT_EQ(ack.command, hddservo::security::SecurityCommand::unlock_result);
  EXPECT_NE(ack.detail, hddservo::security::UnlockResult::ok);
}

namespace {
protocol::TelemetryRequest telemetry(protocol::TelemetryCommand c, std::uint8_t seq, std::uint16_t a = 0,
                                     std::uint16_t b = 0, protocol::Trigger trigger = protocol::Trigger::now) {
  protocol::TelemetryRequest q;
  q.command = c;
  q.seq = seq;
  q.a = a;
  q.b = b;
  q.trigger = static_cast<std::uint8_t>(trigger);
  return q;
}
constexpr std::uint16_t bit(protocol::Signal sig) {
  return static_cast<std::uint16_t>(1u << static_cast<std::uint8_t>(sig));
}
}  // namespace

TEST_F(ServiceFixture, StreamStartGivesTelemetryFramesWithConsecutiveSequenceAfterSampleInterrupts) {
  std::vector<CanFrame> bus;
  board.can.bus = &bus;
  board.can.tx_room = 3;
  board.can.set_room();
  using protocol::Signal;
  // Every sample (30000 frames/s) is over the bus budget of 1 Mbit/s: lifted here, where each
  // sample's frames are checked.
  app.telemetry().set_stream_budget_frames_per_s(30000);
  const protocol::TelemetryResponse r = telemetry_request(
      bus, 0, telemetry(protocol::TelemetryCommand::stream_start, 5, bit(Signal::e) | bit(Signal::x), 1));
  EXPECT_EQ(r.status, ParamStatus::ok);
  EXPECT_EQ(r.arg, 3) << "k + two signals per group";
  EXPECT_EQ(app.service_counters().telemetry_requests, 1u);
  bus.clear();
  app.service();
  EXPECT_TRUE(bus.empty()) << "no sample yet, no frame";

  std::vector<std::int32_t> x;
  for (int i = 0; i < 4; ++i) {
    board.adc.next = {static_cast<std::int16_t>(1000 * (i + 1)), false};
    app.on_sample_interrupt();
    x.push_back(app.loop().last().x.raw);
  }
  app.service();
  EXPECT_EQ(bus.size(), 3u) << "at most kTelemetryFramesPerPass per pass";
  // A full TX FIFO: nothing sent, the frame is kept for the next pass (no gap in the sequence).
  board.can.tx_room = 0;
  board.can.set_room();
  app.service();
  EXPECT_EQ(bus.size(), 3u);
  EXPECT_EQ(app.service_counters().telemetry_send_retries, 1u);
  board.can.tx_room = 3;
  board.can.set_room();
  for (int pass = 0; pass < 4; ++pass) app.service();
  ASSERT_EQ(bus.size(), 12u) << "4 samples x 3 frames";
  EXPECT_EQ(app.service_counters().telemetry_frames, 12u);
  for (std::size_t n = 0; n < bus.size(); ++n) {
    EXPECT_EQ(bus[n].id, protocol::frame_id(protocol::kTelemetryBase, kNode));
    protocol::ValueFrame v;
    ASSERT_EQ(protocol::decode(bus[n].data.data(), bus[n].length, v), protocol::DecodeError::none);
    EXPECT_EQ(v.seq, n) << "consecutive sequence numbers";
    const std::size_t sample = n / 3;
    const Signal expected[] = {Signal::k, Signal::e, Signal::x};
    EXPECT_EQ(v.signal, expected[n % 3]);
    if (n % 3 == 0) {
      EXPECT_EQ(v.value, static_cast<std::int32_t>(sample)) << "sample index";
    }
    if (n % 3 == 2) {
      EXPECT_EQ(v.value, x[sample]) << "x of that sample";
    }
  }
  EXPECT_EQ(x[0] == x[3], false) << "the samples differ (the check above could fail)";
}

TEST_F(ServiceFixture, CaptureArmedWithTriggerNowUploadsTheSamples) {
  std::vector<CanFrame> bus;
  board.can.bus = &bus;
  board.can.tx_room = 3;
  board.can.set_room();
  using protocol::Signal;
  using protocol::TelemetryCommand;
  protocol::TelemetryResponse r =
      telemetry_request(bus, 0, telemetry(TelemetryCommand::capture_arm, 1, bit(Signal::x), 513));
  EXPECT_EQ(r.status, ParamStatus::out_of_range) << "the board's 512-word buffer, not servo-fw's 64 KiB";
  r = telemetry_request(bus, 1, telemetry(TelemetryCommand::capture_arm, 2, bit(Signal::x), 6));
  EXPECT_EQ(r.status, ParamStatus::ok);
  EXPECT_EQ(r.data, 512u) << "capacity for one signal";
  std::vector<std::int32_t> x;
  for (int i = 0; i < 8; ++i) {
    board.adc.next = {static_cast<std::int16_t>(-3000 + 700 * i), false};
    app.on_sample_interrupt();
    x.push_back(app.loop().last().x.raw);
  }
  r = telemetry_request(bus, 2, telemetry(TelemetryCommand::capture_status, 3));
  EXPECT_EQ(r.arg, static_cast<std::uint8_t>(protocol::CaptureState::done));
  EXPECT_EQ(r.data, 6u);
  r = telemetry_request(bus, 0, telemetry(TelemetryCommand::capture_index, 4));
  const std::uint32_t first = r.data;
  EXPECT_EQ(first, 0u) << "trigger now: the first sample after the arm";
  bus.clear();
  r = telemetry_request(bus, 1, telemetry(TelemetryCommand::capture_upload, 5, 0, 6));
  EXPECT_EQ(r.status, ParamStatus::ok);
  EXPECT_EQ(r.data, 6u) << "frames that follow";
  for (int pass = 0; pass < 4; ++pass) app.service();
  ASSERT_EQ(bus.size(), 7u) << "the answer + 6 CAPTURE frames";
  for (std::size_t n = 1; n < bus.size(); ++n) {
    EXPECT_EQ(bus[n].id, protocol::frame_id(protocol::kCaptureDataBase, kNode));
    protocol::ValueFrame v;
    ASSERT_EQ(protocol::decode(bus[n].data.data(), bus[n].length, v), protocol::DecodeError::none);
    EXPECT_EQ(v.seq, n - 1);
    EXPECT_EQ(v.signal, Signal::x);
    EXPECT_EQ(v.value, x[first + n - 1]);
  }
}

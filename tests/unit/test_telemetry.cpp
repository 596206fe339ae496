// Telemetry and capture in the firmware core: command codecs, the ring between the sample
// interrupt and the background (overruns show as sequence gaps), capture triggers and limits.
#include <gtest/gtest.h>

#include <vector>

#include "app/capture.hpp"
#include "app/telemetry.hpp"
#include "protocol/telemetry_frames.hpp"

namespace {
using namespace hddservo;
using protocol::Signal;
using protocol::TelemetryCommand;
using protocol::TelemetryRequest;

app::TelemetrySample sample(std::uint32_t k, std::int32_t e = 0, std::int32_t x_d = 0) {
  app::TelemetrySample s;
  for (std::uint8_t i = 0; i < protocol::kSignalCount; ++i) s.v[i] = static_cast<std::int32_t>(k * 16 + i);
  s.v[0] = static_cast<std::int32_t>(k);
  s.v[static_cast<std::uint8_t>(Signal::e)] = e;
  s.v[static_cast<std::uint8_t>(Signal::x_d)] = x_d;
  return s;
}

TEST(TelemetryCodec, RequestsRoundTripAndOddFramesAreRefused) {
  const TelemetryRequest qs[] = {
      {TelemetryCommand::stream_start, 3, 0x0412, 20, 0, 0, 0},
      {TelemetryCommand::stream_stop, 4, 0, 0, 0, 0, 0},
      {TelemetryCommand::capture_arm, 5, 0x0012, 4096, 3, 1, 0},
      {TelemetryCommand::capture_level, 6, 0, 0, 0, 0, -123456789},
      {TelemetryCommand::capture_upload, 7, 100, 14, 0, 0, 0},
      {TelemetryCommand::capture_abort, 8, 0, 0, 0, 0, 0},
  };
  for (const auto& q : qs) {
    std::uint8_t b[8];
    EXPECT_EQ(protocol::encode(q, b), 8) << "the DBC's length, zero padded";
    TelemetryRequest back;
    ASSERT_EQ(protocol::decode(b, 8, back), protocol::DecodeError::none) << int(q.command);
    EXPECT_EQ(back, q);
    // The drive also takes the frame cut after the command's fields (cansend), not shorter.
    const std::uint8_t n = protocol::request_length(q.command);
    ASSERT_EQ(protocol::decode(b, n, back), protocol::DecodeError::none) << int(q.command);
    EXPECT_EQ(back, q);
    if (n > 2) {
      EXPECT_EQ(protocol::decode(b, static_cast<std::uint8_t>(n - 1), back), protocol::DecodeError::wrong_length);
    }
    if (n < 8) {
      b[n] = 1;
      EXPECT_EQ(protocol::decode(b, 8, back), protocol::DecodeError::bad_value);  // padding not zero
    }
  }
  std::uint8_t b[8] = {0x3E, 1};
  TelemetryRequest r;
  EXPECT_EQ(protocol::decode(b, 2, r), protocol::DecodeError::bad_value);
  EXPECT_EQ(r.seq, 1u);  // recovered, so the refusal can be answered
  std::uint8_t v[8] = {1, 0, protocol::kSignalCount, 0, 0, 0, 0, 0};
  protocol::ValueFrame f;
  EXPECT_EQ(protocol::decode(v, 8, f), protocol::DecodeError::bad_value);  // no such signal
  EXPECT_EQ(protocol::decode(v, 7, f), protocol::DecodeError::wrong_length);
}

TEST(TelemetryCodec, TheDocumentedCansendStartDecodesAsDocumented) {
  // docs/telemetry.md: cansend vcan0 601#3001120014000000 = stream e and u every 20th sample.
  const std::uint8_t b[8] = {0x30, 0x01, 0x12, 0x00, 0x14, 0x00, 0x00, 0x00};
  TelemetryRequest q;
  ASSERT_EQ(protocol::decode(b, 8, q), protocol::DecodeError::none);
  EXPECT_EQ(q.command, TelemetryCommand::stream_start);
  EXPECT_EQ(q.a, (1u << static_cast<int>(Signal::e)) | (1u << static_cast<int>(Signal::u)));
  EXPECT_EQ(q.b, 20u);
}

TEST(TelemetryRing, DecimationPicksEveryNthSampleFromTheFirst) {
  app::Telemetry t;
  app::ServoLoop loop;
  ASSERT_EQ(t.start(1u << 1, 5), params::ParamStatus::ok);
  std::vector<protocol::ValueFrame> out;
  for (std::uint32_t k = 100; k < 120; ++k) {
    t.on_sample(sample(k, static_cast<std::int32_t>(k) * 3));
    protocol::ValueFrame f;
    while (t.next_frame(f, loop)) {
      out.push_back(f);
      t.frame_sent();
    }
  }
  ASSERT_EQ(out.size(), 8u);  // samples 100, 105, 110, 115: k then e
  for (std::size_t g = 0; g < 4; ++g) {
    EXPECT_EQ(out[2 * g].signal, Signal::k);
    EXPECT_EQ(out[2 * g].value, 100 + 5 * static_cast<std::int32_t>(g));
    EXPECT_EQ(out[2 * g + 1].signal, Signal::e);
    EXPECT_EQ(out[2 * g + 1].value, 3 * (100 + 5 * static_cast<std::int32_t>(g)));
    EXPECT_EQ(out[2 * g + 1].tag, static_cast<std::uint8_t>(100 + 5 * g));
    EXPECT_EQ(out[2 * g].seq, 2 * g);
  }
  EXPECT_EQ(t.stop(), 8u);
}

TEST(TelemetryRing, AnOverrunOfTheRingShowsAsASequenceGapOfWholeGroups) {
  app::Telemetry t;
  app::ServoLoop loop;
  const std::uint16_t mask = (1u << 1) | (1u << 4);  // 3 frames per group
  ASSERT_EQ(t.start(mask, 1), params::ParamStatus::ok);
  // The background stalls for 20 samples: the ring keeps 8, 12 are lost.
  for (std::uint32_t k = 0; k < 20; ++k) t.on_sample(sample(k));
  EXPECT_EQ(t.overruns(), 12u);
  std::vector<protocol::ValueFrame> out;
  const auto drain = [&] {
    protocol::ValueFrame f;
    while (t.next_frame(f, loop)) {
      out.push_back(f);
      t.frame_sent();
    }
  };
  drain();
  ASSERT_EQ(out.size(), 24u);
  EXPECT_EQ(out.back().seq, 23u);
  t.on_sample(sample(20));
  drain();
  ASSERT_EQ(out.size(), 27u);
  EXPECT_EQ(out[24].seq, 24u + 12u * 3u);  // the 12 lost groups are a gap of 36 frames
  EXPECT_EQ(out[24].value, 20);
  // Lost at the very end: counted in what STOP reports.
  for (std::uint32_t k = 21; k < 30; ++k) t.on_sample(sample(k));  // 8 stored, 1 lost
  EXPECT_EQ(t.stop(), 24u + 36u + 3u + 3u);  // sent, gap, sample 20, the last lost group; the 8 unsent are dropped
  protocol::ValueFrame f;
  EXPECT_FALSE(t.next_frame(f, loop));
}

TEST(TelemetryRing, RefusedStartsChangeNothing) {
  app::Telemetry t;
  EXPECT_EQ(t.start(1u << 1, 0), params::ParamStatus::out_of_range);
  EXPECT_EQ(t.start(1u << 0, 1), params::ParamStatus::unknown_id);  // k is implicit
  EXPECT_EQ(t.start(1u << protocol::kSignalCount, 1), params::ParamStatus::unknown_id);
  EXPECT_EQ(t.start(0, 1), params::ParamStatus::malformed);
  EXPECT_FALSE(t.running());
}

TEST(CaptureBuffer, TriggersFireOnTheCrossingSample) {
  struct Case {
    protocol::Trigger trigger;
    Signal signal;
    std::int32_t level;
    std::uint32_t expected_first;
  };
  // e ramps 0, 10, 20, ... from k = 0, falls back 1000 - 10 (k - 100) after k = 100; x_d steps by 50 at k = 30.
  const auto make = [](std::uint32_t k) {
    const std::int32_t e =
        k <= 100 ? static_cast<std::int32_t>(10 * k) : 1000 - 10 * static_cast<std::int32_t>(k - 100);
    return sample(k, e, k >= 30 ? 50 : 0);
  };
  const Case cases[] = {
      {protocol::Trigger::now, Signal::k, 0, 0},
      {protocol::Trigger::rising, Signal::e, 255, 26},    // 250 < 255 <= 260
      {protocol::Trigger::falling, Signal::e, 905, 110},  // 910 > 905 >= 900
      {protocol::Trigger::step, Signal::k, 40, 30},
  };
  for (const auto& c : cases) {
    auto cap = std::make_unique<app::Capture>();
    cap->set_level(c.level);
    ASSERT_EQ(cap->arm((1u << 1) | (1u << 3), 10, c.trigger, c.signal), params::ParamStatus::ok);
    EXPECT_EQ(cap->state(), protocol::CaptureState::armed);
    for (std::uint32_t k = 0; k < 200; ++k) cap->on_sample(make(k));
    ASSERT_EQ(cap->state(), protocol::CaptureState::done) << int(c.trigger);
    EXPECT_EQ(cap->first_index(), c.expected_first) << int(c.trigger);
    EXPECT_EQ(cap->recorded(), 10u);
    for (std::uint32_t i = 0; i < 10; ++i) {
      EXPECT_EQ(cap->word(i, 0), make(c.expected_first + i)[Signal::e]);
      EXPECT_EQ(cap->word(i, 1), make(c.expected_first + i)[Signal::x_d]);
    }
  }
}

TEST(CaptureBuffer, LimitsAndStates) {
  auto cap = std::make_unique<app::Capture>();
  EXPECT_EQ(cap->capacity(1u << 1), app::kCaptureWords);
  EXPECT_EQ(app::BasicCapture<512>{}.capacity((1u << 1) | (1u << 2)), 256u) << "follows the buffer size";
  EXPECT_EQ(cap->arm(1u << 1, 16384, protocol::Trigger::now, Signal::k), params::ParamStatus::ok);
  cap->abort();
  cap->on_sample(sample(0));
  EXPECT_EQ(cap->state(), protocol::CaptureState::idle);
  const std::uint16_t three = (1u << 1) | (1u << 2) | (1u << 4);
  EXPECT_EQ(cap->arm(three, 5462, protocol::Trigger::now, Signal::k),
            params::ParamStatus::out_of_range);  // 3 x 5462 > 16384
  EXPECT_EQ(cap->arm(three, 0, protocol::Trigger::now, Signal::k), params::ParamStatus::out_of_range);
  cap->set_level(0);
  EXPECT_EQ(cap->arm(three, 10, protocol::Trigger::step, Signal::k),
            params::ParamStatus::out_of_range);  // would fire at once
  EXPECT_EQ(cap->arm(three, 10, protocol::Trigger::rising, Signal::w_hat_max), params::ParamStatus::unknown_id);
  // A trigger signal id beyond the table (found by the fuzzer: the bit test shifted by 56).
  EXPECT_EQ(cap->arm(three, 10, protocol::Trigger::rising, static_cast<Signal>(56)), params::ParamStatus::unknown_id);
  EXPECT_EQ(cap->begin_upload(0, 1), params::ParamStatus::wrong_state);
  {
    // `now` ignores the trigger signal: any byte is accepted and never used as an index.
    auto any = std::make_unique<app::Capture>();
    ASSERT_EQ(any->arm(three, 2, protocol::Trigger::now, static_cast<Signal>(200)), params::ParamStatus::ok);
    any->on_sample(sample(0));
    any->on_sample(sample(1));
    EXPECT_EQ(any->state(), protocol::CaptureState::done);
  }
  ASSERT_EQ(cap->arm(three, 5461, protocol::Trigger::now, Signal::k), params::ParamStatus::ok);
  EXPECT_EQ(cap->arm(three, 10, protocol::Trigger::now, Signal::k), params::ParamStatus::wrong_state);  // still armed
  for (std::uint32_t k = 0; k < 6000; ++k) cap->on_sample(sample(k));
  ASSERT_EQ(cap->state(), protocol::CaptureState::done);
  EXPECT_EQ(cap->begin_upload(5460, 2), params::ParamStatus::out_of_range);
  ASSERT_EQ(cap->begin_upload(5460, 1), params::ParamStatus::ok);
  std::vector<protocol::ValueFrame> out;
  protocol::ValueFrame f;
  while (cap->next_frame(f)) {
    out.push_back(f);
    cap->frame_sent();
  }
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].seq, 5460u);
  EXPECT_EQ(out[2].signal, Signal::u);
  EXPECT_EQ(out[2].value, sample(5460)[Signal::u]);
}

}  // namespace

// Every frame on the bus decodes strictly against firmware/protocol/hddservo.dbc (issue 15): a
// session like the demo's and the VM tests' (samples and COMMANDs, heartbeats, missed samples and
// their FAULT, the unlock, every parameter command, SAVE / LOAD / DEFAULTS, a stream and a
// capture upload, the lock) over the in-memory bus, every frame both sides sent written as a
// candump log, read back and decoded with the strict decoder of tests/support/dbc. The host
// side builds its frames with the codecs servoctl uses (protocol::encode, security::encode).
// Before the fix, PARAM_REQUEST frames went out with DLC 2..7 and the security requests with 1
// or 2: refused here. The VM gain-change test runs the same check on the demo's real log.
#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "app/store_adapter.hpp"
#include "dbc/strict_dbc.hpp"
#include "drive_rig.hpp"
#include "file_flash/emulated_flash.hpp"
#include "hal/socketcan/candump_log.hpp"
#include "protocol/telemetry_frames.hpp"
#include "security/unlock_frames.hpp"

namespace {
using namespace hddservo;
using namespace testing_support;
using protocol::TelemetryCommand;
using protocol::TelemetryRequest;

struct Session {
  std::vector<hal::CanFrame> log;
  hal::EmulatedFlash flash{2048, 2};
  app::StoreAdapter<hal::EmulatedFlash> storage{flash};
  LockRig rig;

  Session() {
    rig.bus.firmware.tap(&log);
    rig.bus.plant.tap(&log);
    rig.fw->set_storage(&storage);
  }
  std::vector<hal::CanFrame> host_send(std::uint32_t base, const std::uint8_t* data, std::uint8_t length) {
    hal::CanFrame f{};
    f.id = protocol::frame_id(base, kNode);
    f.length = length;
    for (std::uint8_t i = 0; i < length; ++i) f.data[i] = data[i];
    return rig.deliver(f);
  }
  void security(security::SecurityRequest q) {
    std::uint8_t b[8]{};
    const std::uint8_t n = security::encode(q, b);
    host_send(security::kSecurityRequestBase, b, n);
  }
  void telemetry(TelemetryRequest q) {
    std::uint8_t b[8]{};
    q.seq = ++rig.seq;
    const std::uint8_t n = protocol::encode(q, b);
    host_send(protocol::kParamRequestBase, b, n);
  }
  // The unlock the way servoctl does it: an encoded challenge request, the response frame.
  void unlock() {
    std::uint8_t b[8]{};
    const std::uint8_t n = security::encode(security::SecurityRequest{SecurityCommand::challenge_request, 1}, b);
    const auto answer = rig.collect(host_send(security::kSecurityRequestBase, b, n));
    ASSERT_TRUE(answer.challenge.has_value());
    EXPECT_EQ(rig.respond(LockRig::answer(*answer.challenge)).status, ParamStatus::ok);
  }
};

std::string candump_text(const std::vector<hal::CanFrame>& frames) {
  std::string text;
  std::int64_t t_ns = 1'700'000'000'000'000'000;
  for (const auto& f : frames) {
    hal::socketcan::LogRecord r;
    r.timestamp_ns = t_ns += 100'000;
    r.interface = "vcan0";
    r.frame = f;
    text += hal::socketcan::format_candump_line(r);
  }
  return text;
}

TEST(DbcStrict, EveryFrameOfADemoSessionDecodesStrictly) {
  Session s;
  auto& r = s.rig;
  r.run_samples(50);
  s.unlock();
  s.security({SecurityCommand::status, 0});
  for (const ParamRequest q :
       {ParamRequest{ParamCommand::get_info, 0, 0, 0, 0}, ParamRequest{ParamCommand::describe, 0, 3, 0, 0},
        ParamRequest{ParamCommand::describe, 0, 3, protocol::kDescribeNameChunk, 0},
        ParamRequest{ParamCommand::state, 0, protocol::kStateGeneral, 0, 0},
        ParamRequest{ParamCommand::state, 0, protocol::kStateBoot, 0, 0},
        ParamRequest{ParamCommand::state, 0, protocol::kStateTable, 0, 0},
        ParamRequest{ParamCommand::read, 0, static_cast<std::uint8_t>(ParamId::pid_kp), 0, 0},
        ParamRequest{ParamCommand::read, 0, static_cast<std::uint8_t>(ParamId::pid_kp), 1, 0}})
    r.param(q);
  EXPECT_EQ(r.param(write_kp(0.05)).status, ParamStatus::ok);
  EXPECT_EQ(r.param(simple(ParamCommand::commit)).status, ParamStatus::ok);
  r.run_samples(20);
  EXPECT_EQ(r.param(simple(ParamCommand::save)).status, ParamStatus::ok);
  EXPECT_EQ(r.param(simple(ParamCommand::rollback)).status, ParamStatus::ok);
  r.run_samples(5);
  EXPECT_EQ(r.param(simple(ParamCommand::load)).status, ParamStatus::ok);
  EXPECT_EQ(r.param(simple(ParamCommand::discard)).status, ParamStatus::ok);
  EXPECT_EQ(r.param(simple(ParamCommand::defaults)).status, ParamStatus::ok);
  EXPECT_EQ(r.param(simple(ParamCommand::discard)).status, ParamStatus::ok);
  EXPECT_EQ(r.param({ParamCommand::mode, 0, protocol::kModeAdaptation, protocol::kAdaptationFreeze, 0}).status,
            ParamStatus::ok);
  EXPECT_EQ(r.param(write_kp(7.95)).status, ParamStatus::out_of_range);  // a refusal answer too
  // A stream (servoctl's default e,u every 20th sample) and a capture upload.
  s.telemetry({TelemetryCommand::stream_start, 0, (1u << 1) | (1u << 4), 20, 0, 0, 0});
  r.run_samples(200);
  s.telemetry({TelemetryCommand::stream_stop, 0, 0, 0, 0, 0, 0});
  s.telemetry({TelemetryCommand::capture_level, 0, 0, 0, 0, 0, 1000});
  s.telemetry({TelemetryCommand::capture_arm, 0, (1u << 1) | (1u << 3), 16,
               static_cast<std::uint8_t>(protocol::Trigger::now), 1, 0});
  r.run_samples(40);
  s.telemetry({TelemetryCommand::capture_status, 0, 0, 0, 0, 0, 0});
  s.telemetry({TelemetryCommand::capture_index, 0, 0, 0, 0, 0, 0});
  s.telemetry({TelemetryCommand::capture_upload, 0, 0, 16, 0, 0, 0});
  r.run_samples(40);
  s.telemetry({TelemetryCommand::capture_abort, 0, 0, 0, 0, 0, 0});
  // Samples lost on the way (the COMMAND's flag), the lock, a heartbeat.
  r.next_index += 5;
  r.run_samples(10);
  s.security({SecurityCommand::lock, 0});
  EXPECT_EQ(r.param(write_kp(0.04)).status, ParamStatus::locked);
  r.advance_ms(200);
  r.run_samples(5);
  // The samples stop: safe zero and its FAULT frame, then the plant comes back.
  r.advance_ms(600);
  EXPECT_EQ(r.fw->on_idle(r.now_ns), hil::NodeEvent::safe_zero);
  r.run_samples(5);

  // The log as candump writes it, read back as a tool reads it.
  std::istringstream text(candump_text(s.log));
  const auto records = hal::socketcan::read_candump_log(text, "session.log");
  ASSERT_EQ(records.size(), s.log.size());
  const auto db = dbc::Database::load(HDDSERVO_DBC_PATH);
  std::map<std::string, int> kinds;  // message name -> frames seen
  int refused = 0;
  for (const auto& rec : records) {
    const auto& f = rec.frame;
    const std::string why = db.check(f.id, f.extended, f.fd, false, f.data.data(), f.length);
    if (!why.empty() && ++refused <= 10) ADD_FAILURE() << why << ": " << hal::socketcan::format_candump_line(rec);
    if (const auto* m = db.find(f.id)) ++kinds[m->name];
  }
  EXPECT_EQ(refused, 0) << "of " << records.size() << " frames";
  // The session covered every message of the DBC.
  for (const auto& [id, m] : db.messages()) EXPECT_GT(kinds[m.name], 0) << m.name << " never on the bus";
}

// The decoder is strict: what it must refuse.
TEST(DbcStrict, TheDecoderRefusesWhatAStrictToolRefuses) {
  const auto db = dbc::Database::load(HDDSERVO_DBC_PATH);
  const std::uint8_t get_info[8] = {0x01, 0x07};
  EXPECT_EQ(db.check(0x601, false, false, false, get_info, 8), "");
  EXPECT_EQ(db.check(0x60F, false, false, false, get_info, 8), "") << "node 15: node 1's layout";
  EXPECT_NE(db.check(0x601, false, false, false, get_info, 2).find("DLC 2, the DBC declares 8"), std::string::npos);
  const std::uint8_t unknown[8] = {0x7F};
  EXPECT_NE(db.check(0x601, false, false, false, unknown, 8).find("multiplexor command = 127 is not declared"),
            std::string::npos);
  std::uint8_t read_which_2[8] = {0x10, 1, 60, 2};
  EXPECT_NE(db.check(0x601, false, false, false, read_which_2, 8).find("read_which = 2 outside"), std::string::npos);
  EXPECT_NE(db.check(0x123, false, false, false, get_info, 8).find("not a message"), std::string::npos);
  EXPECT_NE(db.check(0x601, true, false, false, get_info, 8).find("not a message"), std::string::npos);
  EXPECT_NE(db.check(0x601, false, true, false, get_info, 8).find("CAN FD"), std::string::npos);
  const std::uint8_t lock_junk[8] = {0x51, 1};
  EXPECT_NE(db.check(0x601, false, false, false, lock_junk, 8).find("lock_reserved = 1 outside"), std::string::npos);
}

}  // namespace

// The CAN codecs against the DBC file: every frame id the protocol headers define has a DBC
// message, and every frame layout (each command of a multiplexed frame) encoded by the codecs
// decodes through firmware/protocol/hddservo.dbc to the same field values, field by field, for
// random contents; and the decoders refuse wrong lengths and undefined bits.
//
// Adding a frame: define its k...Base in a header under firmware/protocol/ or firmware/security/,
// add its BO_ to the DBC, and a row to layouts() below (id, multiplexor value, a generator that
// encodes a random frame with the codec and names the value of every signal).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "protocol/frames.hpp"
#include "protocol/param_frames.hpp"
#include "protocol/telemetry_frames.hpp"
#include "security/unlock_frames.hpp"

#ifndef HDDSERVO_DBC_PATH
#error "HDDSERVO_DBC_PATH must name firmware/protocol/hddservo.dbc"
#endif
#ifndef HDDSERVO_FIRMWARE_DIR
#error "HDDSERVO_FIRMWARE_DIR must name firmware/"
#endif

namespace {
using namespace hddservo::protocol;
namespace sec = hddservo::security;
using hddservo::params::ParamStatus;

struct DbcSignal {
  int start = 0, length = 0;
  bool is_signed = false;
  std::int64_t extract(const std::uint8_t* data) const {  // Intel (little-endian) byte order
    std::uint64_t raw = 0;
    for (int b = 0; b < length; ++b) {
      const int bit = start + b;
      raw |= static_cast<std::uint64_t>((data[bit / 8] >> (bit % 8)) & 1u) << b;
    }
    if (is_signed && length < 64 && (raw >> (length - 1)) & 1u)
      return static_cast<std::int64_t>(raw) - (std::int64_t{1} << length);
    return static_cast<std::int64_t>(raw);
  }
};
constexpr int kNotMultiplexed = -1;
struct DbcMessage {
  std::string name;
  int length = 0;
  std::string multiplexor;                                  // empty: not multiplexed
  std::map<int, std::map<std::string, DbcSignal>> signals;  // by multiplexor value; kNotMultiplexed: always present
};

std::map<std::uint32_t, DbcMessage> load_dbc() {
  std::ifstream in(HDDSERVO_DBC_PATH);
  EXPECT_TRUE(in.good()) << HDDSERVO_DBC_PATH;
  std::map<std::uint32_t, DbcMessage> messages;
  const std::regex bo(R"(^BO_ (\d+) (\w+): (\d+) \w+)");
  const std::regex sg(
      R"(^ SG_ (\w+)(?: (M|m\d+))? : (\d+)\|(\d+)@1([+-]) \([0-9.E+-]+,0\))");  // factor: telemetry_frames.hpp
  std::string line;
  DbcMessage* current = nullptr;
  std::smatch m;
  while (std::getline(in, line)) {
    if (std::regex_search(line, m, bo)) {
      current = &messages[static_cast<std::uint32_t>(std::stoul(m[1]))];
      current->name = m[2];
      current->length = std::stoi(m[3]);
    } else if (current && std::regex_search(line, m, sg)) {
      const DbcSignal signal{std::stoi(m[3]), std::stoi(m[4]), m[5] == "-"};
      const std::string mux = m[2];
      if (mux == "M") {
        current->multiplexor = m[1];
        current->signals[kNotMultiplexed][m[1]] = signal;
      } else {
        current->signals[mux.empty() ? kNotMultiplexed : std::stoi(mux.substr(1))][m[1]] = signal;
      }
    }
  }
  return messages;
}

// The frame ids the protocol headers define: every `inline constexpr std::uint32_t k<Name>Base = 0x...;`
// in firmware/protocol/ and firmware/security/ (names may share an id: the security request and
// ACK ride on the parameter ids).
std::map<std::uint32_t, std::string> header_frame_bases() {
  std::map<std::uint32_t, std::string> bases;
  const std::regex def(R"(inline constexpr std::uint32_t k(\w+)Base = 0x([0-9A-Fa-f]+);)");
  for (const char* dir : {"protocol", "security"}) {
    for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(HDDSERVO_FIRMWARE_DIR) / dir)) {
      if (e.path().extension() != ".hpp") continue;
      std::ifstream in(e.path());
      std::stringstream text;
      text << in.rdbuf();
      const std::string s = text.str();
      for (std::sregex_iterator it(s.begin(), s.end(), def), end; it != end; ++it)
        bases[static_cast<std::uint32_t>(std::stoul((*it)[2], nullptr, 16))] += (*it)[1].str() + " ";
    }
  }
  return bases;
}

using Values = std::map<std::string, std::int64_t>;
// One frame layout: the id base, the multiplexor value (kNotMultiplexed when the frame is not),
// and a generator that encodes a random frame with the codec into 8 zeroed bytes and returns the
// value of every signal the DBC must have for it (the multiplexor included).
struct Layout {
  std::string what;
  std::uint32_t base;
  int mux;
  std::function<Values(std::mt19937&, std::uint8_t*)> generate;
};

std::uint8_t u8(std::mt19937& rng) { return static_cast<std::uint8_t>(rng()); }

std::vector<Layout> layouts() {
  std::vector<Layout> t;
  t.push_back({"SAMPLE", kSampleBase, kNotMultiplexed, [](std::mt19937& rng, std::uint8_t* b) {
                 const SampleFrame s{static_cast<std::uint32_t>(rng()), static_cast<std::int16_t>(rng()),
                                     static_cast<std::uint8_t>(rng() & 3)};
                 encode(s, b);
                 SampleFrame back;
                 EXPECT_EQ(decode(b, kSampleLength, back), DecodeError::none);
                 EXPECT_EQ(back, s);
                 return Values{{"index", s.index},
                               {"adc_counts", s.adc_counts},
                               {"over_range", s.flags & 1},
                               {"last_sample", (s.flags >> 1) & 1}};
               }});
  t.push_back({"COMMAND", kCommandBase, kNotMultiplexed, [](std::mt19937& rng, std::uint8_t* b) {
                 const CommandFrame c{static_cast<std::uint32_t>(rng()), static_cast<std::int16_t>(rng()),
                                      static_cast<std::uint8_t>((rng() % 3) | (rng() & 0x1C)), u8(rng)};
                 encode(c, b);
                 CommandFrame back;
                 EXPECT_EQ(decode(b, kCommandLength, back), DecodeError::none);
                 EXPECT_EQ(back, c);
                 return Values{{"index", c.index},
                               {"dac_code", c.dac_code},
                               {"mode", c.status & kStatusModeMask},
                               {"adc_over_range", (c.status & kStatusAdcOverRange) ? 1 : 0},
                               {"sample_missed", (c.status & kStatusSampleMissed) ? 1 : 0},
                               {"safe_zero", (c.status & kStatusSafeZero) ? 1 : 0},
                               {"generation", c.generation}};
               }});
  t.push_back(
      {"FAULT", kFaultBase, kNotMultiplexed, [](std::mt19937& rng, std::uint8_t* b) {
         const FaultFrame f{static_cast<std::uint8_t>(rng() % 4), u8(rng), static_cast<std::uint16_t>(rng()),
                            static_cast<std::uint32_t>(rng())};
         encode(f, b);
         FaultFrame back;
         EXPECT_EQ(decode(b, kFaultLength, back), DecodeError::none);
         EXPECT_EQ(back, f);
         return Values{
             {"code", f.code}, {"status", f.flags}, {"missed_samples", f.missed_samples}, {"last_index", f.last_index}};
       }});
  t.push_back({"HEARTBEAT", kHeartbeatBase, kNotMultiplexed, [](std::mt19937& rng, std::uint8_t* b) {
                 const HeartbeatFrame h{static_cast<DriveState>(rng() % 5), static_cast<std::uint8_t>(rng() % 5),
                                        static_cast<std::uint16_t>(rng()), static_cast<std::uint32_t>(rng())};
                 encode(h, b);
                 HeartbeatFrame back;
                 EXPECT_EQ(decode(b, kHeartbeatLength, back), DecodeError::none);
                 EXPECT_EQ(back, h);
                 return Values{{"state", static_cast<int>(h.state)},
                               {"mode", h.mode},
                               {"faults", h.faults},
                               {"generation", h.generation}};
               }});

  // PARAM_REQUEST, one layout per command: signal names are <prefix>_<field>.
  struct Req {
    ParamCommand c;
    const char* prefix;
    const char* arg0;
    const char* arg1;
    bool value;
  };
  for (const Req r :
       {Req{ParamCommand::get_info, "info", nullptr, nullptr, false},
        Req{ParamCommand::describe, "describe", "index", "field", false},
        Req{ParamCommand::state, "state", "which", nullptr, false},
        Req{ParamCommand::save, "save", nullptr, nullptr, false},
        Req{ParamCommand::load, "load", nullptr, nullptr, false},
        Req{ParamCommand::defaults, "defaults", nullptr, nullptr, false},
        Req{ParamCommand::read, "read", "id", "which", false}, Req{ParamCommand::write, "write", "id", nullptr, true},
        Req{ParamCommand::commit, "commit", nullptr, nullptr, false},
        Req{ParamCommand::rollback, "rollback", nullptr, nullptr, false},
        Req{ParamCommand::discard, "discard", nullptr, nullptr, false},
        Req{ParamCommand::mode, "mode", "what", "value", false}}) {
    t.push_back({std::string("PARAM_REQUEST ") + r.prefix, kParamRequestBase, static_cast<int>(r.c),
                 [r](std::mt19937& rng, std::uint8_t* b) {
                   ParamRequest q{r.c, u8(rng), r.arg0 ? u8(rng) : std::uint8_t{0}, r.arg1 ? u8(rng) : std::uint8_t{0},
                                  r.value ? static_cast<std::int32_t>(rng()) : 0};
                   if (r.c == ParamCommand::read) q.arg1 &= 1;
                   const std::uint8_t length = encode(q, b);
                   EXPECT_EQ(length, kParamFrameLength) << "the DBC's length: a strict decoder refuses a shorter frame";
                   ParamRequest back;
                   EXPECT_EQ(decode(b, length, back), DecodeError::none);
                   EXPECT_EQ(back, q);
                   const std::string p = r.prefix;
                   Values v{{"command", static_cast<int>(r.c)}, {p + "_seq", q.seq}};
                   if (r.arg0) v[p + "_" + r.arg0] = q.arg0;
                   if (r.arg1) v[p + "_" + r.arg1] = q.arg1;
                   if (r.value) v[p + "_value"] = q.value;
                   return v;
                 }});
  }
  // SECURITY_REQUEST on the same id.
  for (const auto c :
       {sec::SecurityCommand::challenge_request, sec::SecurityCommand::lock, sec::SecurityCommand::status}) {
    t.push_back(
        {"SECURITY_REQUEST", sec::kSecurityRequestBase, static_cast<int>(c), [c](std::mt19937& rng, std::uint8_t* b) {
           const sec::SecurityRequest q{c, c == sec::SecurityCommand::challenge_request ? u8(rng) : std::uint8_t{0}};
           const std::uint8_t length = sec::encode(q, b);
           EXPECT_EQ(length, kParamFrameLength) << "the DBC's length: a strict decoder refuses a shorter frame";
           sec::SecurityRequest back;
           EXPECT_EQ(sec::decode(b, length, back), DecodeError::none);
           EXPECT_EQ(back, q);
           Values v{{"command", static_cast<int>(c)}};
           if (c == sec::SecurityCommand::challenge_request) v["challenge_purpose"] = q.purpose;
           if (c == sec::SecurityCommand::lock) v["lock_reserved"] = 0;      // the zero padding, declared so that
           if (c == sec::SecurityCommand::status) v["status_reserved"] = 0;  // the DBC knows the multiplexor value
           return v;
         }});
  }

  // PARAM_RESPONSE, one layout per command (and 0x80, the answer to an unknown one).
  struct Resp {
    std::uint8_t c;
    const char* prefix;
    const char* arg;
    const char* data;
    bool signed_data;
  };
  for (const Resp r :
       {Resp{kUnknownCommandResponse, "unknown", nullptr, nullptr, false},
        Resp{0x81, "info", "count", "generation", false}, Resp{0x82, "describe", "index", "data", false},
        Resp{0x90, "read", "id", "value", true}, Resp{0x91, "write", "id", "value", true},
        Resp{0x92, "commit", "bad_id", "generation", false}, Resp{0x93, "rollback", nullptr, "generation", false},
        Resp{0x94, "discard", nullptr, "generation", false}, Resp{0xA0, "mode", "what", "value", false},
        Resp{0x83, "state", "arg", "data", false}, Resp{0x95, "save", "slot", "generation", false},
        Resp{0x96, "load", "result", "generation", false}, Resp{0x97, "defaults", nullptr, "generation", false}}) {
    t.push_back(
        {std::string("PARAM_RESPONSE ") + r.prefix, kParamResponseBase, r.c, [r](std::mt19937& rng, std::uint8_t* b) {
           const bool unknown = r.c == kUnknownCommandResponse;
           const ParamResponse a{r.c, u8(rng), unknown ? ParamStatus::malformed : static_cast<ParamStatus>(rng() % 8),
                                 r.arg ? u8(rng) : std::uint8_t{0}, r.data ? static_cast<std::uint32_t>(rng()) : 0u};
           encode(a, b);
           ParamResponse back;
           EXPECT_EQ(decode(b, kParamFrameLength, back), DecodeError::none);
           EXPECT_EQ(back, a);
           const std::string p = r.prefix;
           Values v{{"command", r.c}, {p + "_seq", a.seq}, {p + "_status", static_cast<int>(a.status)}};
           if (r.arg) v[p + "_" + r.arg] = a.arg;
           if (r.data)
             v[p + "_" + r.data] =
                 r.signed_data ? std::int64_t{static_cast<std::int32_t>(a.data)} : std::int64_t{a.data};
           return v;
         }});
  }
  // SECURITY_ACK on the same id.
  for (const auto& [c, p] :
       std::vector<std::pair<sec::SecurityCommand, std::string>>{{sec::SecurityCommand::challenge_request, "challenge"},
                                                                 {sec::SecurityCommand::lock, "lock"},
                                                                 {sec::SecurityCommand::status, "status"},
                                                                 {sec::SecurityCommand::unlock_result, "unlock"}}) {
    t.push_back({"SECURITY_ACK " + p, sec::kSecurityAckBase, static_cast<int>(c),
                 [c = c, p = p](std::mt19937& rng, std::uint8_t* b) {
                   const sec::SecurityAck a{
                       c,       static_cast<ParamStatus>(rng() % 8), static_cast<sec::UnlockResult>(rng() % 8),
                       u8(rng), static_cast<std::uint16_t>(rng()),   static_cast<std::uint16_t>(rng())};
                   sec::encode(a, b);
                   sec::SecurityAck back;
                   EXPECT_EQ(sec::decode(b, sec::kSecurityAckLength, back), DecodeError::none);
                   EXPECT_EQ(back, a);
                   return Values{{"command", static_cast<int>(c)},
                                 {p + "_ack_status", static_cast<int>(a.status)},
                                 {p + "_ack_detail", static_cast<int>(a.detail)},
                                 {p + "_ack_failures", a.failures},
                                 {p + "_ack_unlock_left", a.unlock_left_100ms},
                                 {p + "_ack_backoff_left", a.backoff_left_100ms}};
                 }});
  }
  const auto le64 = [](const std::uint8_t* b) {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(b[i]) << (8 * i);
    return static_cast<std::int64_t>(v);
  };
  t.push_back({"CHALLENGE", sec::kChallengeBase, kNotMultiplexed, [le64](std::mt19937& rng, std::uint8_t* b) {
                 sec::Challenge c{};
                 for (auto& x : c) x = u8(rng);
                 sec::encode(c, b);
                 sec::Challenge back{};
                 EXPECT_EQ(sec::decode_challenge(b, sec::kChallengeLength, back), DecodeError::none);
                 EXPECT_EQ(back, c);
                 return Values{{"challenge", le64(c.data())}};
               }});
  t.push_back(
      {"UNLOCK_RESPONSE", sec::kUnlockResponseBase, kNotMultiplexed, [le64](std::mt19937& rng, std::uint8_t* b) {
         sec::Tag tag{};
         for (auto& x : tag) x = u8(rng);
         sec::encode_response(tag, b);
         sec::Tag back{};
         EXPECT_EQ(sec::decode_response(b, sec::kUnlockResponseLength, back), DecodeError::none);
         EXPECT_EQ(back, tag);
         return Values{{"tag", le64(tag.data())}};
       }});
  // The telemetry commands (0x30-0x3D) on the parameter request / response ids.
  struct TReq {
    TelemetryCommand c;
    const char* prefix;
  };
  for (const TReq r :
       {TReq{TelemetryCommand::stream_start, "stream_start"}, TReq{TelemetryCommand::stream_stop, "stream_stop"},
        TReq{TelemetryCommand::capture_arm, "capture_arm"}, TReq{TelemetryCommand::capture_level, "capture_level"},
        TReq{TelemetryCommand::capture_status, "capture_status"},
        TReq{TelemetryCommand::capture_index, "capture_index"},
        TReq{TelemetryCommand::capture_upload, "capture_upload"},
        TReq{TelemetryCommand::capture_abort, "capture_abort"}}) {
    t.push_back({std::string("PARAM_REQUEST ") + r.prefix, kParamRequestBase, static_cast<int>(r.c),
                 [r](std::mt19937& rng, std::uint8_t* b) {
                   const bool ab = r.c == TelemetryCommand::stream_start || r.c == TelemetryCommand::capture_arm ||
                                   r.c == TelemetryCommand::capture_upload;
                   const bool arm = r.c == TelemetryCommand::capture_arm;
                   const TelemetryRequest q{
                       r.c,
                       u8(rng),
                       ab ? static_cast<std::uint16_t>(rng()) : std::uint16_t{0},
                       ab ? static_cast<std::uint16_t>(rng()) : std::uint16_t{0},
                       arm ? u8(rng) : std::uint8_t{0},
                       arm ? u8(rng) : std::uint8_t{0},
                       r.c == TelemetryCommand::capture_level ? static_cast<std::int32_t>(rng()) : 0};
                   const std::uint8_t length = encode(q, b);
                   EXPECT_EQ(length, kParamFrameLength) << "the DBC's length: a strict decoder refuses a shorter frame";
                   TelemetryRequest back;
                   EXPECT_EQ(decode(b, length, back), DecodeError::none);
                   EXPECT_EQ(back, q);
                   const std::string p = r.prefix;
                   Values v{{"command", static_cast<int>(r.c)}, {p + "_seq", q.seq}};
                   if (r.c == TelemetryCommand::stream_start) {
                     v[p + "_mask"] = q.a;
                     v[p + "_decimation"] = q.b;
                   } else if (arm) {
                     v[p + "_mask"] = q.a;
                     v[p + "_samples"] = q.b;
                     v[p + "_trigger"] = q.trigger;
                     v[p + "_signal"] = q.signal;
                   } else if (r.c == TelemetryCommand::capture_upload) {
                     v[p + "_first"] = q.a;
                     v[p + "_count"] = q.b;
                   } else if (r.c == TelemetryCommand::capture_level) {
                     v[p + "_level"] = q.level;
                   }
                   return v;
                 }});
  }
  struct TResp {
    std::uint8_t c;
    const char* prefix;
    const char* arg;
    const char* data;
  };
  for (const TResp r :
       {TResp{0xB0, "stream_start", "frames_per_group", "generation"}, TResp{0xB1, "stream_stop", nullptr, "frames"},
        TResp{0xB8, "capture_arm", "signals", "capacity"}, TResp{0xB9, "capture_level", nullptr, "level"},
        TResp{0xBA, "capture_status", "state", "recorded"}, TResp{0xBB, "capture_index", "state", "first_index"},
        TResp{0xBC, "capture_upload", "signals", "frames"}, TResp{0xBD, "capture_abort", "state", nullptr}}) {
    t.push_back(
        {std::string("PARAM_RESPONSE ") + r.prefix, kParamResponseBase, r.c, [r](std::mt19937& rng, std::uint8_t* b) {
           const TelemetryResponse a{r.c, u8(rng), static_cast<ParamStatus>(rng() % 8),
                                     r.arg ? u8(rng) : std::uint8_t{0},
                                     r.data ? static_cast<std::uint32_t>(rng()) : 0u};
           encode(a, b);
           TelemetryResponse back;
           EXPECT_EQ(decode(b, 8, back), DecodeError::none);
           EXPECT_EQ(back, a);
           const std::string p = r.prefix;
           Values v{{"command", r.c}, {p + "_seq", a.seq}, {p + "_status", static_cast<int>(a.status)}};
           if (r.arg) v[p + "_" + r.arg] = a.arg;
           if (r.data) v[p + "_" + r.data] = a.data;
           return v;
         }});
  }
  // TELEMETRY and CAPTURE: one layout per signal id (the multiplexor), the value raw.
  for (std::uint8_t i = 0; i < kSignalCount; ++i) {
    for (const bool capture : {false, true}) {
      if (capture && !(kCapturableMask & (1u << i))) continue;
      t.push_back(
          {std::string(capture ? "CAPTURE " : "TELEMETRY ") + std::string(kSignalInfo[i].name),
           capture ? kCaptureDataBase : kTelemetryBase, i, [i, capture](std::mt19937& rng, std::uint8_t* b) {
             const ValueFrame f{static_cast<std::uint16_t>(rng()), static_cast<Signal>(i),
                                capture ? std::uint8_t{0} : u8(rng), static_cast<std::int32_t>(rng())};
             encode(f, b);
             ValueFrame back;
             EXPECT_EQ(decode(b, kTelemetryFrameLength, back), DecodeError::none);
             EXPECT_EQ(back, f);
             const std::int64_t value =
                 kSignalInfo[i].is_signed ? std::int64_t{f.value} : std::int64_t{static_cast<std::uint32_t>(f.value)};
             Values v{{capture ? "sample" : "seq", f.seq}, {"signal_id", i}, {std::string(kSignalInfo[i].name), value}};
             if (!capture) v["index_low"] = f.tag;
             return v;
           }});
    }
  }
  return t;
}

TEST(Protocol, EveryFrameIdOfTheProtocolHeadersHasADbcMessageAndALayout) {
  const auto dbc = load_dbc();
  const auto bases = header_frame_bases();
  ASSERT_GE(bases.size(), 8u) << "the header scan found too few k...Base definitions";
  std::set<std::uint32_t> table_bases;
  for (const auto& l : layouts()) table_bases.insert(l.base);
  for (const auto& [base, names] : bases) {
    EXPECT_TRUE(dbc.count(frame_id(base, 1))) << names << "(0x" << std::hex << base << "): no DBC message for node 1";
    EXPECT_TRUE(table_bases.count(base)) << names << "(0x" << std::hex << base << "): no row in layouts()";
  }
  for (const auto& [id, message] : dbc)
    EXPECT_TRUE(bases.count(id - 1)) << message.name << ": a DBC message no protocol header defines";
  // Every command the codecs know has a request and a response layout.
  std::set<std::pair<std::uint32_t, int>> muxes;
  for (const auto& l : layouts()) muxes.insert({l.base, l.mux});
  for (int c = 0; c < 256; ++c) {
    if (known_command(static_cast<std::uint8_t>(c))) {
      EXPECT_TRUE(muxes.count({kParamRequestBase, c})) << "request command " << c;
      EXPECT_TRUE(muxes.count({kParamResponseBase, c | kResponseFlag})) << "response command " << c;
    }
    if (known_telemetry_command(static_cast<std::uint8_t>(c))) {
      EXPECT_TRUE(muxes.count({kParamRequestBase, c})) << "telemetry request command " << c;
      EXPECT_TRUE(muxes.count({kParamResponseBase, c | kTelemetryResponseFlag})) << "telemetry response command " << c;
    }
    if (sec::valid_security_command(static_cast<std::uint8_t>(c))) {
      EXPECT_TRUE(muxes.count({sec::kSecurityAckBase, c})) << "security ACK " << c;
    }
  }
}

TEST(Protocol, DbcSignalLayoutsMatchTheCodecsFieldByField) {
  const auto dbc = load_dbc();
  std::mt19937 rng(42);
  std::map<std::uint32_t, std::set<int>> muxes_in_table;
  for (const auto& l : layouts()) {
    SCOPED_TRACE(l.what);
    const auto it = dbc.find(frame_id(l.base, 1));
    ASSERT_NE(it, dbc.end());
    const DbcMessage& m = it->second;
    EXPECT_EQ(m.length, 8);
    EXPECT_EQ(m.multiplexor.empty(), l.mux == kNotMultiplexed);
    muxes_in_table[l.base].insert(l.mux);
    // The signals of this layout: the plain ones plus those of its multiplexor value.
    std::map<std::string, DbcSignal> signals =
        m.signals.count(kNotMultiplexed) ? m.signals.at(kNotMultiplexed) : std::map<std::string, DbcSignal>{};
    if (l.mux != kNotMultiplexed && m.signals.count(l.mux))
      for (const auto& [name, s] : m.signals.at(l.mux)) signals[name] = s;
    for (int n = 0; n < 500; ++n) {
      std::uint8_t b[8] = {};
      const Values expected = l.generate(rng, b);
      std::set<std::string> dbc_names, codec_names;
      for (const auto& [name, s] : signals) dbc_names.insert(name);
      for (const auto& [name, v] : expected) codec_names.insert(name);
      ASSERT_EQ(dbc_names, codec_names) << "the DBC and the codec name different fields";
      for (const auto& [name, v] : expected) ASSERT_EQ(signals.at(name).extract(b), v) << name;
      if (l.mux != kNotMultiplexed) {
        ASSERT_EQ(signals.at(m.multiplexor).extract(b), l.mux);
      }
    }
  }
  // No multiplexor value in the DBC that the table does not know.
  for (const auto& [id, m] : dbc)
    for (const auto& [mux, s] : m.signals)
      if (mux != kNotMultiplexed) {
        EXPECT_TRUE(muxes_in_table[id - 1].count(mux)) << m.name << " m" << mux;
      }
}

TEST(Protocol, DecodersRefuseWrongLengthsAndUndefinedBits) {
  std::uint8_t b[8] = {};
  SampleFrame s;
  CommandFrame c;
  for (std::uint8_t len : {0, 1, 7}) {
    EXPECT_EQ(decode(b, len, s), DecodeError::wrong_length);
    EXPECT_EQ(decode(b, len, c), DecodeError::wrong_length);
  }
  b[6] = 0x80;
  EXPECT_EQ(decode(b, 8, s), DecodeError::bad_value);
  EXPECT_EQ(decode(b, 8, c), DecodeError::bad_value);
  b[6] = 0x03;  // mode 3: a benchmark baseline (pid_ff or pid_dob)
  EXPECT_EQ(decode(b, 8, c), DecodeError::none);
  EXPECT_EQ(status_mode(3), 3);
  EXPECT_EQ(status_mode(4), 3);  // pid_dob shares the two bits with pid_ff
  EXPECT_EQ(status_mode(2), 2);
  b[6] = 0;
  b[7] = 1;  // reserved byte of SAMPLE
  EXPECT_EQ(decode(b, 8, s), DecodeError::bad_value);
}

// TELEMETRY and CAPTURE are multiplexed on signal_id: each value has its own factor (the Q
// format) and unit in the DBC; they must be kSignalInfo's (the layouts: the tests above).
TEST(Protocol, TelemetryValuesHaveTheirQFormatAndUnitInTheDbc) {
  struct MuxSignal {
    int mux = -1, start = 0, length = 0;
    bool is_signed = false;
    double factor = 0;
    std::string unit;
  };
  std::ifstream in(HDDSERVO_DBC_PATH);
  const std::regex bo(R"(^BO_ (\d+) (\w+): (\d+) \w+)");
  const std::regex plain(R"(^ SG_ (\w+) (M )?: (\d+)\|(\d+)@1([+-]) \(1,0\))");
  const std::regex muxed(R"re(^ SG_ (\w+) m(\d+) : (\d+)\|(\d+)@1([+-]) \(([0-9.E+-]+),0\) \[[^\]]*\] "([^"]*)")re");
  std::map<std::uint32_t, std::map<std::string, MuxSignal>> msgs;
  std::map<std::uint32_t, std::string> multiplexor;
  std::uint32_t current = 0;
  std::smatch m;
  for (std::string line; std::getline(in, line);) {
    if (std::regex_search(line, m, bo)) {
      current = static_cast<std::uint32_t>(std::stoul(m[1]));
    } else if (std::regex_search(line, m, muxed)) {
      msgs[current][m[1]] =
          MuxSignal{std::stoi(m[2]), std::stoi(m[3]), std::stoi(m[4]), m[5] == "-", std::stod(m[6]), m[7]};
    } else if (std::regex_search(line, m, plain)) {
      msgs[current][m[1]] = MuxSignal{-1, std::stoi(m[3]), std::stoi(m[4]), m[5] == "-", 1.0, ""};
      if (m[2].matched) multiplexor[current] = m[1];
    }
  }
  const std::uint32_t telemetry = frame_id(kTelemetryBase, 1), capture = frame_id(kCaptureDataBase, 1);
  ASSERT_EQ(multiplexor[telemetry], "signal_id");
  ASSERT_EQ(multiplexor[capture], "signal_id");
  for (std::uint8_t i = 0; i < kSignalCount; ++i) {
    const auto& info = kSignalInfo[i];
    const std::string name(info.name);
    for (std::uint32_t id : {telemetry, capture}) {
      const bool expected = id == telemetry || (kCapturableMask & (1u << i));
      ASSERT_EQ(msgs[id].count(name), expected ? 1u : 0u) << name << " in " << id;
      if (!expected) continue;
      const auto& s = msgs[id].at(name);
      EXPECT_EQ(s.mux, i) << name;
      EXPECT_EQ(s.start, 32);
      EXPECT_EQ(s.length, 32);
      EXPECT_EQ(s.is_signed, info.is_signed) << name;
      EXPECT_EQ(s.factor, std::ldexp(1.0, -info.frac_bits)) << name;  // exact: the factor is a power of two
      std::string unit(info.unit);  // kSignalInfo spells units for CSV headers: V_s_per_um = V s/um
      if (unit == "V_s_per_um") unit = "V s/um";
      if (unit == "V_s2_per_um") unit = "V s^2/um";
      EXPECT_EQ(s.unit, unit) << name;
    }
  }
}

}  // namespace

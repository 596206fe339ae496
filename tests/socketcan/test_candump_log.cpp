// CandumpLog / CandumpLogReader: format, round trip, buffering, errors with line numbers, and that
// can-utils' log2asc reads what we write.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "hal/socketcan/can_socket.hpp"
#include "hal/socketcan/candump_log.hpp"

namespace sc = hddservo::hal::socketcan;
using hddservo::hal::CanFrame;

namespace {

CanFrame make(std::uint32_t id, bool ext, bool fd, bool brs, std::initializer_list<std::uint8_t> bytes) {
  CanFrame f;
  f.id = id;
  f.extended = ext;
  f.fd = fd;
  f.bit_rate_switch = brs;
  f.length = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (auto b : bytes) f.data[i++] = b;
  return f;
}

std::string line_of(std::int64_t ts, const char* iface, const CanFrame& f) {
  char buf[sc::kCandumpMaxLine];
  return std::string(buf, sc::format_candump_line(buf, ts, iface, f));
}

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("hddservo_" + std::to_string(::getpid()) + "_" + name);
}

}  // namespace

TEST(CandumpFormat, ClassicStandard) {
  EXPECT_EQ(line_of(1702490000123456000, "vcan0", make(0x101, false, false, false, {1, 2, 3, 4, 5, 6, 7, 8})),
            "(1702490000.123456) vcan0 101#0102030405060708\n");
}

TEST(CandumpFormat, ExtendedIdHasEightDigitsAndZeroPadsTimestamp) {
  EXPECT_EQ(line_of(5'000'001'000, "can1", make(0x1F334455, true, false, false, {0xC0, 0xFF, 0xEE})),
            "(0000000005.000001) can1 1F334455#C0FFEE\n");
  EXPECT_EQ(line_of(0, "vcan0", make(0x5, true, false, false, {})), "(0000000000.000000) vcan0 00000005#\n");
  EXPECT_EQ(line_of(0, "vcan0", make(0x7, false, false, false, {})), "(0000000000.000000) vcan0 007#\n");
}

TEST(CandumpFormat, FdFlagsNibble) {
  // FDF (4) always, BRS (1) when set: what candump prints on kernels >= 6.0.
  EXPECT_EQ(line_of(1'000'000'000, "vcan0", make(0x123, false, true, true, {0xAA, 0xBB})),
            "(0000000001.000000) vcan0 123##5AABB\n");
  EXPECT_EQ(line_of(1'000'000'000, "vcan0", make(0x123, false, true, false, {})), "(0000000001.000000) vcan0 123##4\n");
}

TEST(CandumpFormat, RefusesWhatItCannotWrite) {
  char buf[sc::kCandumpMaxLine];
  EXPECT_EQ(sc::format_candump_line(buf, 0, "vcan0", make(0x800, false, false, false, {})), 0u);  // id > 11 bits
  EXPECT_EQ(sc::format_candump_line(buf, 0, "", make(0x1, false, false, false, {})), 0u);
  EXPECT_EQ(sc::format_candump_line(buf, 0, "a name too long!", make(0x1, false, false, false, {})), 0u);
  EXPECT_EQ(sc::format_candump_line(buf, 0, "two words", make(0x1, false, false, false, {})), 0u);
  CanFrame f = make(0x1, false, false, false, {});
  f.length = 9;  // classic > 8
  EXPECT_EQ(sc::format_candump_line(buf, 0, "vcan0", f), 0u);
  f.fd = true;  // FD 9 is not a DLC length
  EXPECT_EQ(sc::format_candump_line(buf, 0, "vcan0", f), 0u);
  f.length = 12;
  EXPECT_GT(sc::format_candump_line(buf, 0, "vcan0", f), 0u);
}

TEST(CandumpFormat, LongestLineFits) {
  CanFrame f = make(0x1FFFFFFF, true, true, true, {});
  f.length = 64;
  f.data.fill(0xFF);
  sc::LogRecord r;
  r.timestamp_ns = INT64_MAX;
  r.interface = "abcdefghijklmno";
  r.frame = f;
  r.direction = 'T';
  const std::string s = sc::format_candump_line(r);
  EXPECT_LE(s.size(), sc::kCandumpMaxLine);
  EXPECT_EQ(s.back(), '\n');
}

TEST(CandumpParse, ReadsCandumpOutput) {
  // Lines as candump -L prints them (the last with -x), plus an error frame and remote frames.
  std::istringstream in(
      "(1702490000.123456) vcan0 101#0102030405060708\n"
      "(1702490000.123457) vcan0 1F334455##5112233445566778899AABBCCDDEEFF00\n"
      "\n"
      "# a comment\n"
      "DROPCOUNT: dropped 3 CAN frames on 'vcan0' socket (total drops 3)\n"
      "(1702490000.123458)  can1 123#R\n"
      "(1702490000.123459) vcan0 456#R3 T\n"
      "(1702490000.123460) vcan0 20000004#0004000000000000\n"
      "(1702490000.123461) vcan0 7FF#11.22.33 R\n");
  const auto recs = sc::read_candump_log(in);
  ASSERT_EQ(recs.size(), 6u);
  EXPECT_EQ(recs[0].timestamp_ns, 1702490000123456000);
  EXPECT_EQ(recs[0].interface, "vcan0");
  EXPECT_EQ(recs[0].frame, make(0x101, false, false, false, {1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(recs[1].frame,
            make(0x1F334455, true, true, true,
                 {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88, 0x99, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF, 0x00}));
  EXPECT_EQ(recs[1].fd_flags, 5);
  EXPECT_EQ(recs[2].interface, "can1");
  EXPECT_EQ(recs[2].kind, sc::LogFrameKind::remote);
  EXPECT_EQ(recs[2].frame.length, 0);
  EXPECT_EQ(recs[3].kind, sc::LogFrameKind::remote);
  EXPECT_EQ(recs[3].frame.length, 3);
  EXPECT_EQ(recs[3].direction, 'T');
  EXPECT_EQ(recs[4].kind, sc::LogFrameKind::error);
  EXPECT_EQ(recs[4].frame.id, 0x4u);  // CAN_ERR_CRTL
  EXPECT_EQ(recs[4].frame.data[1], 0x04);
  EXPECT_EQ(recs[5].frame, make(0x7FF, false, false, false, {0x11, 0x22, 0x33}));
  EXPECT_EQ(recs[5].direction, 'R');
}

TEST(CandumpParse, LatestRepresentableTimestamp) {
  sc::LogRecord r;
  std::string error;
  ASSERT_TRUE(sc::parse_candump_line("(9223372036.854775807) vcan0 101#00", r, error)) << error;
  EXPECT_EQ(r.timestamp_ns, INT64_MAX);
  ASSERT_TRUE(sc::parse_candump_line("(000000000001.5) vcan0 101#00", r, error)) << error;  // leading zeros are fine
  EXPECT_EQ(r.timestamp_ns, 1'500'000'000);
}

TEST(CandumpParse, ErrorsNameTheLine) {
  struct Case {
    const char* line;
    const char* reason;
  };
  const Case cases[] = {
      {"vcan0 101#00", "expected '('"},
      {"(123.456 vcan0 101#00", "without ')'"},
      {"(123) vcan0 101#00", "without '.'"},
      {"(12a.456) vcan0 101#00", "seconds"},
      {"(123.456) vcan0", "no frame"},
      {"(123.456) vcan0 10100", "without '#'"},
      {"(123.456) vcan0 1011#00", "3 (11-bit) or 8 (29-bit)"},
      {"(123.456) vcan0 800#00", "above 7FF"},
      {"(123.456) vcan0 10G#00", "not hex"},
      {"(123.456) vcan0 101#0", "odd number"},
      {"(123.456) vcan0 101#000102030405060708", "longer than 8"},
      {"(123.456) vcan0 101##5000102030405060708", "not one a DLC encodes"},
      {"(123.456) vcan0 101##", "flags nibble"},
      {"(123.456) vcan0 101#R9", "remote frame DLC"},
      {"(123.456) vcan0 101#00 X", "unexpected text"},
      {"(123.456) vcan0 20000004#00", "8 data bytes"},
      // int64 nanoseconds end at 9223372036.854775807 s; 12 digits of seconds used to overflow.
      {"(999999999999.000000) vcan0 101#00", "out of range"},
      {"(9223372037.000000) vcan0 101#00", "out of range"},
      {"(9223372036.854775808) vcan0 101#00", "out of range"},
      {"(00000000000000000000000000009223372037.0) vcan0 101#00", "out of range"},
      {"(.5) vcan0 101#00", "seconds"},
  };
  for (const Case& c : cases) {
    std::istringstream in(std::string("(1.000000) vcan0 001#\n\n") + c.line + "\n");
    try {
      sc::read_candump_log(in, "test.log");
      ADD_FAILURE() << "accepted: " << c.line;
    } catch (const sc::CandumpParseError& e) {
      EXPECT_EQ(e.line(), 3u) << c.line;
      EXPECT_NE(std::string(e.what()).find("test.log:3: "), std::string::npos) << e.what();
      EXPECT_NE(e.reason().find(c.reason), std::string::npos) << c.line << " -> " << e.reason();
    }
  }
}

TEST(CandumpLog, RoundTripThroughAFile) {
  std::mt19937 rng(42);
  std::vector<sc::LogRecord> written;
  const std::uint8_t fd_lengths[] = {0, 1, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  std::int64_t ts = 1'702'490'000'000'000'000;
  for (int i = 0; i < 5000; ++i) {
    sc::LogRecord r;
    ts += 100'000 + static_cast<std::int64_t>(rng() % 7) * 1000;  // microsecond resolution survives
    r.timestamp_ns = ts;
    r.interface = (i % 3 == 0) ? "vcan0" : "vcan1";
    CanFrame& f = r.frame;
    f.extended = rng() % 2;
    f.id = rng() & (f.extended ? 0x1FFFFFFFu : 0x7FFu);
    f.fd = rng() % 2;
    f.bit_rate_switch = f.fd && rng() % 2;
    f.length = f.fd ? fd_lengths[rng() % 11] : static_cast<std::uint8_t>(rng() % 9);
    for (std::size_t b = 0; b < f.length; ++b) f.data[b] = static_cast<std::uint8_t>(rng());
    written.push_back(r);
  }
  const auto path = temp_path("roundtrip.log");
  {
    sc::CandumpLog log(path.string(), 16 * 1024);
    for (const auto& r : written) ASSERT_TRUE(log.write(r.timestamp_ns, r.interface, r.frame));
    EXPECT_EQ(log.lines_written(), written.size());
    // Buffered: far fewer write(2) calls than lines (about 16 KiB per call).
    EXPECT_LT(log.syscalls(), written.size() / 50);
  }  // destructor flushes
  const auto read = sc::read_candump_log(path.string());
  ASSERT_EQ(read.size(), written.size());
  for (std::size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(read[i].timestamp_ns, written[i].timestamp_ns) << i;
    EXPECT_EQ(read[i].interface, written[i].interface) << i;
    EXPECT_EQ(read[i].frame, written[i].frame) << i;
    EXPECT_EQ(read[i].kind, sc::LogFrameKind::data);
  }
  std::filesystem::remove(path);
}

TEST(CandumpLog, RecordsOfEveryKindRoundTrip) {
  std::vector<sc::LogRecord> recs(4);
  recs[0].frame = make(0x42, false, false, false, {9});
  recs[1].kind = sc::LogFrameKind::remote;
  recs[1].frame = make(0x43, true, false, false, {});
  recs[1].frame.length = 5;
  recs[2].kind = sc::LogFrameKind::error;
  recs[2].frame = make(0x40, false, false, false, {0, 0, 0, 0, 0, 0, 0, 0});  // CAN_ERR_BUSOFF
  recs[3].frame = make(0x44, false, true, false, {1, 2});
  recs[3].fd_flags = 0x6;  // ESI | FDF
  recs[3].direction = 'T';
  std::string text;
  for (auto& r : recs) {
    r.interface = "can0";
    text += sc::format_candump_line(r);
  }
  std::istringstream in(text);
  const auto back = sc::read_candump_log(in);
  EXPECT_EQ(back, recs) << text;
}

TEST(CandumpLog, FlushAndCloseAreExplicitToo) {
  const auto path = temp_path("flush.log");
  sc::CandumpLog log(path.string());
  EXPECT_TRUE(log.write(1'000'000'000, "vcan0", make(0x1, false, false, false, {1})));
  EXPECT_GT(log.buffered_bytes(), 0u);
  EXPECT_EQ(log.syscalls(), 0u);  // nothing written yet
  log.flush();
  EXPECT_EQ(log.buffered_bytes(), 0u);
  EXPECT_EQ(std::filesystem::file_size(path), std::string("(0000000001.000000) vcan0 001#01\n").size());
  log.close();
  log.close();  // idempotent
  EXPECT_FALSE(log.write(0, "vcan0", make(0x1, false, false, false, {})));
  std::filesystem::remove(path);
}

TEST(CandumpLog, OpenFailureNamesThePath) {
  try {
    sc::CandumpLog log("/nonexistent-dir/x.log");
    FAIL();
  } catch (const sc::SocketCanError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.log: open: No such file"), std::string::npos) << e.what();
  }
  EXPECT_THROW(sc::read_candump_log(std::string("/nonexistent-dir/x.log")), sc::SocketCanError);
}

// can-utils' own log2asc parses our log (classic, extended and FD lines).
TEST(CandumpLog, Log2ascAcceptsIt) {
  if (!std::filesystem::exists("/usr/bin/log2asc")) GTEST_SKIP() << "can-utils' log2asc not installed";
  const auto log_path = temp_path("l2a.log"), asc_path = temp_path("l2a.asc");
  {
    sc::CandumpLog log(log_path.string());
    EXPECT_TRUE(
        log.write(1'700'000'000'000'000'000, "vcan0", make(0x101, false, false, false, {1, 2, 3, 4, 5, 6, 7, 8})));
    EXPECT_TRUE(log.write(1'700'000'000'000'100'000, "vcan0", make(0x1ABCDE0, true, false, false, {0xEE})));
    CanFrame fd = make(0x181, false, true, true, {});
    fd.length = 12;
    for (int i = 0; i < 12; ++i) fd.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(0xA0 + i);
    EXPECT_TRUE(log.write(1'700'000'000'000'200'000, "vcan0", fd));
  }
  const std::string cmd = "/usr/bin/log2asc -I " + log_path.string() + " -O " + asc_path.string() + " vcan0 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(asc_path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string asc = ss.str();
  EXPECT_NE(asc.find("101"), std::string::npos) << asc;
  EXPECT_NE(asc.find("01 02 03 04 05 06 07 08"), std::string::npos) << asc;
  EXPECT_NE(asc.find("1ABCDE0x"), std::string::npos) << asc;  // extended ids end in 'x'
  EXPECT_NE(asc.find("CANFD"), std::string::npos) << asc;
  EXPECT_NE(asc.find("A0 A1 A2 A3 A4 A5 A6 A7 A8 A9 AA AB"), std::string::npos) << asc;
  std::filesystem::remove(log_path);
  std::filesystem::remove(asc_path);
}

// host/unlock: key files, challenge hex as candump prints it, and the CLI, checked against the
// drive's own verification.
#ifdef HDDSERVO_HAVE_UNLOCK_HOST
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "session_fixture.hpp"
#include "unlock/unlock_host.hpp"

namespace sec = hddservo::security;
namespace un = hddservo::unlock;
using sec::UnlockResult;
using namespace sec_test;

TEST(HostUnlock, KeyText) {
  std::string err;
  auto k = un::parse_key_text("# drive 0042\n\n  00112233445566778899aabbccddeeff  \n", &err);
  ASSERT_TRUE(k) << err;
  EXPECT_EQ(k->bytes, test_key().bytes);
  EXPECT_FALSE(un::parse_key_text("", &err));
  EXPECT_FALSE(un::parse_key_text("0011\n2233\n", &err));
  EXPECT_FALSE(un::parse_key_text("00112233445566778899aabbccddeef", &err));
  EXPECT_NE(err.find("32 hex digits"), std::string::npos);
  EXPECT_FALSE(un::read_key_file("/nonexistent/key", &err));
}

// A malformed key line is most of a secret: the message names the line and the fault, never the text.
TEST(HostUnlock, KeyErrorsNameTheLineNeverTheKey) {
  std::string err;
  const std::string near_miss = "00112233445566778899aabbccddeef";  // one digit short
  EXPECT_FALSE(un::parse_key_text("# drive 7\n" + near_miss + "\n", &err));
  EXPECT_NE(err.find("line 2"), std::string::npos) << err;
  EXPECT_NE(err.find("32 hex digits"), std::string::npos) << err;
  EXPECT_NE(err.find("has 31"), std::string::npos) << err;
  EXPECT_EQ(err.find("00112233"), std::string::npos) << err;
  const std::string typo = "00112233445566778899aabbccddeefg";
  EXPECT_FALSE(un::parse_key_text(typo, &err));
  EXPECT_NE(err.find("line 1: character 32 is not a hex digit"), std::string::npos) << err;
  EXPECT_EQ(err.find("00112233"), std::string::npos) << err;
  EXPECT_FALSE(un::parse_key_text("\n00112233445566778899aabbccddeeff\n# x\nffeeddccbbaa99887766554433221100\n", &err));
  EXPECT_NE(err.find("line 4: a second key line (the key is on line 2"), std::string::npos) << err;
  EXPECT_EQ(err.find("ffeedd"), std::string::npos) << err;
  EXPECT_EQ(err.find("00112233"), std::string::npos) << err;
}

TEST(HostUnlock, ChallengeHexFormats) {
  const sec::Challenge want{0x00, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77};
  for (const char* text : {"0011223344556677", "00 11 22 33 44 55 66 77", "00:11:22:33:44:55:66:77",
                           "281#0011223344556677", "  00112233 44556677\n"}) {
    const auto c = un::parse_challenge_hex(text);
    ASSERT_TRUE(c) << text;
    EXPECT_EQ(*c, want) << text;
  }
  for (const char* bad : {"001122334455667", "001122334455667788", "0 011223344556677", "zz11223344556677", ""})
    EXPECT_FALSE(un::parse_challenge_hex(bad)) << bad;
}

TEST(HostUnlock, ResponseUnlocksTheDrive) {
  MemoryEpochStore store;
  sec::UnlockSession s(test_key(), kDeviceId);
  ASSERT_TRUE(s.begin(store));
  const auto c = s.request_challenge(0);
  const auto r = un::compute_response(test_key(), c.challenge, kDeviceId);
  EXPECT_EQ(un::to_hex(r).size(), 16u);
  EXPECT_EQ(un::cansend_frame(1, r).substr(0, 4), "681#");
  EXPECT_EQ(s.submit_response(0, r), UnlockResult::ok);
}

#ifdef SERVO_UNLOCK_RESPONSE_EXE
namespace {
std::string run(const std::string& cmd, int& status) {
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return out;
  char buf[256];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  status = ::pclose(p);
  return out;
}
}  // namespace

TEST(HostUnlock, CliPrintsTheResponseTheDriveAccepts) {
  const std::string key_path = ::testing::TempDir() + "security_test.key";
  {
    std::ofstream f(key_path);
    f << "# test key\n00112233445566778899aabbccddeeff\n";
  }
  MemoryEpochStore store;
  sec::UnlockSession s(test_key(), kDeviceId);
  ASSERT_TRUE(s.begin(store));
  const auto c = s.request_challenge(0);
  int status = -1;
  const std::string hex = un::to_hex(c.challenge);
  std::string out = run(std::string(SERVO_UNLOCK_RESPONSE_EXE) + " --key-file " + key_path + " --challenge " + hex +
                            " --device-id " + std::to_string(kDeviceId),
                        status);
  EXPECT_EQ(status, 0);
  ASSERT_EQ(out.size(), 17u) << out;
  const auto tag = un::parse_challenge_hex(out.substr(0, 16));  // same 8-byte hex format
  ASSERT_TRUE(tag);
  EXPECT_EQ(s.submit_response(0, *tag), UnlockResult::ok);

  out = run(std::string(SERVO_UNLOCK_RESPONSE_EXE) + " --key-file " + key_path + " --challenge " + hex +
                " --device-id 1 --cansend-node 3",
            status);
  EXPECT_EQ(status, 0);
  EXPECT_EQ(out.substr(0, 4), "683#");
  run(std::string(SERVO_UNLOCK_RESPONSE_EXE) + " --key-file /nonexistent --challenge " + hex +
          " --device-id 1 2>/dev/null",
      status);
  EXPECT_NE(status, 0);
  std::remove(key_path.c_str());
}
#endif
#endif

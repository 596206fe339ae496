// The key page: scripts/provision-key writes what app::read_provisioned_key reads (the host
// procedure of docs/security.md and the images' boot agree), and every damaged page gives no key.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "app/provisioned_key.hpp"
#include "security/device_key.hpp"

namespace {
using hddservo::app::kKeyPageBytes;

std::vector<std::uint8_t> provision(const std::string& key_line, const std::string& id) {
  // Per test: ctest runs the tests of this file in parallel processes.
  const std::string dir = ::testing::TempDir(), name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  const std::string key = dir + "/provision_" + name + ".key", out = dir + "/provision_" + name + ".bin";
  std::ofstream(key) << "# a drive\n" << key_line << "\n";
  const std::string cmd =
      std::string(HDDSERVO_SOURCE_DIR) + "/scripts/provision-key " + key + " " + id + " " + out + " > /dev/null";
  if (std::system(cmd.c_str()) != 0) return {};
  std::ifstream in(out, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(ProvisionedKey, TheHostScriptsPageIsWhatTheImageReads) {
  const auto page = provision("00112233445566778899aabbccddeeff", "0x2a");
  ASSERT_EQ(page.size(), 2048u);
  std::uint8_t head[kKeyPageBytes];
  for (std::size_t i = 0; i < kKeyPageBytes; ++i) head[i] = page[i];
  hddservo::app::ProvisionedKey k;
  ASSERT_TRUE(hddservo::app::read_provisioned_key(head, k));
  EXPECT_EQ(k.device_id, 42u);
  const auto expected = hddservo::security::parse_key_hex("00112233445566778899aabbccddeeff");
  ASSERT_TRUE(expected.has_value());
  EXPECT_EQ(k.key.bytes, expected->bytes);
  for (std::size_t i = kKeyPageBytes; i < page.size(); ++i) ASSERT_EQ(page[i], 0xFF) << i;
  // Any one damaged byte of the 40: no key (the drive stays locked).
  for (std::size_t i = 0; i < kKeyPageBytes; ++i) {
    std::uint8_t bad[kKeyPageBytes];
    for (std::size_t j = 0; j < kKeyPageBytes; ++j) bad[j] = head[j];
    bad[i] ^= 0x10;
    EXPECT_FALSE(hddservo::app::read_provisioned_key(bad, k)) << "byte " << i;
  }
  std::uint8_t erased[kKeyPageBytes], zero[kKeyPageBytes] = {};
  for (auto& b : erased) b = 0xFF;
  EXPECT_FALSE(hddservo::app::read_provisioned_key(erased, k)) << "not provisioned";
  EXPECT_FALSE(hddservo::app::read_provisioned_key(zero, k));
}

TEST(ProvisionedKey, TheScriptRefusesBadInputNamingIt) {
  EXPECT_TRUE(provision("0011", "1").empty());
  EXPECT_TRUE(provision("00112233445566778899aabbccddeeff", "-1").empty());
  EXPECT_TRUE(provision("00112233445566778899aabbccddeeff", "x").empty());
}

}  // namespace

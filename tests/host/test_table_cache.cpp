// servoctl's parameter-table cache (host/servoctl/table_cache.hpp): the host's hash of a table
// equals the drive's for the same table, a cached table comes back only when it is the drive's,
// and a broken or edited cache file is refused with a reason (then read afresh by servoctl).
#include "table_cache.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <unistd.h>

#include "params/param_table.hpp"
#include "hostlib/output_file.hpp"
#include "params/table_hash.hpp"

namespace {
using namespace servoctl;
namespace fs = std::filesystem;

// The table as DESCRIBE gives it for this firmware.
std::vector<ParamMeta> firmware_table() {
  std::vector<ParamMeta> t;
  for (const auto& p : hddservo::params::kParamTable)
    t.push_back({static_cast<std::uint8_t>(p.id), p.frac_bits, p.flags, std::string(p.name), std::string(p.unit),
                 p.min_raw, p.max_raw, p.default_raw});
  return t;
}

struct TableCache : ::testing::Test {
  fs::path dir = fs::temp_directory_path() / ("hddservo-table-cache-" + std::to_string(::getpid()));
  void SetUp() override { fs::remove_all(dir); }
  void TearDown() override { fs::remove_all(dir); }
  void write(std::uint32_t hash, const std::string& text) {
    fs::create_directories(table_cache_file(dir, hash).parent_path());
    std::ofstream(table_cache_file(dir, hash)) << text;
  }
  std::string read(std::uint32_t hash) {
    std::ifstream in(table_cache_file(dir, hash));
    return {std::istreambuf_iterator<char>(in), {}};
  }
};

TEST_F(TableCache, TheHostsHashOfTheDescribedTableIsTheDrivesHash) {
  EXPECT_EQ(describe_hash(firmware_table()), hddservo::params::kDescribeHash);
  // Every field DESCRIBE answers is in the hash.
  const auto base = firmware_table();
  auto changed = [&](auto edit) {
    auto t = base;
    edit(t[3]);
    return describe_hash(t) != hddservo::params::kDescribeHash;
  };
  EXPECT_TRUE(changed([](ParamMeta& p) { p.id ^= 1; }));
  EXPECT_TRUE(changed([](ParamMeta& p) { p.frac_bits = static_cast<std::int8_t>(p.frac_bits + 1); }));
  EXPECT_TRUE(changed([](ParamMeta& p) { p.flags ^= 0x80; }));
  EXPECT_TRUE(changed([](ParamMeta& p) { p.name += "x"; }));
  EXPECT_TRUE(changed([](ParamMeta& p) { p.unit += "x"; }));
  EXPECT_TRUE(changed([](ParamMeta& p) { p.min -= 1; }));
  EXPECT_TRUE(changed([](ParamMeta& p) { p.max += 1; }));
  EXPECT_TRUE(changed([](ParamMeta& p) { p.def ^= 1; }));
  auto shorter = base;
  shorter.pop_back();
  EXPECT_NE(describe_hash(shorter), hddservo::params::kDescribeHash);
}

TEST_F(TableCache, StoredTableComesBackForItsHashOnly) {
  const auto t = firmware_table();
  const std::uint32_t h = describe_hash(t);
  std::string why;
  EXPECT_FALSE(load_cached_table(dir, h, t.size(), why)) << "nothing cached yet";
  EXPECT_TRUE(why.empty()) << why;
  store_cached_table(dir, h, t);
  const auto back = load_cached_table(dir, h, t.size(), why);
  ASSERT_TRUE(back) << why;
  ASSERT_EQ(back->size(), t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_EQ((*back)[i].name, t[i].name);
    EXPECT_EQ((*back)[i].unit, t[i].unit);
    EXPECT_EQ((*back)[i].min, t[i].min);
    EXPECT_EQ((*back)[i].max, t[i].max);
    EXPECT_EQ((*back)[i].def, t[i].def);
    EXPECT_EQ((*back)[i].frac_bits, t[i].frac_bits);
  }
  EXPECT_FALSE(load_cached_table(dir, h ^ 1u, t.size(), why)) << "another firmware's hash: another file";
  EXPECT_FALSE(load_cached_table(dir, h, t.size() + 1, why));
  EXPECT_NE(why.find("parameters, the drive has"), std::string::npos) << why;
}

TEST_F(TableCache, BrokenOrEditedFilesAreRefusedWithAReason) {
  const auto t = firmware_table();
  const std::uint32_t h = describe_hash(t);
  std::string why;
  write(h, "{\"format\": 1, \"params\": [");
  EXPECT_FALSE(load_cached_table(dir, h, t.size(), why));
  EXPECT_NE(why.find(table_cache_file(dir, h).string()), std::string::npos) << "names the file: " << why;

  store_cached_table(dir, h, t);
  std::string text = read(h);
  const auto at = text.find("\"max\": ");
  ASSERT_NE(at, std::string::npos);
  text.insert(at + 7, "1");  // a limit edited by hand
  write(h, text);
  EXPECT_FALSE(load_cached_table(dir, h, t.size(), why));
  EXPECT_NE(why.find("hash to"), std::string::npos) << why;

  write(h, "{\"format\": 2, \"params\": []}");
  EXPECT_FALSE(load_cached_table(dir, h, t.size(), why));
  EXPECT_NE(why.find("format 2"), std::string::npos) << why;

  write(h, "{\"format\": 1, \"params\": [{\"id\": 1}]}");
  EXPECT_FALSE(load_cached_table(dir, h, t.size(), why));
  EXPECT_FALSE(why.empty());
}

TEST_F(TableCache, AFolderThatCannotBeMadeIsAnOutputError) {
  std::ofstream(dir.string()) << "a file where the folder should be";
  EXPECT_THROW(store_cached_table(dir, 1u, firmware_table()), hddservo::hostlib::OutputError);
  fs::remove(dir);
}

TEST_F(TableCache, FolderFromTheEnvironment) {
  ::setenv("HDDSERVO_CACHE_DIR", "/tmp/x-cache", 1);
  EXPECT_EQ(table_cache_dir(), fs::path("/tmp/x-cache"));
  ::unsetenv("HDDSERVO_CACHE_DIR");
  ::setenv("XDG_CACHE_HOME", "/tmp/xdg", 1);
  EXPECT_EQ(table_cache_dir(), fs::path("/tmp/xdg/hddservo"));
  ::unsetenv("XDG_CACHE_HOME");
  const char* home = std::getenv("HOME");
  if (home) {
    EXPECT_EQ(table_cache_dir(), fs::path(home) / ".cache" / "hddservo");
  }
}
}  // namespace

// The host tools' one CSV reader and one atomic writer (hostlib): what they accept, what they
// refuse (file and line named), and that an output file appears complete or not at all.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "hostlib/csv.hpp"
#include "hostlib/output_file.hpp"

namespace {
using namespace hddservo;
namespace fs = std::filesystem;

std::string csv_error(const std::string& text) {
  try {
    hostlib::parse_csv(text, "in.csv");
  } catch (const hostlib::CsvError& e) {
    return e.what();
  }
  return "";
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("host_files_" + std::to_string(::getpid()) + "_" +
                                               ::testing::UnitTest::GetInstance()->current_test_info()->name());
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
  bool only(const std::string& name) const {
    std::size_t n = 0;
    for (const auto& e : fs::directory_iterator(path)) n += e.path().filename() == name ? 1 : 100;
    return n == 1;
  }
};

std::string contents(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(CsvReader, TakesCommentsBlankLinesAndSignedNumbers) {
  const auto t = hostlib::parse_csv("# recorded\nt_s, u_V\n0,0.5\n\n1e-4, -1.25e-3\n2e-4,+2\n", "in.csv");
  ASSERT_EQ(t.values("u_V"), (std::vector<double>{0.5, -1.25e-3, 2.0}));
  EXPECT_EQ(t.line_numbers[1], 5u);
}

TEST(CsvReader, RefusesWithFileAndLine) {
  EXPECT_EQ(csv_error("u_V\n0.1\nabc\n"), "in.csv:3: column 'u_V': 'abc' is not a number");
  EXPECT_EQ(csv_error("u_V\n0.1\nnan\n"), "in.csv:3: column 'u_V': 'nan' is not finite");
  EXPECT_EQ(csv_error("t_s,u_V\n0,0.1\n1\n"), "in.csv:3: 1 fields, the header has 2");
  EXPECT_EQ(csv_error("t_s,u_V\n0,\n"), "in.csv:2: column 'u_V': '' is not a number");
  EXPECT_EQ(csv_error("u_V\n++1\n"), "in.csv:2: column 'u_V': '++1' is not a number");
  EXPECT_EQ(csv_error("a,a\n1,2\n"), "in.csv:1: column 'a' appears twice in the header");
  EXPECT_EQ(csv_error(""), "in.csv: empty file (no header row)");
  // A header without data is refused, not read as a run of 0 samples.
  EXPECT_EQ(csv_error("# nothing recorded\nadc_counts\n"), "in.csv: no data rows after the header (line 2)");
  const auto t = hostlib::parse_csv("u\n1\n", "in.csv");
  try {
    (void)t.values("u_V");
    FAIL();
  } catch (const hostlib::CsvError& e) {
    EXPECT_STREQ(e.what(), "in.csv:1: no column 'u_V' (columns: u)");
  }
}

TEST(OutputFile, AppearsCompleteAndLeavesNoTemporary) {
  TempDir dir;
  const auto target = dir.path / "run.csv";
  hostlib::write_file_atomically(target, "a\n1\n");
  EXPECT_EQ(contents(target), "a\n1\n");
  hostlib::write_file_atomically(target, "a\n2\n");  // replaces
  EXPECT_EQ(contents(target), "a\n2\n");
  EXPECT_TRUE(dir.only("run.csv"));
}

TEST(OutputFile, MissingDirectoryIsNamedWithTheReason) {
  TempDir dir;
  const auto target = dir.path / "no_such_dir" / "run.csv";
  try {
    hostlib::write_file_atomically(target, "x");
    FAIL();
  } catch (const hostlib::OutputError& e) {
    EXPECT_EQ(std::string(e.what()), target.string() + ": cannot write: directory '" +
                                         (dir.path / "no_such_dir").string() + "' does not exist");
  }
  EXPECT_THROW(hostlib::check_output_path(target), hostlib::OutputError);
  EXPECT_THROW(hostlib::write_file_atomically(dir.path, "x"), hostlib::OutputError);  // a directory
}

TEST(OutputFile, AFailedWriteKeepsTheOldFile) {
  TempDir dir;
  const auto target = dir.path / "keep.csv";
  hostlib::write_file_atomically(target, "previous\n");
  // The temporary file's name taken by a directory: the write fails (even for root).
  const auto blocker = dir.path / (".keep.csv.tmp-" + std::to_string(::getpid()));
  fs::create_directory(blocker);
  try {
    hostlib::write_file_atomically(target, "new\n");
    ADD_FAILURE() << "wrote through a blocked temporary file";
  } catch (const hostlib::OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("keep.csv: cannot write: Is a directory"), std::string::npos) << e.what();
  }
  fs::remove(blocker);
  EXPECT_EQ(contents(target), "previous\n");
  EXPECT_TRUE(dir.only("keep.csv"));
}

TEST(AtomicFile, NothingAppearsUntilCommitted) {
  TempDir dir;
  const auto target = dir.path / "atomic.csv";
  {
    hostlib::AtomicFile file(target);
    file.stream() << "half written\n";
  }  // abandoned
  EXPECT_FALSE(fs::exists(target));
  EXPECT_TRUE(fs::is_empty(dir.path));
  {
    hostlib::AtomicFile file(target);
    file.stream() << "complete " << 0.1 << "\n";
    EXPECT_FALSE(fs::exists(target));
    file.commit();
  }
  EXPECT_EQ(contents(target), "complete 0.1\n");
  {
    hostlib::AtomicFile png(dir.path / "plot.png");  // written by another program
    std::ofstream(png.temporary_path()) << "png";
    png.commit_external();
  }
  EXPECT_EQ(contents(dir.path / "plot.png"), "png");
}

}  // namespace

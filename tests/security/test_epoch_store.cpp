// host/unlock's epoch store and challenge start (issue 15): the file store makes its rename
// durable (the directory is fsync'ed), and a run without a persisted epoch and without entropy is
// refused instead of repeating the last run's challenges.
#if HDDSERVO_HAVE_UNLOCK_HOST
#include <dlfcn.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "session_fixture.hpp"
#include "unlock/epoch_store.hpp"

// fsync() of this executable, in front of libc's: records whether a directory was synced and can
// fail on request, then forwards to the real one.
namespace {
int g_directory_syncs = 0;
int g_file_syncs = 0;
bool g_fail_fsync = false;
}  // namespace

extern "C" int fsync(int fd) {
  using Fn = int (*)(int);
  static const Fn real = reinterpret_cast<Fn>(dlsym(RTLD_NEXT, "fsync"));
  struct stat st {};
  if (::fstat(fd, &st) == 0) (S_ISDIR(st.st_mode) ? g_directory_syncs : g_file_syncs) += 1;
  if (g_fail_fsync) {
    errno = EIO;
    return -1;
  }
  return real(fd);
}

namespace {
namespace fs = std::filesystem;
using hddservo::unlock::ChallengeStart;
using hddservo::unlock::FileEpochStore;
using hddservo::unlock::VolatileEpochStore;
using namespace sec_test;

struct TempDir {
  fs::path path;
  TempDir() {
    std::string templ = (fs::temp_directory_path() / "hddservo-epoch-XXXXXX").string();
    path = ::mkdtemp(templ.data());
  }
  ~TempDir() { fs::remove_all(path); }
};

TEST(EpochStore, StoreSyncsTheFileAndItsDirectory) {
  TempDir dir;
  FileEpochStore store((dir.path / "epoch").string());
  g_directory_syncs = g_file_syncs = 0;
  ASSERT_TRUE(store.store(41));
  EXPECT_EQ(g_file_syncs, 1);
  EXPECT_EQ(g_directory_syncs, 1);  // the rename is durable only with its directory
  std::uint32_t epoch = 0;
  ASSERT_TRUE(store.load(epoch));
  EXPECT_EQ(epoch, 41u);
}

TEST(EpochStore, AFailedSyncIsAFailedStoreAndKeepsTheOldEpoch) {
  TempDir dir;
  FileEpochStore store((dir.path / "epoch").string());
  ASSERT_TRUE(store.store(7));
  g_fail_fsync = true;
  const bool stored = store.store(8);
  g_fail_fsync = false;
  EXPECT_FALSE(stored);
  std::uint32_t epoch = 0;
  ASSERT_TRUE(store.load(epoch));
  EXPECT_EQ(epoch, 7u);
  EXPECT_FALSE(fs::exists(dir.path / "epoch.tmp"));  // nothing left behind
}

// Without a persisted epoch and without entropy, two runs would issue the same challenges.
TEST(EpochStore, NoPersistedEpochAndNoEntropyIsRefused) {
  {
    // What the refusal prevents: the same first challenge in two "runs".
    VolatileEpochStore a, b;
    sec::UnlockSession run1(test_key(), kDeviceId), run2(test_key(), kDeviceId);
    ASSERT_TRUE(run1.begin(a, 0));
    ASSERT_TRUE(run2.begin(b, 0));
    EXPECT_EQ(run1.request_challenge(0).challenge, run2.request_challenge(0).challenge);
  }
  VolatileEpochStore volatile_store;
  sec::UnlockSession session(test_key(), kDeviceId);
  EXPECT_EQ(hddservo::unlock::start_challenges(session, volatile_store, false, 0), ChallengeStart::no_entropy);
  EXPECT_FALSE(session.ready());
  EXPECT_EQ(hddservo::unlock::start_challenges(session, volatile_store, false, 0x1234), ChallengeStart::ok);
  EXPECT_TRUE(session.ready());

  TempDir dir;
  FileEpochStore file((dir.path / "epoch").string());
  sec::UnlockSession persisted(test_key(), kDeviceId);
  EXPECT_EQ(hddservo::unlock::start_challenges(persisted, file, true, 0),
            ChallengeStart::ok);  // the epoch separates runs
  FileEpochStore unwritable((dir.path / "missing-dir" / "epoch").string());
  sec::UnlockSession broken(test_key(), kDeviceId);
  EXPECT_EQ(hddservo::unlock::start_challenges(broken, unwritable, true, 5), ChallengeStart::store_failed);
}

}  // namespace
#endif

#include "unlock/epoch_store.hpp"

#include <fcntl.h>
#include <sys/random.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace hddservo::unlock {

bool FileEpochStore::load(std::uint32_t& epoch) {
  std::ifstream in(path_);
  if (!in) {
    if (errno == ENOENT) {
      epoch = 0;
      return true;
    }
    return false;
  }
  std::string text;
  std::getline(in, text);
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
  if (text.empty() || errno != 0 || *end != '\0' || v > UINT32_MAX) return false;
  epoch = static_cast<std::uint32_t>(v);
  return true;
}

namespace {

// The directory holding `path` ("." for a bare name): the entry a rename changes.
std::string directory_of(const std::string& path) {
  const auto slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

bool write_all_and_sync(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return ::fsync(fd) == 0;
}

bool sync_directory(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0;
  return ::close(fd) == 0 && ok;
}

}  // namespace

// The pattern of hostlib::write_file_atomically (which this layer may not use: layers.txt), kept
// errno-free for the NonceEpochStore interface: the new counter is durable only once the renamed
// entry is, so the directory is synced too; before that a power cut may bring back the old epoch
// and with it the challenges of a past run.
bool FileEpochStore::store(std::uint32_t epoch) {
  const std::string tmp = path_ + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) return false;
  const bool written = write_all_and_sync(fd, std::to_string(epoch) + "\n");
  if (::close(fd) != 0 || !written || std::rename(tmp.c_str(), path_.c_str()) != 0) {
    ::unlink(tmp.c_str());
    return false;
  }
  return sync_directory(directory_of(path_));
}

ChallengeStart start_challenges(security::UnlockSession& session, security::NonceEpochStore& store,
                                bool epoch_persisted, std::uint64_t entropy) {
  if (!epoch_persisted && entropy == 0) return ChallengeStart::no_entropy;
  return session.begin(store, entropy) ? ChallengeStart::ok : ChallengeStart::store_failed;
}

std::uint64_t boot_entropy() {
  // Never block: right after boot (a fresh VM) the pool may not be initialised yet, and a drive
  // that waits for it misses its start-up. The entropy only separates the challenges of
  // different runs; within a run the counter alone guarantees uniqueness.
  std::uint64_t v = 0;
  if (::getrandom(&v, sizeof v, GRND_NONBLOCK) == static_cast<ssize_t>(sizeof v)) return v;
  constexpr unsigned kInsecure = 0x0004;  // GRND_INSECURE (Linux 5.6+): never blocks; EINVAL before
  if (::getrandom(&v, sizeof v, kInsecure) == static_cast<ssize_t>(sizeof v)) return v;
  return 0;
}

}  // namespace hddservo::unlock

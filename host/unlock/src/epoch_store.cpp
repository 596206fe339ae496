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

bool FileEpochStore::store(std::uint32_t epoch) {
  const std::string tmp = path_ + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) return false;
  const std::string text = std::to_string(epoch) + "\n";
  const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()) && ::fsync(fd) == 0;
  if (::close(fd) != 0 || !ok) return false;
  return std::rename(tmp.c_str(), path_.c_str()) == 0;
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

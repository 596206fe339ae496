#include "hostlib/output_file.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <unistd.h>

namespace hddservo::hostlib {
namespace {

std::filesystem::path directory_of(const std::filesystem::path& target) {
  return target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
}

[[noreturn]] void fail(const std::filesystem::path& target, const std::string& why) {
  throw OutputError(fmt::format("{}: cannot write: {}", target.string(), why));
}

std::string errno_text() { return std::strerror(errno); }

void check_directory(const std::filesystem::path& target) {
  if (target.empty() || target.filename().empty()) fail(target, "not a file name");
  const auto dir = directory_of(target);
  std::error_code ec;
  const auto status = std::filesystem::status(dir, ec);
  if (!std::filesystem::exists(status)) fail(target, fmt::format("directory '{}' does not exist", dir.string()));
  if (!std::filesystem::is_directory(status)) fail(target, fmt::format("'{}' is not a directory", dir.string()));
  if (std::filesystem::is_directory(target)) fail(target, "it is a directory");
}

std::filesystem::path temporary_for(const std::filesystem::path& target) {
  return directory_of(target) / fmt::format(".{}.tmp-{}", target.filename().string(), ::getpid());
}

void fsync_path(const std::filesystem::path& path, int flags, const std::filesystem::path& target, const char* what) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) fail(target, fmt::format("{}: {}", what, errno_text()));
  const bool ok = ::fsync(fd) == 0;
  const std::string why = ok ? "" : errno_text();
  ::close(fd);
  if (!ok) fail(target, fmt::format("{}: fsync: {}", what, why));
}

void write_all(const std::filesystem::path& tmp, const std::string& text, const std::filesystem::path& target) {
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(target, errno_text());
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const std::string why = errno_text();
      ::close(fd);
      fail(target, why);
    }
    done += static_cast<std::size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  const std::string why = synced ? "" : errno_text();
  if (::close(fd) != 0 && synced) fail(target, errno_text());
  if (!synced) fail(target, fmt::format("fsync: {}", why));
}

// The temporary file is complete and synced: rename it into place and sync the directory.
void put_in_place(const std::filesystem::path& tmp, const std::filesystem::path& target) {
  if (::rename(tmp.c_str(), target.c_str()) != 0)
    fail(target, fmt::format("rename from {}: {}", tmp.string(), errno_text()));
  fsync_path(directory_of(target), O_RDONLY | O_DIRECTORY, target, "its directory");
}

}  // namespace

void check_output_path(const std::filesystem::path& path) { check_directory(path); }

void write_file_atomically(const std::filesystem::path& path, const std::string& text) {
  check_directory(path);
  const auto tmp = temporary_for(path);
  try {
    write_all(tmp, text, path);
    put_in_place(tmp, path);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
}

AtomicFile::AtomicFile(std::filesystem::path target) : target_(std::move(target)) {
  check_directory(target_);
  temporary_ = temporary_for(target_);
  buffer_.precision(12);
}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  std::error_code ignored;
  std::filesystem::remove(temporary_, ignored);
}

void AtomicFile::commit() {
  write_all(temporary_, buffer_.str(), target_);
  put_in_place(temporary_, target_);
  committed_ = true;
}

void AtomicFile::commit_external() {
  if (!std::filesystem::exists(temporary_)) fail(target_, fmt::format("{} was not written", temporary_.string()));
  fsync_path(temporary_, O_RDONLY, target_, "the temporary file");
  put_in_place(temporary_, target_);
  committed_ = true;
}

}  // namespace hddservo::hostlib

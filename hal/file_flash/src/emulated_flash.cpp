#include "file_flash/emulated_flash.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <utility>

namespace hddservo::hal {

std::string_view to_string(CutModel m) {
  switch (m) {
    case CutModel::not_started:
      return "not_started";
    case CutModel::completed:
      return "completed";
    case CutModel::half_low:
      return "half_low";
    case CutModel::half_high:
      return "half_high";
    case CutModel::partial_bits:
      return "partial_bits";
    case CutModel::garbage:
      return "garbage";
  }
  return "?";
}

EmulatedFlash::EmulatedFlash(std::uint32_t page_size, std::uint32_t page_count)
    : page_size_(page_size), page_count_(page_count) {
  if (page_size == 0 || page_size % kWordBytes != 0)
    throw std::invalid_argument("EmulatedFlash: page size must be a non-zero multiple of 8");
  const std::size_t bytes = static_cast<std::size_t>(page_size) * page_count;
  mem_.assign(bytes, 0xFF);
  programmed_.assign(bytes / kWordBytes, false);
  ecc_bad_.assign(bytes / kWordBytes, false);
}

EmulatedFlash EmulatedFlash::open_file(const std::string& path, std::uint32_t page_size, std::uint32_t page_count,
                                       FileFlashOptions options) {
  EmulatedFlash f(page_size, page_count);
  f.options_ = options;
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("EmulatedFlash: cannot open " + path + ": " + std::strerror(errno));
  f.fd_ = fd;  // closed by f's destructor from here on
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw std::runtime_error("EmulatedFlash: fstat " + path + ": " + std::strerror(errno));
  const auto bytes = static_cast<off_t>(f.mem_.size());
  if (st.st_size == 0) {
    if (!f.write_through(0, f.mem_.size()) || !f.sync())  // a new flash: erased
      throw std::runtime_error("EmulatedFlash: cannot initialise " + path + ": " + std::strerror(f.last_file_errno_));
  } else if (st.st_size != bytes) {
    throw std::runtime_error("EmulatedFlash: " + path + " has " + std::to_string(st.st_size) + " bytes, expected " +
                             std::to_string(bytes));
  } else {
    std::size_t done = 0;
    while (done < f.mem_.size()) {
      const ssize_t got = ::pread(fd, f.mem_.data() + done, f.mem_.size() - done, static_cast<off_t>(done));
      if (got <= 0) throw std::runtime_error("EmulatedFlash: read " + path + " failed");
      done += static_cast<std::size_t>(got);
    }
    for (std::size_t w = 0; w < f.programmed_.size(); ++w) f.programmed_[w] = f.get_word(w) != kErasedWord;
  }
  return f;
}

EmulatedFlash::EmulatedFlash(EmulatedFlash&& other) noexcept { *this = std::move(other); }

EmulatedFlash& EmulatedFlash::operator=(EmulatedFlash&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    page_size_ = other.page_size_;
    page_count_ = other.page_count_;
    mem_ = std::move(other.mem_);
    programmed_ = std::move(other.programmed_);
    ecc_bad_ = std::move(other.ecc_bad_);
    ecc_ = other.ecc_;
    fd_ = std::exchange(other.fd_, -1);
    options_ = other.options_;
    armed_ = other.armed_;
    powered_ = other.powered_;
    cut_happened_ = other.cut_happened_;
    cut_step_ = other.cut_step_;
    model_ = other.model_;
    rng_ = other.rng_;
    steps_ = other.steps_;
    erases_ = other.erases_;
    programs_ = other.programs_;
    injected_errno_ = other.injected_errno_;
    last_file_errno_ = other.last_file_errno_;
    file_errors_ = other.file_errors_;
  }
  return *this;
}

EmulatedFlash::~EmulatedFlash() {
  if (fd_ >= 0) ::close(fd_);
}

void EmulatedFlash::cut_power_at(std::uint64_t steps_from_now, CutModel model, std::uint64_t seed) {
  armed_ = true;
  cut_step_ = steps_ + steps_from_now;
  model_ = model;
  rng_ = seed == 0 ? 0x9E3779B97F4A7C15u : seed;
}

void EmulatedFlash::power_on() {
  powered_ = true;
  armed_ = false;
}

bool EmulatedFlash::begin_step() {
  const bool cut = armed_ && steps_ == cut_step_;
  ++steps_;
  if (cut) {
    armed_ = false;
    powered_ = false;
    cut_happened_ = true;
  }
  return !cut;
}

std::uint64_t EmulatedFlash::next_random() {  // xorshift64
  rng_ ^= rng_ << 13;
  rng_ ^= rng_ >> 7;
  rng_ ^= rng_ << 17;
  return rng_;
}

std::uint64_t EmulatedFlash::get_word(std::size_t w) const {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < kWordBytes; ++i) v |= static_cast<std::uint64_t>(mem_[w * kWordBytes + i]) << (8 * i);
  return v;
}

void EmulatedFlash::put_word(std::size_t w, std::uint64_t v) {
  for (std::size_t i = 0; i < kWordBytes; ++i) mem_[w * kWordBytes + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

bool EmulatedFlash::write_through(std::size_t offset, std::size_t n) {
  if (fd_ < 0) return true;
  if (injected_errno_ != 0) {
    last_file_errno_ = injected_errno_;
    return false;
  }
  std::size_t done = 0;
  while (done < n) {
    const ssize_t put = ::pwrite(fd_, mem_.data() + offset + done, n - done, static_cast<off_t>(offset + done));
    if (put < 0 && errno == EINTR) continue;
    if (put <= 0) {
      last_file_errno_ = put < 0 ? errno : EIO;
      return false;
    }
    done += static_cast<std::size_t>(put);
  }
  return true;
}

bool EmulatedFlash::sync() {
  if (fd_ < 0 || !options_.fsync_each_operation) return true;
  if (injected_errno_ != 0) {
    last_file_errno_ = injected_errno_;
    return false;
  }
  if (::fsync(fd_) == 0) return true;
  last_file_errno_ = errno;
  return false;
}

struct EmulatedFlash::Undo {
  std::vector<std::uint8_t> bytes;
  std::vector<bool> programmed, ecc_bad;
  std::uint64_t erases = 0, programs = 0;
};

EmulatedFlash::Undo EmulatedFlash::save_words(std::size_t first_word, std::size_t words) const {
  Undo u;
  if (fd_ < 0) return u;  // RAM only: no file, nothing can fail
  const auto b = mem_.begin() + static_cast<std::ptrdiff_t>(first_word * kWordBytes);
  u.bytes.assign(b, b + static_cast<std::ptrdiff_t>(words * kWordBytes));
  const auto w = static_cast<std::ptrdiff_t>(first_word), n = static_cast<std::ptrdiff_t>(words);
  u.programmed.assign(programmed_.begin() + w, programmed_.begin() + w + n);
  u.ecc_bad.assign(ecc_bad_.begin() + w, ecc_bad_.begin() + w + n);
  u.erases = erases_;
  u.programs = programs_;
  return u;
}

FlashStatus EmulatedFlash::persist(const Undo& undo, std::size_t first_word, std::size_t words, FlashStatus status) {
  if (words == 0 || (write_through(first_word * kWordBytes, words * kWordBytes) && sync())) return status;
  ++file_errors_;
  const int err = last_file_errno_;
  std::copy(undo.bytes.begin(), undo.bytes.end(), mem_.begin() + static_cast<std::ptrdiff_t>(first_word * kWordBytes));
  for (std::size_t i = 0; i < words; ++i) {
    programmed_[first_word + i] = undo.programmed[i];
    ecc_bad_[first_word + i] = undo.ecc_bad[i];
  }
  erases_ = undo.erases;
  programs_ = undo.programs;
  if (injected_errno_ == 0)
    (void)(write_through(first_word * kWordBytes, words * kWordBytes) && sync());  // best effort
  last_file_errno_ = err;
  return status == FlashStatus::power_lost ? status : FlashStatus::hardware_error;
}

FlashStatus EmulatedFlash::erase(std::uint32_t page) {
  if (!powered_) return FlashStatus::power_lost;
  if (page >= page_count_) return FlashStatus::out_of_range;
  const std::size_t words = page_size_ / kWordBytes;
  const std::size_t first = static_cast<std::size_t>(page) * words;
  const Undo undo = save_words(first, words);
  const bool ok = begin_step();
  auto erase_words = [&](std::size_t from, std::size_t to) {
    for (std::size_t w = first + from; w < first + to; ++w) {
      put_word(w, kErasedWord);
      programmed_[w] = false;
      ecc_bad_[w] = false;
    }
  };
  if (ok || model_ == CutModel::completed) {
    erase_words(0, words);
    ++erases_;
  } else {
    switch (model_) {
      case CutModel::not_started:
      case CutModel::completed:
        break;
      case CutModel::half_low:
        erase_words(0, words / 2);
        break;
      case CutModel::half_high:
        erase_words(words / 2, words);
        break;
      case CutModel::partial_bits:
      case CutModel::garbage:
        for (std::size_t w = first; w < first + words; ++w) {
          const std::uint64_t v = model_ == CutModel::garbage ? next_random() : (get_word(w) | next_random());
          put_word(w, v);
          programmed_[w] = v != kErasedWord;
          ecc_bad_[w] = true;
        }
        break;
    }
  }
  return persist(undo, first, words, ok ? FlashStatus::ok : FlashStatus::power_lost);
}

FlashStatus EmulatedFlash::program(std::uint32_t offset, const std::uint64_t* words, std::size_t n) {
  if (!powered_) return FlashStatus::power_lost;
  if (offset % kWordBytes != 0) return FlashStatus::unaligned;
  if (offset > mem_.size() || n > (mem_.size() - offset) / kWordBytes) return FlashStatus::out_of_range;
  const std::size_t first = offset / kWordBytes;
  const Undo undo = save_words(first, n);
  FlashStatus status = FlashStatus::ok;
  std::size_t i = 0;
  for (; i < n; ++i) {
    const std::size_t w = first + i;
    if (programmed_[w] || get_word(w) != kErasedWord) {
      status = FlashStatus::not_erased;
      break;
    }
    if (begin_step()) {
      put_word(w, words[i]);
      programmed_[w] = true;
      ++programs_;
      continue;
    }
    const std::uint64_t old = get_word(w);
    const std::uint64_t want = words[i];
    std::uint64_t v = old;
    switch (model_) {
      case CutModel::not_started:
        break;
      case CutModel::completed:
        v = want;
        ++programs_;
        break;
      case CutModel::half_low:
        v = old & (want | 0xFFFFFFFF00000000u);
        break;
      case CutModel::half_high:
        v = old & (want | 0x00000000FFFFFFFFu);
        break;
      case CutModel::partial_bits:
        v = old & (want | next_random());
        break;
      case CutModel::garbage:
        v = next_random();
        break;
    }
    put_word(w, v);
    if (model_ != CutModel::not_started) programmed_[w] = true;
    if (model_ != CutModel::not_started && model_ != CutModel::completed) ecc_bad_[w] = true;
    status = FlashStatus::power_lost;
    ++i;  // this word was touched
    break;
  }
  return persist(undo, first, i, status);
}

FlashStatus EmulatedFlash::read(std::uint32_t offset, std::uint64_t* out, std::size_t n) const {
  if (!powered_) return FlashStatus::power_lost;
  if (offset % kWordBytes != 0) return FlashStatus::unaligned;
  if (offset > mem_.size() || n > (mem_.size() - offset) / kWordBytes) return FlashStatus::out_of_range;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t w = offset / kWordBytes + i;
    if (ecc_ && ecc_bad_[w]) return FlashStatus::hardware_error;  // ECCD
    out[i] = get_word(w);
  }
  return FlashStatus::ok;
}

void EmulatedFlash::corrupt(std::uint32_t offset, std::uint8_t xor_mask) {
  if (offset >= mem_.size()) throw std::out_of_range("EmulatedFlash::corrupt: offset outside the flash");
  mem_[offset] = static_cast<std::uint8_t>(mem_[offset] ^ xor_mask);
  programmed_[offset / kWordBytes] = true;
  if (!write_through(offset, 1) || !sync())
    throw std::runtime_error(std::string("EmulatedFlash::corrupt: file write failed: ") +
                             std::strerror(last_file_errno_));
}

}  // namespace hddservo::hal

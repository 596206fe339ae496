// The challenge generator's boot counter on Linux (security::NonceEpochStore): a small text file
// written with write + fsync + rename + fsync of its directory before the first challenge of a
// run, or, without a file, a store that always reads 0 (then getrandom() entropy alone keeps
// challenges of different runs apart, and start_challenges() refuses to run without it;
// docs/security.md, "Why a replay fails").
#pragma once

#include <cstdint>
#include <string>

#include "security/unlock.hpp"

namespace hddservo::unlock {

class FileEpochStore final : public security::NonceEpochStore {
 public:
  explicit FileEpochStore(std::string path) : path_(std::move(path)) {}
  // A missing file reads as 0; an unreadable or malformed one fails (the drive then stays locked).
  bool load(std::uint32_t& epoch) override;
  bool store(std::uint32_t epoch) override;  // durable when it returns true
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

class VolatileEpochStore final : public security::NonceEpochStore {
 public:
  bool load(std::uint32_t& epoch) override {
    epoch = 0;
    return true;
  }
  bool store(std::uint32_t) override { return true; }
};

// 64 bits from getrandom(); 0 if the kernel has none to give.
std::uint64_t boot_entropy();

// UnlockSession::begin() with the one rule the firmware cannot check: a store that does not
// persist (epoch_persisted false: VolatileEpochStore) reads the same epoch every run, so the
// boot entropy is all that keeps two runs' challenges apart; without entropy (0) they would
// repeat after every restart and a recorded response would unlock the drive again.
enum class ChallengeStart : std::uint8_t {
  ok,
  store_failed,  // the epoch could not be read or persisted: the session stays not-ready
  no_entropy,    // no persisted epoch and no entropy: refused, begin() not called
};
ChallengeStart start_challenges(security::UnlockSession& session, security::NonceEpochStore& store,
                                bool epoch_persisted, std::uint64_t entropy);

}  // namespace hddservo::unlock

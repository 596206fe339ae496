#include "write_lock.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "security/ct.hpp"
#include "security/device_key.hpp"
#include "unlock/unlock_host.hpp"

namespace servo_fw {
using namespace hddservo;

std::unique_ptr<WriteLock> make_write_lock(const Options& o) {
  if (o.no_write_lock) {
    fmt::print(stderr, "servo-fw: WARNING: --no-write-lock: parameter writes are open to anyone on {}\n", o.bus);
    return nullptr;
  }
  security::DeviceKey key = security::build_time_key();
  std::string key_source = "the build-time key";
  if (!o.key_file.empty()) {
    std::string error;
    const auto k = unlock::read_key_file(o.key_file, &error);
    if (!k) throw std::invalid_argument(fmt::format("--key-file: {}", error));
    key = *k;
    key_source = "key file " + o.key_file;
  }
  // The development key is published: a drive using it is open to anyone who reads the source.
  const security::DeviceKey development = *security::parse_key_hex(security::kDevelopmentKeyHex);
  const bool is_development = security::ct_equal(key.bytes.data(), development.bytes.data(), security::kDeviceKeyBytes);
  if (is_development && !o.dev_key)
    throw std::invalid_argument(fmt::format(
        "{} is the published development key (anyone can unlock the drive with it): give --key-file with the drive's "
        "own key, or --dev-key on a bench",
        o.key_file.empty() ? std::string("the build-time key") : o.key_file));
  if (is_development) key_source = "the DEVELOPMENT key (published, not secret; --dev-key)";
  security::UnlockConfig config;
  config.inactivity_timeout_ms = static_cast<std::uint32_t>(o.unlock_timeout_s * 1000.0);
  const auto id = o.device_id >= 0 ? static_cast<std::uint32_t>(o.device_id) : static_cast<std::uint32_t>(o.node);
  auto lock = std::make_unique<WriteLock>();
  lock->development_key = is_development;
  lock->session = std::make_unique<security::UnlockSession>(key, id, config);
  if (!o.epoch_file.empty()) lock->file_epochs = std::make_unique<unlock::FileEpochStore>(o.epoch_file);
  security::NonceEpochStore& epochs =
      lock->file_epochs ? static_cast<security::NonceEpochStore&>(*lock->file_epochs) : lock->volatile_epochs;
  switch (unlock::start_challenges(*lock->session, epochs, lock->file_epochs != nullptr, unlock::boot_entropy())) {
    case unlock::ChallengeStart::ok:
      break;
    case unlock::ChallengeStart::store_failed:
      fmt::print(stderr, "servo-fw: {}: cannot read or persist the challenge counter: the drive stays locked\n",
                 o.epoch_file);
      break;
    case unlock::ChallengeStart::no_entropy:
      throw std::invalid_argument(
          "the kernel gave no entropy (getrandom) and there is no --epoch-file: the unlock challenges would repeat "
          "after every restart; give --epoch-file FILE (a persisted boot counter)");
  }
  fmt::print(stderr, "servo-fw: write lock on (device id {}, {}, unlock ends after {:.1f} s idle)\n", id, key_source,
             o.unlock_timeout_s);
  return lock;
}

}  // namespace servo_fw

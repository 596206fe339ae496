// Write protection of a drive over CAN: a challenge-response unlock with the per-device key.
//
//   host                                   drive (UnlockSession)
//   CHALLENGE_REQUEST(purpose)  -------->  request_challenge(now): a fresh 64-bit nonce C
//                               <--------  CHALLENGE(C)
//   R = SipHash-2-4(key, "HDDSUNLK" || C || device_id || purpose)
//   UNLOCK_RESPONSE(R)          -------->  submit_response(now, R): constant-time compare;
//                               <--------  ack (ok / reason)      C is consumed either way
//   parameter writes, commits, mode changes: the parameter service calls authorize_write(now),
//   which answers ok while unlocked and restarts the inactivity timer, locked otherwise.
//
// Rules (docs/security.md explains each):
//  - one challenge outstanding at a time; it is single-use (any answer consumes it; a new
//    request replaces it) and expires after challenge_lifetime_ms. A recorded response cannot
//    be replayed: its challenge never comes back.
//  - challenges never repeat: C = P_k(epoch || seq), a keyed 64-bit permutation (4-round
//    Feistel over SipHash) of a counter. epoch is a persisted boot counter (NonceEpochStore,
//    incremented and written before the first challenge of a boot), seq counts challenges
//    within the boot. k is derived from the device key and id (device-unique) and optionally
//    per-boot entropy from a hardware RNG (begin()'s boot_entropy). Outsiders cannot predict C.
//  - the unlock lasts until inactivity_timeout_ms pass without an authorized command, or lock().
//  - after max_failures consecutive wrong responses no challenge is issued for backoff_ms; each
//    further failure doubles that, up to backoff_max_ms. A success clears the count. With a
//    FailureCountStore attached the count is persisted before each response is checked, so a
//    reset (or a power cut mid-check) never clears it: the back-off resumes after the boot.
//  - time is the caller's monotonic millisecond counter (64-bit: no wrap). A clock that goes
//    backwards counts as "long ago": the unlock and the challenge expire (fail closed).
//
// Target-independent: no heap, no exceptions, no floating point; the MAC is compared in constant
// time. Not thread-safe: call from the one context that serves the CAN requests.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "params/param_table.hpp"
#include "security/device_key.hpp"
#include "security/siphash.hpp"

namespace hddservo::security {

inline constexpr std::size_t kChallengeBytes = 8;
inline constexpr std::size_t kTagBytes = 8;
using Challenge = std::array<std::uint8_t, kChallengeBytes>;  // as carried in the CHALLENGE frame
using Tag = std::array<std::uint8_t, kTagBytes>;              // as carried in UNLOCK_RESPONSE

// What an unlock grants. One purpose today; the byte is in the MAC so that a response for one
// purpose can never be used for another added later.
enum class Purpose : std::uint8_t {
  configure = 1,  // parameter writes, commits and mode changes
};
constexpr bool valid_purpose(std::uint8_t p) { return p == static_cast<std::uint8_t>(Purpose::configure); }

// Domain separation: the unlock MAC and the challenge generator use the same key for different
// messages; distinct 8-byte labels keep the two from ever colliding.
inline constexpr std::array<std::uint8_t, 8> kUnlockLabel = {'H', 'D', 'D', 'S', 'U', 'N', 'L', 'K'};
inline constexpr std::array<std::uint8_t, 8> kNonceLabel = {'H', 'D', 'D', 'S', 'N', 'O', 'N', 'C'};

// label(8) || challenge(8) || device_id(4, little-endian) || purpose(1)
inline constexpr std::size_t kUnlockMessageBytes = 21;
using UnlockMessage = std::array<std::uint8_t, kUnlockMessageBytes>;

constexpr UnlockMessage unlock_message(const Challenge& challenge, std::uint32_t device_id, Purpose purpose) {
  UnlockMessage m{};
  for (std::size_t i = 0; i < 8; ++i) m[i] = kUnlockLabel[i];
  for (std::size_t i = 0; i < kChallengeBytes; ++i) m[8 + i] = challenge[i];
  for (std::size_t i = 0; i < 4; ++i) m[16 + i] = static_cast<std::uint8_t>(device_id >> (8u * i));
  m[20] = static_cast<std::uint8_t>(purpose);
  return m;
}

// The answer to a challenge: what the host computes (host/unlock) and the drive expects.
constexpr Tag unlock_response(const DeviceKey& key, const Challenge& challenge, std::uint32_t device_id,
                              Purpose purpose) {
  const UnlockMessage m = unlock_message(challenge, device_id, purpose);
  Tag tag{};
  siphash24(sip_key(key.bytes.data()), m.data(), m.size(), tag.data());
  return tag;
}

// Hook: the persisted epoch (boot) counter behind the challenge generator. On an MCU a word in
// flash/EEPROM written with wear levelling; on Linux a file (or getrandom() as boot_entropy when
// there is no storage, see docs/security.md).
class NonceEpochStore {
 public:
  // The last stored epoch (0 when nothing was ever stored). false: storage unreadable.
  [[nodiscard]] virtual bool load(std::uint32_t& epoch) = 0;
  // true only once the value is durable (it will be what load() returns after a reset).
  [[nodiscard]] virtual bool store(std::uint32_t epoch) = 0;

 protected:
  ~NonceEpochStore() = default;
};

// The 64-bit keyed permutation behind the challenges: 4 Feistel rounds on 32-bit halves, round
// function = the low 32 bits of SipHash-2-4(nonce key, label || round || half). A permutation of
// a never-repeating counter never repeats; without the key its output cannot be predicted.
class ChallengeGenerator {
 public:
  // nonce key = SipHash(device key, "HDDSNONC" || device_id || boot_entropy || 0 / 1).
  void reset(const DeviceKey& key, std::uint32_t device_id, std::uint64_t boot_entropy);
  Challenge permute(std::uint64_t counter) const;

 private:
  SipKey nonce_key_{};
};

// Hook: the persisted count of consecutive wrong responses (the brute-force back-off survives a
// restart). On an MCU a record in flash next to the epoch (app/flash_lock_store.hpp).
class FailureCountStore {
 public:
  // The stored count (0 when nothing was ever stored). false: storage unreadable.
  [[nodiscard]] virtual bool load(std::uint8_t& failures) = 0;
  // true only once the value is durable.
  [[nodiscard]] virtual bool store(std::uint8_t failures) = 0;

 protected:
  ~FailureCountStore() = default;
};

struct UnlockConfig {
  std::uint32_t inactivity_timeout_ms = 30'000;  // unlock ends after this long without an authorized command
  std::uint32_t challenge_lifetime_ms = 5'000;   // a challenge must be answered within this
  std::uint8_t max_failures = 3;                 // consecutive wrong responses before the back-off
  std::uint32_t backoff_ms = 10'000;             // first back-off; doubles per further failure
  std::uint32_t backoff_max_ms = 300'000;
};

// Outcome of a challenge request or a response; docs/security.md lists the wire codes.
enum class [[nodiscard]] UnlockResult : std::uint8_t{
    ok = 0,
    not_ready = 1,          // begin() not called or failed: the epoch counter is not persisted
    backing_off = 2,        // too many failures: no challenge until retry_after_ms() is 0
    bad_purpose = 3,        // unknown purpose byte
    no_challenge = 4,       // nothing outstanding: never asked, already answered, or replaced
    challenge_expired = 5,  // answered after challenge_lifetime_ms
    wrong_response = 6,     // the MAC does not match (counted towards the back-off)
    exhausted = 7,          // counter space used up and a new epoch could not be persisted
};

// The parameter protocol's status for an unlock outcome (the detail travels beside it).
constexpr params::ParamStatus to_param_status(UnlockResult r) {
  switch (r) {
    case UnlockResult::ok:
      return params::ParamStatus::ok;
    case UnlockResult::bad_purpose:
      return params::ParamStatus::malformed;
    case UnlockResult::not_ready:
    case UnlockResult::backing_off:
    case UnlockResult::exhausted:
      return params::ParamStatus::wrong_state;
    case UnlockResult::no_challenge:
    case UnlockResult::challenge_expired:
    case UnlockResult::wrong_response:
      return params::ParamStatus::locked;
  }
  return params::ParamStatus::locked;
}

struct [[nodiscard]] ChallengeReply {
  UnlockResult result = UnlockResult::not_ready;
  Challenge challenge{};  // valid only when result == ok
};

class UnlockSession {
 public:
  UnlockSession(const DeviceKey& key, std::uint32_t device_id, const UnlockConfig& config = {});
  ~UnlockSession();
  UnlockSession(const UnlockSession&) = delete;
  UnlockSession& operator=(const UnlockSession&) = delete;

  // Once per boot, before the first challenge: reads the epoch, writes epoch + 1 and uses it.
  // boot_entropy (a hardware RNG, getrandom) is mixed into the challenge key; 0 when there is
  // none. false: storage failed; the session then refuses challenges (the drive stays locked).
  [[nodiscard]] bool begin(NonceEpochStore& store, std::uint64_t boot_entropy = 0);

  // Persist the failure count in `store` from now on, starting from the count it holds (a
  // back-off that was running resumes for its full length from now_ms). false: unreadable; the
  // session then refuses challenges (fail closed).
  [[nodiscard]] bool attach_failure_store(FailureCountStore& store, std::uint64_t now_ms);

  // A new challenge, replacing any outstanding one. Refused while backing off.
  ChallengeReply request_challenge(std::uint64_t now_ms, std::uint8_t purpose);
  ChallengeReply request_challenge(std::uint64_t now_ms, Purpose purpose = Purpose::configure) {
    return request_challenge(now_ms, static_cast<std::uint8_t>(purpose));
  }

  // The host's answer to the outstanding challenge. ok: unlocked for inactivity_timeout_ms.
  // A wrong answer leaves an existing unlock as it is (it only counts as a failure).
  UnlockResult submit_response(std::uint64_t now_ms, const Tag& response);

  // The gate for parameter writes, commits and mode changes: ok while unlocked (and the
  // inactivity timer restarts), locked otherwise. Never changes anything else.
  params::ParamStatus authorize_write(std::uint64_t now_ms);

  // Ends the unlock and drops any outstanding challenge (LOCK command, or the application on a
  // fault or when the host goes silent).
  void lock();

  // Observers for the status reply and the heartbeat; none of them refreshes the timer.
  bool unlocked(std::uint64_t now_ms) const;
  std::uint64_t unlock_remaining_ms(std::uint64_t now_ms) const;  // 0 when locked
  std::uint64_t retry_after_ms(std::uint64_t now_ms) const;       // 0 when challenges are accepted
  std::uint8_t consecutive_failures() const { return failures_; }
  bool ready() const { return ready_; }
  std::uint32_t epoch() const { return epoch_; }
  std::uint32_t device_id() const { return device_id_; }
  const UnlockConfig& config() const { return config_; }

 private:
  static std::uint64_t elapsed(std::uint64_t now_ms, std::uint64_t since_ms);
  std::uint64_t backoff_for(std::uint8_t failures) const;

  DeviceKey key_;
  std::uint32_t device_id_;
  UnlockConfig config_;
  ChallengeGenerator generator_{};
  NonceEpochStore* store_ = nullptr;
  FailureCountStore* failure_store_ = nullptr;
  std::uint8_t stored_failures_ = 0;  // what failure_store_ holds
  bool ready_ = false;
  std::uint32_t epoch_ = 0;
  std::uint32_t seq_ = 0;  // challenges issued in this epoch

  bool pending_ = false;
  Challenge pending_challenge_{};
  Purpose pending_purpose_ = Purpose::configure;
  std::uint64_t pending_since_ms_ = 0;

  bool unlocked_ = false;
  std::uint64_t last_activity_ms_ = 0;

  std::uint8_t failures_ = 0;
  bool backing_off_ = false;
  std::uint64_t backoff_until_ms_ = 0;
};

}  // namespace hddservo::security

#include "security/unlock.hpp"

#include "security/ct.hpp"

namespace hddservo::security {

void ChallengeGenerator::reset(const DeviceKey& key, std::uint32_t device_id, std::uint64_t boot_entropy) {
  // label(8) || device_id(4) || boot_entropy(8) || half(1)
  std::array<std::uint8_t, 21> m{};
  for (std::size_t i = 0; i < 8; ++i) m[i] = kNonceLabel[i];
  for (std::size_t i = 0; i < 4; ++i) m[8 + i] = static_cast<std::uint8_t>(device_id >> (8u * i));
  store_le64(m.data() + 12, boot_entropy);
  const SipKey k = sip_key(key.bytes.data());
  m[20] = 0;
  nonce_key_.k0 = siphash24(k, m.data(), m.size());
  m[20] = 1;
  nonce_key_.k1 = siphash24(k, m.data(), m.size());
  secure_zero(m.data(), m.size());
}

Challenge ChallengeGenerator::permute(std::uint64_t counter) const {
  std::uint32_t left = static_cast<std::uint32_t>(counter >> 32);
  std::uint32_t right = static_cast<std::uint32_t>(counter);
  for (std::uint8_t round = 0; round < 4; ++round) {
    std::array<std::uint8_t, 5> m{round, static_cast<std::uint8_t>(right), static_cast<std::uint8_t>(right >> 8),
                                  static_cast<std::uint8_t>(right >> 16), static_cast<std::uint8_t>(right >> 24)};
    const std::uint32_t f = static_cast<std::uint32_t>(siphash24(nonce_key_, m.data(), m.size()));
    const std::uint32_t next = left ^ f;
    left = right;
    right = next;
  }
  Challenge c{};
  store_le64(c.data(), (static_cast<std::uint64_t>(left) << 32) | right);
  return c;
}

UnlockSession::UnlockSession(const DeviceKey& key, std::uint32_t device_id, const UnlockConfig& config)
    : key_(key), device_id_(device_id), config_(config) {
  if (config_.max_failures == 0) config_.max_failures = 1;
}

UnlockSession::~UnlockSession() { secure_zero(key_.bytes.data(), key_.bytes.size()); }

bool UnlockSession::begin(NonceEpochStore& store, std::uint64_t boot_entropy) {
  store_ = &store;
  ready_ = false;
  lock();
  std::uint32_t last = 0;
  if (!store.load(last) || last == UINT32_MAX) return false;  // unreadable, or the epochs are used up
  if (!store.store(last + 1)) return false;
  epoch_ = last + 1;
  seq_ = 0;
  generator_.reset(key_, device_id_, boot_entropy);
  ready_ = true;
  return true;
}

bool UnlockSession::attach_failure_store(FailureCountStore& store, std::uint64_t now_ms) {
  failure_store_ = &store;
  std::uint8_t count = 0;
  if (!store.load(count)) {
    ready_ = false;
    return false;
  }
  stored_failures_ = count;
  failures_ = count;
  if (failures_ >= config_.max_failures) {
    backing_off_ = true;
    backoff_until_ms_ = now_ms + backoff_for(failures_);
  }
  return true;
}

std::uint64_t UnlockSession::elapsed(std::uint64_t now_ms, std::uint64_t since_ms) {
  return now_ms >= since_ms ? now_ms - since_ms : UINT64_MAX;  // time going backwards: "long ago"
}

std::uint64_t UnlockSession::backoff_for(std::uint8_t failures) const {
  // failures >= max_failures here; doubling per failure beyond the threshold, capped.
  std::uint64_t t = config_.backoff_ms;
  for (unsigned extra = static_cast<unsigned>(failures - config_.max_failures); extra > 0 && t < config_.backoff_max_ms;
       --extra)
    t *= 2;
  return t < config_.backoff_max_ms ? t : config_.backoff_max_ms;
}

ChallengeReply UnlockSession::request_challenge(std::uint64_t now_ms, std::uint8_t purpose) {
  if (!ready_) return {UnlockResult::not_ready, {}};
  if (backing_off_) {
    if (now_ms < backoff_until_ms_) return {UnlockResult::backing_off, {}};
    backing_off_ = false;
  }
  if (!valid_purpose(purpose)) return {UnlockResult::bad_purpose, {}};
  if (seq_ == UINT32_MAX) {
    // 2^32 challenges in one epoch: move to a fresh epoch, durably, before issuing more.
    if (epoch_ == UINT32_MAX || store_ == nullptr || !store_->store(epoch_ + 1)) {
      pending_ = false;
      return {UnlockResult::exhausted, {}};
    }
    ++epoch_;
    seq_ = 0;
  }
  const std::uint64_t counter = (static_cast<std::uint64_t>(epoch_) << 32) | seq_;
  ++seq_;
  pending_challenge_ = generator_.permute(counter);
  pending_purpose_ = static_cast<Purpose>(purpose);
  pending_since_ms_ = now_ms;
  pending_ = true;
  return {UnlockResult::ok, pending_challenge_};
}

UnlockResult UnlockSession::submit_response(std::uint64_t now_ms, const Tag& response) {
  if (!ready_) return UnlockResult::not_ready;
  if (!pending_) return UnlockResult::no_challenge;
  pending_ = false;  // single use: whatever happens below, this challenge is gone
  if (elapsed(now_ms, pending_since_ms_) >= config_.challenge_lifetime_ms) return UnlockResult::challenge_expired;

  const std::uint8_t failed = failures_ < UINT8_MAX ? static_cast<std::uint8_t>(failures_ + 1) : failures_;
  if (failure_store_ != nullptr && stored_failures_ != failed) {
    // Counted as failed before the check: a reset before the answer cannot clear the count.
    if (!failure_store_->store(failed)) {
      secure_zero(pending_challenge_.data(), pending_challenge_.size());
      return UnlockResult::not_ready;
    }
    stored_failures_ = failed;
  }
  Tag expected = unlock_response(key_, pending_challenge_, device_id_, pending_purpose_);
  const bool match = ct_equal(expected.data(), response.data(), kTagBytes);
  secure_zero(expected.data(), expected.size());
  secure_zero(pending_challenge_.data(), pending_challenge_.size());
  if (!match) {
    failures_ = failed;
    if (failures_ >= config_.max_failures) {
      backing_off_ = true;
      backoff_until_ms_ = now_ms + backoff_for(failures_);
    }
    return UnlockResult::wrong_response;
  }
  failures_ = 0;
  backing_off_ = false;
  // The success stands even if clearing the stored count fails (the next boot backs off at worst).
  if (failure_store_ != nullptr && failure_store_->store(0)) stored_failures_ = 0;
  unlocked_ = true;
  last_activity_ms_ = now_ms;
  return UnlockResult::ok;
}

params::ParamStatus UnlockSession::authorize_write(std::uint64_t now_ms) {
  if (!unlocked(now_ms)) {
    unlocked_ = false;  // expired stays expired, whatever the clock does next
    return params::ParamStatus::locked;
  }
  last_activity_ms_ = now_ms;
  return params::ParamStatus::ok;
}

void UnlockSession::lock() {
  unlocked_ = false;
  pending_ = false;
}

bool UnlockSession::unlocked(std::uint64_t now_ms) const {
  return unlocked_ && elapsed(now_ms, last_activity_ms_) < config_.inactivity_timeout_ms;
}

std::uint64_t UnlockSession::unlock_remaining_ms(std::uint64_t now_ms) const {
  if (!unlocked(now_ms)) return 0;
  return config_.inactivity_timeout_ms - elapsed(now_ms, last_activity_ms_);
}

std::uint64_t UnlockSession::retry_after_ms(std::uint64_t now_ms) const {
  if (!backing_off_ || now_ms >= backoff_until_ms_) return 0;
  return backoff_until_ms_ - now_ms;
}

}  // namespace hddservo::security

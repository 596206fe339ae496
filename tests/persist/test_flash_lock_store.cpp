// The write lock's flash state (app/flash_lock_store.hpp) on the emulated STM32 flash: the nonce
// epoch and the failure count survive a reboot, compaction keeps them, a power cut at any erase or
// program step (every cut model, with the ECC model on) leaves the last durable values or the
// attempted ones - never an older epoch - and a corrupt region is refused (fail closed). Then the
// unlock session over it: challenges never repeat across reboots, the back-off survives a reset.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "app/flash_lock_store.hpp"
#include "file_flash/emulated_flash.hpp"
#include "security/device_key.hpp"
#include "security/unlock.hpp"

namespace {
namespace hal = hddservo::hal;
namespace security = hddservo::security;
using Store = hddservo::app::FlashLockStore<hal::EmulatedFlash>;

constexpr std::uint32_t kPageBytes = 64;  // 8 double words per page: compaction every 7 records
constexpr std::uint32_t kFirstPage = 1;

TEST(FlashLockStore, ValuesSurviveRebootsAndCompactions) {
  hal::EmulatedFlash flash(kPageBytes, 4);
  {
    Store s(flash, kFirstPage);
    ASSERT_TRUE(s.mount());
    std::uint32_t e = 99;
    ASSERT_TRUE(s.epochs().load(e));
    EXPECT_EQ(e, 0u) << "a new chip starts at epoch 0";
  }
  for (std::uint32_t i = 1; i <= 40; ++i) {
    Store s(flash, kFirstPage);
    ASSERT_TRUE(s.mount()) << i;
    std::uint32_t e = 0;
    std::uint8_t f = 0;
    ASSERT_TRUE(s.epochs().load(e));
    ASSERT_TRUE(s.failures().load(f));
    EXPECT_EQ(e, i - 1);
    EXPECT_EQ(f, static_cast<std::uint8_t>((i - 1) % 7));
    ASSERT_TRUE(s.epochs().store(i));
    ASSERT_TRUE(s.failures().store(static_cast<std::uint8_t>(i % 7)));
  }
  Store s(flash, kFirstPage);
  ASSERT_TRUE(s.mount());
  EXPECT_GT(s.generation(), 10u) << "80 records in 7-record pages: compacted many times";
  EXPECT_EQ(flash.image()[0], 0xFF) << "page 0 is not the store's: untouched";
  EXPECT_EQ(flash.image()[3 * kPageBytes], 0xFF) << "page 3 is not the store's: untouched";
}

TEST(FlashLockStore, ACorruptRegionIsRefusedNotRestartedFromZero) {
  hal::EmulatedFlash flash(kPageBytes, 4);
  {
    Store s(flash, kFirstPage);
    ASSERT_TRUE(s.mount());
    ASSERT_TRUE(s.epochs().store(5));
  }
  flash.corrupt(kFirstPage * kPageBytes, 0x01);  // page 1's header: the only valid page
  Store s(flash, kFirstPage);
  EXPECT_FALSE(s.mount());
  std::uint32_t e = 0;
  EXPECT_FALSE(s.epochs().load(e));
  EXPECT_FALSE(s.epochs().store(6));
  security::UnlockSession session(security::build_time_key(), 1);
  EXPECT_FALSE(session.begin(s.epochs()));
  EXPECT_EQ(session.request_challenge(0).result, security::UnlockResult::not_ready);
}

// Power cut at every step of a run of stores (several compactions), every cut model, ECC on.
TEST(FlashLockStore, PowerCutAtEveryStepLeavesTheDurableOrTheAttemptedValues) {
  int cuts = 0, attempted_won = 0;
  for (hal::CutModel model : hal::kAllCutModels) {
    for (std::uint64_t k = 0;; ++k) {
      hal::EmulatedFlash flash(kPageBytes, 4);
      flash.model_ecc(true);
      std::uint32_t durable_epoch = 0, attempted_epoch = 0;
      std::uint8_t durable_fail = 0, attempted_fail = 0;
      {
        Store s(flash, kFirstPage);
        ASSERT_TRUE(s.mount());
        flash.cut_power_at(k, model, k + 1);
        for (std::uint32_t i = 1; i <= 20; ++i) {
          attempted_epoch = i;
          if (!s.epochs().store(i)) break;
          durable_epoch = i;
          attempted_fail = static_cast<std::uint8_t>(i % 5);
          if (!s.failures().store(attempted_fail)) break;
          durable_fail = attempted_fail;
        }
      }
      if (!flash.cut_happened()) break;  // k past the last step: the uncut run
      ++cuts;
      flash.power_on();
      const std::string where = std::string(hal::to_string(model)) + " at step " + std::to_string(k);
      Store s(flash, kFirstPage);
      ASSERT_TRUE(s.mount()) << where;
      std::uint32_t e = 0;
      std::uint8_t f = 0;
      ASSERT_TRUE(s.epochs().load(e));
      ASSERT_TRUE(s.failures().load(f));
      EXPECT_TRUE(e == durable_epoch || e == attempted_epoch) << where << ": epoch " << e;
      EXPECT_TRUE(f == durable_fail || f == attempted_fail) << where << ": failures " << int(f);
      if (e == attempted_epoch && attempted_epoch != durable_epoch) ++attempted_won;
      // The store keeps working after the reboot.
      ASSERT_TRUE(s.epochs().store(e + 1)) << where;
      Store again(flash, kFirstPage);
      ASSERT_TRUE(again.mount()) << where;
      ASSERT_TRUE(again.epochs().load(e));
      EXPECT_TRUE(e == durable_epoch + 1 || e == attempted_epoch + 1) << where;
    }
  }
  EXPECT_GT(cuts, 6 * 40);
  RecordProperty("cuts", cuts);
  std::printf(
      "[   INFO   ] %d power cuts over 6 models: every reboot found the durable or the attempted values (%d the "
      "attempted epoch)\n",
      cuts, attempted_won);
}

// An in-RAM failure count (a power cut is a new session over the same store).
struct MemoryFailures final : security::FailureCountStore {
  std::uint8_t value = 0;
  int stores = 0;
  bool load(std::uint8_t& f) override {
    f = value;
    return true;
  }
  bool store(std::uint8_t f) override {
    value = f;
    ++stores;
    return true;
  }
};

TEST(FlashLockStore, ChallengesNeverRepeatAcrossRebootsAndTheBackoffSurvivesAReset) {
  hal::EmulatedFlash flash(kPageBytes, 4);
  std::set<security::Challenge> seen;
  const security::Tag wrong{};
  for (int boot = 0; boot < 12; ++boot) {
    Store s(flash, kFirstPage);
    ASSERT_TRUE(s.mount());
    security::UnlockSession session(security::build_time_key(), 1);
    ASSERT_TRUE(session.begin(s.epochs(), 0));  // no entropy: the epoch alone keeps them apart
    ASSERT_TRUE(session.attach_failure_store(s.failures(), 0));
    EXPECT_EQ(session.epoch(), static_cast<std::uint32_t>(boot + 1));
    const auto c = session.request_challenge(0);
    ASSERT_EQ(c.result, security::UnlockResult::ok) << "boot " << boot;
    EXPECT_TRUE(seen.insert(c.challenge).second) << "boot " << boot << ": a challenge came back";
    // The right answer clears the persisted count.
    const auto tag =
        security::unlock_response(security::build_time_key(), c.challenge, 1, security::Purpose::configure);
    EXPECT_EQ(session.submit_response(1, tag), security::UnlockResult::ok);
  }
  // Three wrong answers, then a reset: the new boot backs off at once.
  {
    Store s(flash, kFirstPage);
    ASSERT_TRUE(s.mount());
    security::UnlockSession session(security::build_time_key(), 1);
    ASSERT_TRUE(session.begin(s.epochs(), 0));
    ASSERT_TRUE(session.attach_failure_store(s.failures(), 0));
    for (int i = 0; i < 3; ++i) {
      ASSERT_EQ(session.request_challenge(100).result, security::UnlockResult::ok);
      EXPECT_EQ(session.submit_response(100, wrong), security::UnlockResult::wrong_response);
    }
    EXPECT_EQ(session.request_challenge(100).result, security::UnlockResult::backing_off);
  }
  Store s(flash, kFirstPage);
  ASSERT_TRUE(s.mount());
  security::UnlockSession session(security::build_time_key(), 1);
  ASSERT_TRUE(session.begin(s.epochs(), 0));
  ASSERT_TRUE(session.attach_failure_store(s.failures(), 0));
  EXPECT_EQ(session.consecutive_failures(), 3u);
  EXPECT_EQ(session.request_challenge(0).result, security::UnlockResult::backing_off);
  EXPECT_EQ(session.retry_after_ms(0), session.config().backoff_ms);
  EXPECT_EQ(session.request_challenge(session.config().backoff_ms).result, security::UnlockResult::ok);
}

// The count is stored before the response is checked: a reset after the response arrived and
// before the check finished cannot clear it; a success stores 0.
TEST(FlashLockStore, TheFailureCountIsStoredBeforeTheCheck) {
  MemoryFailures failures;
  security::UnlockSession session(security::build_time_key(), 1);
  struct Epochs final : security::NonceEpochStore {
    std::uint32_t e = 0;
    bool load(std::uint32_t& out) override {
      out = e;
      return true;
    }
    bool store(std::uint32_t v) override {
      e = v;
      return true;
    }
  } epochs;
  ASSERT_TRUE(session.begin(epochs, 0));
  ASSERT_TRUE(session.attach_failure_store(failures, 0));
  auto c = session.request_challenge(0);
  ASSERT_EQ(c.result, security::UnlockResult::ok);
  const auto tag = security::unlock_response(security::build_time_key(), c.challenge, 1, security::Purpose::configure);
  EXPECT_EQ(session.submit_response(1, tag), security::UnlockResult::ok);
  EXPECT_EQ(failures.value, 0u);
  EXPECT_EQ(failures.stores, 2) << "1 before the check, 0 after the success";
  c = session.request_challenge(2);
  EXPECT_EQ(session.submit_response(3, security::Tag{}), security::UnlockResult::wrong_response);
  EXPECT_EQ(failures.value, 1u);
}

}  // namespace

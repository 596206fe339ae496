// The store's contract with its neighbours: what load() offers, ServoLoop::stage() accepts; a
// flash that claims success without programming is caught by the read-back.
#include <gtest/gtest.h>

#include "app/servo_loop.hpp"
#include "store_fixture.hpp"

namespace {

using namespace persist_test;
namespace persist = hddservo::persist;
namespace hal = hddservo::hal;

TEST(StoreIntegration, LoadedSetIsAcceptedByServoLoopStage) {
  EmulatedFlash flash(2048, 2);
  {
    Store store(flash);
    ASSERT_EQ(store.save(variant(4)).status, SaveStatus::ok);
  }
  Store boot(flash);
  const auto r = boot.load();
  ASSERT_TRUE(r.from_flash());
  hddservo::app::ServoLoop loop;
  EXPECT_EQ(loop.stage(r.set).status, hddservo::params::ParamStatus::ok);
  loop.step(0);
  EXPECT_EQ(loop.params(), variant(4));
  // And what stage() refuses, save() refuses with the same status and index.
  const ParamSet refused = inconsistent_set();
  hddservo::app::ServoLoop other;
  const hddservo::params::SetCheck staged = other.stage(refused);
  const auto s = boot.save(refused);
  EXPECT_EQ(s.status, SaveStatus::refused);
  EXPECT_EQ(staged.status, hddservo::params::ParamStatus::inconsistent);
  EXPECT_EQ(s.check.status, staged.status);
  EXPECT_EQ(s.check.bad_index, staged.bad_index);
}

// Reports ok for every program but silently drops the one at drop_offset (a flash driver bug,
// or a controller that lost a write).
class DroppingFlash {
 public:
  DroppingFlash(EmulatedFlash& inner, std::uint32_t drop_offset) : inner_(inner), drop_(drop_offset) {}
  std::uint32_t page_size() const { return inner_.page_size(); }
  std::uint32_t page_count() const { return inner_.page_count(); }
  hal::FlashStatus erase(std::uint32_t page) { return inner_.erase(page); }
  hal::FlashStatus program(std::uint32_t offset, const std::uint64_t* words, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto off = static_cast<std::uint32_t>(offset + i * hal::kWordBytes);
      if (off == drop_) continue;
      const auto s = inner_.program(off, &words[i], 1);
      if (s != hal::FlashStatus::ok) return s;
    }
    return hal::FlashStatus::ok;
  }
  hal::FlashStatus read(std::uint32_t offset, std::uint64_t* out, std::size_t n) const {
    return inner_.read(offset, out, n);
  }

 private:
  EmulatedFlash& inner_;
  std::uint32_t drop_;
};
static_assert(hal::Flash<DroppingFlash>);

TEST(StoreIntegration, ReadBackCatchesALostWrite) {
  for (std::uint32_t word = 0; word < persist::kSlotWords; ++word) {
    EmulatedFlash flash(2048, 2);
    ASSERT_EQ(Store(flash).save(variant(1)).status, SaveStatus::ok);  // slot A
    DroppingFlash dropping(flash, 2048 + word * hal::kWordBytes);     // a word of slot B
    hddservo::app::ParamStore<DroppingFlash> store(dropping);
    const auto s = store.save(variant(2));
    EXPECT_EQ(s.status, SaveStatus::verify_failed) << "word " << word;
    EXPECT_EQ(s.slot, Slot::b);
    const auto r = Store(flash).load();
    EXPECT_EQ(r.status, LoadStatus::loaded_slot_a) << "word " << word;
    EXPECT_EQ(r.set, variant(1));
  }
}

}  // namespace

// ParamStore: round trip, generations, fallback on corruption, table changes, validation.
#include <gtest/gtest.h>

#include "persist/slot_format.hpp"
#include "store_fixture.hpp"

namespace {

using namespace persist_test;
namespace persist = hddservo::persist;
namespace hal = hddservo::hal;

TEST(ParamStore, FormatFacts) {
  EXPECT_EQ(persist::kSlotWords, 2u + (hddservo::params::kParamCount + 1) / 2 + 1);
  EXPECT_EQ(Store::pages_per_slot(2048), 1u);
  EXPECT_EQ(Store::pages_per_slot(64), (persist::kSlotBytes + 63) / 64);
  const std::uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(persist::crc32(check, sizeof check), 0xCBF43926u);
  const ParamSet s = variant(3);
  const auto img = persist::encode_slot(s, 9);
  EXPECT_EQ(persist::decode_payload(&img.words[persist::kHeaderWords]), s);
  const auto h = persist::SlotHeader::from_words(img.words[0], img.words[1]);
  EXPECT_TRUE(h.current());
  EXPECT_EQ(h.generation, 9u);
}

TEST(ParamStore, EmptyFlashGivesDefaults) {
  EmulatedFlash flash(2048, 2);
  Store store(flash);
  ASSERT_TRUE(store.layout_ok());
  const auto r = store.load();
  EXPECT_EQ(r.status, LoadStatus::defaults_no_valid_slot);
  EXPECT_EQ(r.set, hddservo::params::default_params());
  EXPECT_EQ(r.generation, 0u);
  EXPECT_EQ(r.slot[0].state, SlotState::empty);
  EXPECT_EQ(r.slot[1].state, SlotState::empty);
  EXPECT_EQ(flash.steps(), 0u) << "load never writes";
}

TEST(ParamStore, RoundTripAndGenerationsAlternate) {
  for (const Geometry g : kGeometries) {
    EmulatedFlash flash(g.page_size, g.page_count);
    Store store(flash);
    ASSERT_TRUE(store.layout_ok());
    Slot last = Slot::none;
    for (int n = 1; n <= 6; ++n) {
      const std::uint64_t before = flash.steps();
      const auto s = store.save(variant(n));
      ASSERT_EQ(s.status, SaveStatus::ok) << persist::to_string(s.status);
      EXPECT_EQ(s.generation, static_cast<std::uint32_t>(n));
      EXPECT_NE(s.slot, last) << "each save goes to the other slot";
      last = s.slot;
      EXPECT_EQ(flash.steps() - before, store.save_erase_steps() + Store::save_program_steps());
      // A reboot: a new store over the same flash.
      Store reboot(flash);
      const auto r = reboot.load();
      EXPECT_EQ(r.status, s.slot == Slot::a ? LoadStatus::loaded_slot_a : LoadStatus::loaded_slot_b);
      EXPECT_EQ(r.generation, s.generation);
      EXPECT_EQ(r.set, variant(n));
      EXPECT_TRUE(r.from_flash());
      if (n > 1) {
        EXPECT_EQ(r.slot[0].state, SlotState::valid);
        EXPECT_EQ(r.slot[1].state, SlotState::valid);
      }
    }
  }
}

TEST(ParamStore, ExplicitLayoutAndBadLayouts) {
  EmulatedFlash flash(2048, 8);
  Store store(flash, 6, 7);  // the last two pages, as on the MCU
  ASSERT_TRUE(store.layout_ok());
  ASSERT_EQ(store.save(variant(1)).status, SaveStatus::ok);
  ASSERT_EQ(store.save(variant(2)).status, SaveStatus::ok);
  for (std::uint32_t off = 0; off < 6 * 2048; off += 8) {
    std::uint64_t v = 0;
    ASSERT_EQ(flash.read(off, &v, 1), hddservo::hal::FlashStatus::ok);
    ASSERT_EQ(v, hddservo::hal::kErasedWord) << "pages 0..5 untouched";
  }
  EXPECT_EQ(Store(flash, 6, 7).load().set, variant(2));

  Store overlap(flash, 3, 3);
  EXPECT_FALSE(overlap.layout_ok());
  EXPECT_EQ(overlap.save(variant(1)).status, SaveStatus::bad_layout);
  EXPECT_EQ(overlap.load().status, LoadStatus::defaults_flash_error);
  EXPECT_FALSE(Store(flash, 7, 8).layout_ok());
  EmulatedFlash small(64, 8);
  const auto span = Store::pages_per_slot(64);  // 4 pages of 64 bytes with the 44-parameter table
  ASSERT_GE(span, 2u);
  ASSERT_LE(2 * span, 8u);
  EXPECT_FALSE(Store(small, 0, span - 1).layout_ok()) << "a slot spans " << span << " pages of 64 bytes";
  EXPECT_TRUE(Store(small, 0, span).layout_ok());
}

TEST(ParamStore, CorruptionOfEitherSlotFallsBackToTheOther) {
  for (const Geometry g : kGeometries) {
    for (std::uint32_t word = 0; word < persist::kSlotWords; ++word) {
      for (int which = 0; which < 2; ++which) {
        EmulatedFlash flash(g.page_size, g.page_count);
        Store store(flash);
        ASSERT_EQ(store.save(variant(1)).status, SaveStatus::ok);  // A, gen 1
        ASSERT_EQ(store.save(variant(2)).status, SaveStatus::ok);  // B, gen 2
        const Slot bad = which == 0 ? Slot::a : Slot::b;
        const std::uint32_t off = store.first_page(bad) * g.page_size + word * 8 + (word % 8);
        flash.corrupt(off, 0x10);
        const auto r = Store(flash).load();
        ASSERT_TRUE(r.from_flash());
        const Slot good = bad == Slot::a ? Slot::b : Slot::a;
        EXPECT_EQ(r.loaded_slot(), good) << "word " << word;
        EXPECT_EQ(r.set, good == Slot::a ? variant(1) : variant(2));
        EXPECT_EQ(r.generation, good == Slot::a ? 1u : 2u);
        EXPECT_EQ(r.slot[bad == Slot::a ? 0 : 1].state, SlotState::corrupt);
        // The next save replaces the corrupt slot, never the good one.
        Store again(flash);
        const auto s = again.save(variant(3));
        ASSERT_EQ(s.status, SaveStatus::ok);
        EXPECT_EQ(s.slot, bad);
        // A corrupt slot's generation is unknown: the new one is the good slot's + 1.
        EXPECT_EQ(s.generation, (good == Slot::a ? 1u : 2u) + 1u);
        EXPECT_EQ(Store(flash).load().set, variant(3));
      }
    }
  }
}

TEST(ParamStore, BothSlotsCorruptGiveDefaults) {
  EmulatedFlash flash(2048, 2);
  Store store(flash);
  ASSERT_EQ(store.save(variant(1)).status, SaveStatus::ok);
  ASSERT_EQ(store.save(variant(2)).status, SaveStatus::ok);
  flash.corrupt(20, 1);
  flash.corrupt(2048 + 40, 0x80);
  const auto r = Store(flash).load();
  EXPECT_EQ(r.status, LoadStatus::defaults_no_valid_slot);
  EXPECT_EQ(r.set, hddservo::params::default_params());
  EXPECT_EQ(r.slot[0].state, SlotState::corrupt);
  EXPECT_EQ(r.slot[1].state, SlotState::corrupt);
}

// Writes a complete, CRC-valid slot whose header differs from this firmware's.
void write_foreign_slot(EmulatedFlash& flash, std::uint32_t page, std::uint32_t generation, std::uint32_t hash,
                        std::uint16_t version = persist::kFormatVersion) {
  persist::SlotImage img = persist::encode_slot(variant(5), generation);
  persist::SlotHeader h = persist::SlotHeader::from_words(img.words[0], img.words[1]);
  h.table_hash = hash;
  h.version = version;
  img.words[0] = h.word0();
  img.words[1] = h.word1();
  persist::Crc32 crc;
  for (std::uint32_t i = 0; i + 1 < persist::kSlotWords; ++i) crc.add_word(img.words[i]);
  img.words[persist::kSlotWords - 1] = persist::commit_word(crc.value());
  ASSERT_EQ(flash.erase(page), hal::FlashStatus::ok);
  ASSERT_EQ(flash.program(page * flash.page_size(), img.words, persist::kSlotWords), hal::FlashStatus::ok);
}

TEST(ParamStore, TableHashMismatchGivesDefaultsTableChanged) {
  EmulatedFlash flash(2048, 2);
  write_foreign_slot(flash, 0, 4, persist::kTableHash ^ 0x1u);
  write_foreign_slot(flash, 1, 5, persist::kTableHash, persist::kFormatVersion + 1);
  Store store(flash);
  const auto r = store.load();
  EXPECT_EQ(r.status, LoadStatus::defaults_table_changed);
  EXPECT_EQ(r.set, hddservo::params::default_params());
  EXPECT_EQ(r.slot[0].state, SlotState::foreign);
  EXPECT_EQ(r.slot[1].state, SlotState::foreign);
  // Saving after a table change: a generation above every stored one, into the older slot.
  const auto s = store.save(variant(1));
  ASSERT_EQ(s.status, SaveStatus::ok);
  EXPECT_EQ(s.generation, 6u);
  EXPECT_EQ(s.slot, Slot::a);
  const auto r2 = Store(flash).load();
  EXPECT_EQ(r2.status, LoadStatus::loaded_slot_a);
  EXPECT_EQ(r2.set, variant(1));
}

TEST(ParamStore, ForeignNewerSlotDoesNotHideAnOlderCurrentOne) {
  EmulatedFlash flash(2048, 2);
  Store store(flash);
  ASSERT_EQ(store.save(variant(1)).status, SaveStatus::ok);  // A, gen 1
  write_foreign_slot(flash, 1, 9, persist::kTableHash + 1);
  const auto r = Store(flash).load();
  EXPECT_EQ(r.status, LoadStatus::loaded_slot_a);
  EXPECT_EQ(r.set, variant(1));
  EXPECT_EQ(r.slot[1].state, SlotState::foreign);
}

TEST(ParamStore, SaveRefusesInvalidSets) {
  EmulatedFlash flash(2048, 2);
  Store store(flash);
  ParamSet out_of_range = variant(1);
  out_of_range.set<ParamId::rbf_nx>(8);
  auto s = store.save(out_of_range);
  EXPECT_EQ(s.status, SaveStatus::refused);
  EXPECT_EQ(s.check.status, hddservo::params::ParamStatus::out_of_range);
  EXPECT_EQ(s.check.bad_index, hddservo::params::kIndex<ParamId::rbf_nx>);
  s = store.save(inconsistent_set());
  EXPECT_EQ(s.status, SaveStatus::refused);
  EXPECT_EQ(s.check.status, hddservo::params::ParamStatus::inconsistent);
  EXPECT_EQ(s.check.bad_index, hddservo::params::kIndex<ParamId::rbf_x_max>);
  EXPECT_EQ(flash.steps(), 0u) << "a refused set never touches the flash";
}

// Writes a CRC-valid slot of this table whose set does not pass validation (a firmware whose
// limits changed, or a writer that skipped the checks).
void write_raw_slot(EmulatedFlash& flash, std::uint32_t page, const ParamSet& set, std::uint32_t generation) {
  const auto img = persist::encode_slot(set, generation);
  ASSERT_EQ(flash.erase(page), hal::FlashStatus::ok);
  ASSERT_EQ(flash.program(page * flash.page_size(), img.words, persist::kSlotWords), hal::FlashStatus::ok);
}

TEST(ParamStore, CrcValidButInconsistentSetIsRefusedOnLoad) {
  {
    EmulatedFlash flash(2048, 2);
    write_raw_slot(flash, 0, variant(1), 1);
    write_raw_slot(flash, 1, inconsistent_set(), 2);
    const auto r = Store(flash).load();
    EXPECT_EQ(r.status, LoadStatus::loaded_slot_a) << "the older, consistent slot";
    EXPECT_EQ(r.set, variant(1));
    EXPECT_EQ(r.slot[1].state, SlotState::inconsistent);
    EXPECT_EQ(r.slot[1].check.status, hddservo::params::ParamStatus::inconsistent);
    EXPECT_EQ(r.slot[1].check.bad_index, hddservo::params::kIndex<ParamId::rbf_x_max>);
  }
  {
    EmulatedFlash flash(2048, 2);
    ParamSet bad = variant(1);
    bad.raw[0] = 99;  // controller out of range
    write_raw_slot(flash, 1, bad, 3);
    const auto r = Store(flash).load();
    EXPECT_EQ(r.status, LoadStatus::defaults_inconsistent);
    EXPECT_EQ(r.set, hddservo::params::default_params());
    EXPECT_EQ(r.slot[1].state, SlotState::inconsistent);
    EXPECT_EQ(r.slot[1].check.status, hddservo::params::ParamStatus::out_of_range);
    EXPECT_EQ(r.slot[1].check.bad_index, 0u);
    // The next save goes above generation 3 and the store loads it.
    Store store(flash);
    const auto s = store.save(variant(2));
    ASSERT_EQ(s.status, SaveStatus::ok);
    EXPECT_EQ(s.generation, 4u);
    EXPECT_EQ(Store(flash).load().set, variant(2));
  }
}

TEST(ParamStore, DefaultsAreSavedAsANewGeneration) {
  EmulatedFlash flash(2048, 2);
  Store store(flash);
  ASSERT_EQ(store.save(variant(1)).status, SaveStatus::ok);
  ASSERT_EQ(store.save(variant(2)).status, SaveStatus::ok);
  const auto d = store.defaults();
  ASSERT_EQ(d.status, SaveStatus::ok);
  EXPECT_EQ(d.generation, 3u);
  const auto r = Store(flash).load();
  EXPECT_TRUE(r.from_flash());
  EXPECT_EQ(r.generation, 3u);
  EXPECT_EQ(r.set, hddservo::params::default_params());
}

TEST(ParamStore, GenerationOrderSurvivesTheWrap) {
  EmulatedFlash flash(2048, 2);
  write_raw_slot(flash, 0, variant(1), 0xFFFFFFFFu);
  write_raw_slot(flash, 1, variant(2), 0u);  // written after 0xFFFFFFFF
  const auto r = Store(flash).load();
  EXPECT_EQ(r.status, LoadStatus::loaded_slot_b);
  EXPECT_EQ(r.set, variant(2));
  Store store(flash);
  const auto s = store.save(variant(3));
  EXPECT_EQ(s.generation, 1u);
  EXPECT_EQ(s.slot, Slot::a);
}

TEST(ParamStore, FlashErrorsAreReported) {
  EmulatedFlash flash(2048, 2);
  Store store(flash);
  ASSERT_EQ(store.save(variant(1)).status, SaveStatus::ok);
  flash.cut_power_at(0, CutModel::not_started);
  const auto s = store.save(variant(2));
  EXPECT_EQ(s.status, SaveStatus::flash_error);
  EXPECT_EQ(s.flash, hddservo::hal::FlashStatus::power_lost);
  EXPECT_EQ(s.slot, Slot::b);
  EXPECT_EQ(s.generation, 2u);
  const auto r = store.load();
  EXPECT_EQ(r.status, LoadStatus::defaults_flash_error) << "power is still off: reads fail";
  flash.power_on();
  EXPECT_EQ(store.load().set, variant(1));
}

}  // namespace

// THE POWER-CUT TEST. A save of a new set over an existing old one is cut at every single erase
// or program step K (K = 0 .. total steps; K = total is the uncut save), for every model of what
// the interrupted step leaves (hal::CutModel; the random ones with several seeds), on a flash
// with one page per slot and on one with three. After each cut the device "reboots": a new store
// over the same flash image, load(). The set must be exactly the old one with the old
// generation and slot, or exactly the new one with the new generation and slot - nothing else -
// and which one follows from K: before the commit word's step the old, after it the new, at it
// either (as the interrupted commit word happens to read). Then a save after the reboot must
// succeed and win (the damaged slot is recovered by the next save).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "power_cut_rules.hpp"
#include "store_fixture.hpp"

namespace {

using namespace persist_test;
namespace persist = hddservo::persist;
namespace hal = hddservo::hal;

struct Expect {
  ParamSet set;
  std::uint32_t generation;
  Slot slot;
};

// Checks a reboot's load against the old and the new state; returns true when it is the new one.
bool check_old_or_new(const persist::LoadResult& r, const Expect& old_state, const Expect& new_state,
                      const std::string& where) {
  EXPECT_TRUE(r.from_flash()) << where << ": " << persist::to_string(r.status);
  const bool is_old =
      r.set == old_state.set && r.generation == old_state.generation && r.loaded_slot() == old_state.slot;
  const bool is_new =
      r.set == new_state.set && r.generation == new_state.generation && r.loaded_slot() == new_state.slot;
  EXPECT_TRUE(is_old != is_new) << where << ": loaded generation " << r.generation << " from slot "
                                << persist::to_string(r.loaded_slot()) << " is neither exactly the old nor the new set";
  return is_new;
}

std::uint32_t seeds_for(CutModel m) { return (m == CutModel::partial_bits || m == CutModel::garbage) ? 16u : 1u; }

struct Coverage {
  std::uint64_t cuts = 0;
  std::uint64_t loaded_old = 0;
  std::uint64_t loaded_new = 0;
};

// history: saves before the one that is cut (1: the target slot is empty; 2: it holds an older
// valid set, so a partly erased target can still show that older generation).
// ecc: the flash reports an ECC double error (hardware_error) on reading a double word that an
// interrupted step left half-way, as the G4/G0 do; the store must treat such a slot as unreadable.
Coverage sweep(const Geometry g, int history, bool ecc) {
  Coverage cov;
  const std::uint32_t pages = Store::pages_per_slot(g.page_size);
  const std::uint64_t total = pages + Store::save_program_steps();
  const std::uint64_t commit_step = total - 1;  // the commit word is the last step
  for (CutModel m : hddservo::hal::kAllCutModels) {
    for (std::uint32_t seed = 1; seed <= seeds_for(m); ++seed) {
      for (std::uint64_t k = 0; k <= total; ++k) {
        const std::string where = "page " + std::to_string(g.page_size) + " history " + std::to_string(history) +
                                  (ecc ? " ecc" : "") + " model " + std::string(to_string(m)) + " seed " +
                                  std::to_string(seed) + " K " + std::to_string(k);
        EmulatedFlash flash(g.page_size, g.page_count);
        flash.model_ecc(ecc);
        Expect old_state{};
        {
          Store store(flash);
          for (int n = 1; n <= history; ++n) {
            const auto s = store.save(variant(n));
            EXPECT_EQ(s.status, SaveStatus::ok);
            old_state = {variant(n), s.generation, s.slot};
          }
        }
        const Expect new_state{variant(10), old_state.generation + 1, old_state.slot == Slot::a ? Slot::b : Slot::a};
        const std::uint64_t before = flash.steps();
        flash.cut_power_at(k, m, seed * 7919u + k);
        {
          Store store(flash);
          const auto s = store.save(new_state.set);
          if (k < total) {
            EXPECT_EQ(s.status, SaveStatus::flash_error) << where;
            EXPECT_EQ(s.flash, hal::FlashStatus::power_lost) << where;
            EXPECT_EQ(flash.steps() - before, k + 1) << where << ": the save stops at the cut";
          } else {
            EXPECT_EQ(s.status, SaveStatus::ok) << where;
            EXPECT_EQ(flash.steps() - before, total) << where;
          }
          EXPECT_EQ(s.slot, new_state.slot) << where;
          EXPECT_EQ(s.generation, new_state.generation) << where;
        }
        flash.power_on();
        if (k >= pages && k < commit_step) {
          // The protocol itself, not only the CRC: once the target is erased, its commit word
          // stays erased until the very last step.
          std::uint64_t commit = 0;
          const std::uint32_t off =
              Store(flash).first_page(new_state.slot) * g.page_size + (persist::kSlotWords - 1) * hal::kWordBytes;
          EXPECT_EQ(flash.read(off, &commit, 1), hal::FlashStatus::ok);
          EXPECT_EQ(commit, hal::kErasedWord) << where << ": commit word written before the payload and header";
        }
        const auto r = Store(flash).load();
        const bool got_new = check_old_or_new(r, old_state, new_state, where);
        hddservo::test::expect_visibility_after_cut(k, commit_step, m, got_new, where);
        ++cov.cuts;
        ++(got_new ? cov.loaded_new : cov.loaded_old);
        const auto r2 = hddservo::test::expect_next_save_recovers<Store>(flash, variant(20), where);
        EXPECT_EQ(r2.generation, r.generation + 1) << where;
        if (::testing::Test::HasFailure()) return cov;  // one broken cut point is enough to read
      }
    }
  }
  return cov;
}

TEST(PowerCut, EveryStepOfASaveOverAnOldSet) {
  Coverage all;
  for (const Geometry g : kGeometries) {
    for (int history : {1, 2}) {
      for (bool ecc : {false, true}) {
        const Coverage c = sweep(g, history, ecc);
        all.cuts += c.cuts;
        all.loaded_old += c.loaded_old;
        all.loaded_new += c.loaded_new;
        ASSERT_FALSE(HasFailure());
      }
    }
  }
  std::printf("power-cut sweep: %llu cut points, %llu reboots loaded the old set, %llu the new one\n",
              static_cast<unsigned long long>(all.cuts), static_cast<unsigned long long>(all.loaded_old),
              static_cast<unsigned long long>(all.loaded_new));
  RecordProperty("cut_points", std::to_string(all.cuts));
  EXPECT_GT(all.loaded_old, 0u);
  EXPECT_GT(all.loaded_new, 0u);
}

// Many generations, each save cut at a pseudo-random step with a pseudo-random model (or not
// cut), rebooting after each: the loaded set is always the last committed one or the attempted
// one, and the generation never goes backwards.
TEST(PowerCut, RepeatedSavesWithCuts) {
  for (const Geometry g : kGeometries) {
    for (bool ecc : {false, true}) {
      EmulatedFlash flash(g.page_size, g.page_count);
      flash.model_ecc(ecc);
      std::uint64_t rng = 0x243F6A8885A308D3u;
      auto next = [&rng] {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        return rng;
      };
      const std::uint64_t total = Store::pages_per_slot(g.page_size) + Store::save_program_steps();
      Expect committed{hddservo::params::default_params(), 0, Slot::none};
      int cuts = 0;
      for (int n = 1; n <= 300; ++n) {
        const std::string where =
            "page " + std::to_string(g.page_size) + (ecc ? " ecc" : "") + " save " + std::to_string(n);
        const bool cut = next() % 4 != 0;
        const auto model = hddservo::hal::kAllCutModels[next() % std::size(hddservo::hal::kAllCutModels)];
        const std::uint64_t k = next() % total;
        if (cut) {
          flash.cut_power_at(k, model, next());
          ++cuts;
        }
        Store store(flash);
        const auto s = store.save(variant(n));
        const Expect attempted{variant(n), s.generation, s.slot};
        if (!cut) {
          ASSERT_EQ(s.status, SaveStatus::ok) << where;
        }
        flash.power_on();
        const auto r = Store(flash).load();
        if (committed.slot == Slot::none) {
          // Nothing committed yet: defaults (no valid slot) or the attempted set.
          const bool is_new = r.from_flash() && r.set == attempted.set && r.generation == attempted.generation;
          ASSERT_TRUE(is_new || r.status == LoadStatus::defaults_no_valid_slot) << where;
          if (is_new) committed = attempted;
          continue;
        }
        ASSERT_TRUE(r.from_flash()) << where;
        if (r.generation != committed.generation || r.loaded_slot() != committed.slot || !(r.set == committed.set)) {
          ASSERT_EQ(r.set, attempted.set) << where;
          ASSERT_EQ(r.generation, attempted.generation) << where;
          ASSERT_EQ(r.loaded_slot(), attempted.slot) << where;
          ASSERT_EQ(r.generation, committed.generation + 1) << where;
          committed = attempted;
        }
      }
      EXPECT_GT(cuts, 150);
      EXPECT_GT(committed.generation, 50u);
    }
  }
}

// The same sweep on the file-backed flash: after each cut the file is reopened by a new
// EmulatedFlash (a real process restart), on the 2 KiB-page geometry and the one model per
// family that matters most (erase half done, program bits half done, garbage).
TEST(PowerCut, FileBackedFlashReopenedAfterEachCut) {
  const auto path =
      std::filesystem::path(::testing::TempDir()) / ("hddservo_power_cut_test_" + std::to_string(::getpid()) + ".bin");
  const Geometry g{2048, 2};
  const std::uint64_t total = Store::pages_per_slot(g.page_size) + Store::save_program_steps();
  int cuts = 0;
  for (CutModel m : {CutModel::half_low, CutModel::partial_bits, CutModel::garbage}) {
    for (std::uint64_t k = 0; k <= total; ++k) {
      const std::string where = std::string(to_string(m)) + " K " + std::to_string(k);
      std::filesystem::remove(path);
      Expect old_state{};
      {
        auto flash = EmulatedFlash::open_file(path.string(), g.page_size, g.page_count);
        Store store(flash);
        ASSERT_EQ(store.save(variant(1)).status, SaveStatus::ok);
        const auto s = store.save(variant(2));
        ASSERT_EQ(s.status, SaveStatus::ok);
        old_state = {variant(2), s.generation, s.slot};
        flash.cut_power_at(k, m, k + 1);
        (void)store.save(variant(3));
      }
      const Expect new_state{variant(3), old_state.generation + 1, old_state.slot == Slot::a ? Slot::b : Slot::a};
      auto flash = EmulatedFlash::open_file(path.string(), g.page_size, g.page_count);
      const bool got_new = check_old_or_new(Store(flash).load(), old_state, new_state, where);
      if (k + 1 < total) {
        EXPECT_FALSE(got_new) << where;
      }
      if (k == total) {
        EXPECT_TRUE(got_new) << where;
      }
      ++cuts;
    }
  }
  std::filesystem::remove(path);
  EXPECT_EQ(cuts, 3 * static_cast<int>(total + 1));
}

}  // namespace

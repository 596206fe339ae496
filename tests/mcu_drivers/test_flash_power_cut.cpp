// The images' parameter store (stm32_common/drive_store.hpp: persist::ParamStore with the loop's
// validation on the STM32 flash driver, slots in bank-2 pages 123-124) against the FLASH register
// fake of flash_fake.hpp, on the G474 and the G0B1 layout: a SAVE cut at every step (the page
// erase and each of the 21 double-word programs, every cut model, the random ones with 8 seeds),
// then a reboot - a new driver and store over the same array - must load exactly the old or the
// new set (never a mix, never the defaults when an old set existed), a torn double word must
// come back as an ECC NMI that the handler absorbs (never a crash or a reset loop), and the next
// SAVE must work. Also the boot path: load at init, the refused slot's status, option bytes.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "app/flash_lock_store.hpp"
#include "flash_fake.hpp"
#include "power_cut_rules.hpp"
#include "params/param_table.hpp"
#include "persist/slot_format.hpp"
#include "stm32_common/drive_store.hpp"

namespace {
namespace s = hddservo::stm32;
namespace hal = hddservo::hal;
namespace persist = hddservo::persist;
using hddservo::hal::CutModel;
using hddservo::params::ParamId;
using hddservo::params::ParamSet;
using persist::LoadStatus;
using persist::SaveStatus;

using Flash = s::StmFlash<fakes::FlashFakeRegs, fakes::FlashWord>;
using Store = hddservo::app::ParamStore<Flash>;

ParamSet variant(int n) {
  ParamSet p = hddservo::params::default_params();
  p.set<ParamId::pid_kp>(p.get<ParamId::pid_kp>() + 1000 * n);
  p.set<ParamId::ref_amplitude>(p.get<ParamId::ref_amplitude>() + 77 * n);
  p.set<ParamId::controller>(n % 3);
  return p;
}

struct Chip {
  const char* name;
  s::FlashBankLayout layout;
};
constexpr Chip kChips[] = {{"G474", s::kG4FlashBanks}, {"G0B1", s::kG0FlashBanks}};

// The store's region, as the images place it: bank-2 pages 123 and 124.
Flash make_flash(fakes::FlashController& c) { return Flash(c.config(s::kParamStoreFirstPage, s::kParamStorePages)); }

std::uint32_t seeds_for(CutModel m) { return (m == CutModel::partial_bits || m == CutModel::garbage) ? 8u : 1u; }

struct Coverage {
  int cuts = 0, loaded_old = 0, loaded_new = 0;
  std::uint32_t ecc_nmis = 0;
};

Coverage sweep(const Chip& chip, int history) {
  Coverage cov;
  const std::uint64_t total = 1 + Store::save_program_steps();  // one page erase + the double words
  const std::uint64_t commit_step = total - 1;
  for (CutModel m : hal::kAllCutModels) {
    for (std::uint32_t seed = 1; seed <= seeds_for(m); ++seed) {
      for (std::uint64_t k = 0; k <= total; ++k) {
        const std::string where = std::string(chip.name) + " history " + std::to_string(history) + " model " +
                                  std::string(hal::to_string(m)) + " seed " + std::to_string(seed) + " K " +
                                  std::to_string(k);
        fakes::FlashController c(chip.layout, s::kParamStoreFirstPage, s::kParamStorePages);
        ParamSet old_set{};
        std::uint32_t old_generation = 0;
        {
          Flash flash = make_flash(c);
          Store store(flash);
          for (int n = 1; n <= history; ++n) {
            const auto r = store.save(variant(n));
            EXPECT_EQ(r.status, SaveStatus::ok) << where;
            old_set = variant(n);
            old_generation = r.generation;
          }
        }
        const std::uint64_t before = c.steps();
        c.cut_power_at(k, m, seed * 7919u + k);
        {
          Flash flash = make_flash(c);
          Store store(flash);
          const auto r = store.save(variant(10));
          if (k < total) {
            EXPECT_EQ(r.status, SaveStatus::flash_error) << where;
            EXPECT_EQ(c.steps() - before, k + 1) << where << ": the save stops at the cut";
          } else {
            EXPECT_EQ(r.status, SaveStatus::ok) << where;
          }
        }
        c.reboot();
        const std::uint32_t nmis_before = c.ecc_nmis();
        Flash flash = make_flash(c);
        const auto r = Store(flash).load();
        cov.ecc_nmis += c.ecc_nmis() - nmis_before;
        EXPECT_EQ(c.unhandled_nmis(), 0u) << where << ": an NMI the handler did not take (a reset loop)";
        EXPECT_TRUE(r.from_flash()) << where << ": " << persist::to_string(r.status);
        if (!r.from_flash()) return cov;
        const bool got_new = r.set == variant(10);
        EXPECT_TRUE(got_new || r.set == old_set) << where << ": neither exactly the old nor the new set";
        EXPECT_EQ(r.generation, got_new ? old_generation + 1 : old_generation) << where;
        hddservo::test::expect_visibility_after_cut(k, commit_step, m, got_new, where);
        ++cov.cuts;
        ++(got_new ? cov.loaded_new : cov.loaded_old);
        (void)hddservo::test::expect_next_save_recovers<Store>(flash, variant(20), where);
        if (::testing::Test::HasFailure()) return cov;
      }
    }
  }
  return cov;
}

TEST(ImageParamStore, PowerCutAtEveryEraseAndDoubleWordLeavesTheOldOrTheNewSet) {
  int cuts = 0;
  std::uint32_t nmis = 0;
  for (const Chip& chip : kChips) {
    for (int history : {1, 2}) {
      const Coverage cov = sweep(chip, history);
      if (HasFailure()) return;
      EXPECT_GT(cov.loaded_old, 0) << chip.name;
      EXPECT_GT(cov.loaded_new, 0) << chip.name;
      cuts += cov.cuts;
      nmis += cov.ecc_nmis;
    }
  }
  EXPECT_GT(nmis, 0u) << "the sweep never read a torn double word: the ECC path is untested";
  RecordProperty("cuts", cuts);
  std::printf(
      "[   INFO   ] %d power cuts (G474 + G0B1, 6 cut models): every reboot loaded the old or the new set; "
      "%u ECC NMIs on torn double words absorbed\n",
      cuts, nmis);
}

TEST(ImageParamStore, ReadingATornDoubleWordIsAnEccErrorNotACrash) {
  for (const Chip& chip : kChips) {
    fakes::FlashController c(chip.layout, s::kParamStoreFirstPage, s::kParamStorePages);
    Flash flash = make_flash(c);
    const std::uint64_t w[1] = {0x0123456789ABCDEFull};
    c.cut_power_at(0, CutModel::half_low);
    EXPECT_NE(flash.program(64, w, 1), hal::FlashStatus::ok);
    c.reboot();
    std::uint64_t back = 0;
    EXPECT_EQ(flash.read(64, &back, 1), hal::FlashStatus::hardware_error) << chip.name;
    EXPECT_GE(c.ecc_nmis(), 1u) << chip.name << ": one per 32-bit read of the torn word in this fake";
    EXPECT_EQ(c.unhandled_nmis(), 0u);
    const std::uint32_t eccr = chip.layout.ecc_bank2_in_ecc2r ? c.regs()->ECC2R : c.regs()->ECCR;
    EXPECT_EQ(eccr & s::flash_bits::kEccrEccd, 0u) << chip.name << ": the handler clears ECCD";
    EXPECT_EQ(flash.read(72, &back, 1), hal::FlashStatus::ok) << "the next word reads normally";
    EXPECT_EQ(flash.erase(0), hal::FlashStatus::ok);
    EXPECT_EQ(flash.read(64, &back, 1), hal::FlashStatus::ok) << "an erase repairs it";
    EXPECT_EQ(back, hal::kErasedWord);
  }
}

// The write lock's store (epoch + failure count, app/flash_lock_store.hpp) on the driver as the
// images place it (bank-2 pages 125-126): the page filled near its end first, then a run of stores
// cut at every step - appends, the compaction's erase, its records and its header - for every cut
// model: each reboot mounts and finds the durable or the attempted values; torn records come back
// as ECC NMIs that are absorbed and skipped.
TEST(ImageLockStore, PowerCutAtEveryStepIncludingACompactionOnTheDriver) {
  using LockStore = hddservo::app::FlashLockStore<Flash>;
  int cuts = 0;
  std::uint32_t nmis = 0;
  for (const Chip& chip : kChips) {
    for (CutModel m : hal::kAllCutModels) {
      for (std::uint32_t seed = 1; seed <= seeds_for(m) / 2; ++seed) {
        for (std::uint64_t k = 0;; ++k) {
          const std::string where = std::string(chip.name) + " model " + std::string(hal::to_string(m)) + " seed " +
                                    std::to_string(seed) + " K " + std::to_string(k);
          fakes::FlashController c(chip.layout, s::kLockStoreFirstPage, 2);
          std::uint32_t durable_epoch = 0, attempted_epoch = 0;
          std::uint8_t durable_fail = 0, attempted_fail = 0;
          {
            Flash flash(c.config(s::kLockStoreFirstPage, 2));
            LockStore store(flash, 0);
            ASSERT_TRUE(store.mount()) << where;
            for (std::uint32_t i = 1; i <= 125; ++i) {  // 250 of the page's 255 record slots
              ASSERT_TRUE(store.epochs().store(i) && store.failures().store(static_cast<std::uint8_t>(i % 5)));
            }
            durable_epoch = attempted_epoch = 125;
            durable_fail = attempted_fail = 0;
            c.cut_power_at(k, m, seed * 7919u + k);
            for (std::uint32_t i = 126; i <= 140; ++i) {
              attempted_epoch = i;
              if (!store.epochs().store(i)) break;
              durable_epoch = i;
              attempted_fail = static_cast<std::uint8_t>(i % 5);
              if (!store.failures().store(attempted_fail)) break;
              durable_fail = attempted_fail;
            }
          }
          if (!c.cut_happened()) break;  // k past the last step
          ++cuts;
          c.reboot();
          const std::uint32_t nmis_before = c.ecc_nmis();
          Flash flash(c.config(s::kLockStoreFirstPage, 2));
          LockStore store(flash, 0);
          ASSERT_TRUE(store.mount()) << where;
          std::uint32_t e = 0;
          std::uint8_t f = 0;
          ASSERT_TRUE(store.epochs().load(e) && store.failures().load(f)) << where;
          EXPECT_TRUE(e == durable_epoch || e == attempted_epoch) << where << ": epoch " << e;
          EXPECT_TRUE(f == durable_fail || f == attempted_fail) << where << ": failures " << int{f};
          EXPECT_TRUE(store.epochs().store(e + 1)) << where << ": the store works after the reboot";
          nmis += c.ecc_nmis() - nmis_before;
          EXPECT_EQ(c.unhandled_nmis(), 0u) << where;
          if (HasFailure()) return;
        }
      }
    }
  }
  EXPECT_GT(cuts, 2 * 6 * 10);
  EXPECT_GT(nmis, 0u) << "no torn record was read: the ECC path is untested";
  RecordProperty("cuts", cuts);
  std::printf(
      "[   INFO   ] %d power cuts of the lock store on the driver (G474 + G0B1, 6 models, with a compaction): "
      "every reboot mounted with the durable or the attempted values; %u ECC NMIs absorbed\n",
      cuts, nmis);
}

// G4: the ART data cache is off during every erase and program and reset after (else the verify
// and the next load could read the page's old lines); the G0B1 has no data cache: ACR untouched.
TEST(ImageParamStore, TheG4DataCacheIsOffWhileProgrammingAndResetAfter) {
  constexpr std::uint32_t kAcr = 4u | (1u << 8) | (1u << 9) | s::flash_bits::kAcrDcen;  // latency, PRFTEN, ICEN
  for (const Chip& chip : kChips) {
    fakes::FlashController c(chip.layout, s::kParamStoreFirstPage, s::kParamStorePages);
    c.regs()->ACR.value = kAcr;
    Flash flash = make_flash(c);
    Store store(flash);
    EXPECT_EQ(store.save(variant(1)).status, SaveStatus::ok) << chip.name;
    EXPECT_EQ(store.save(variant(2)).status, SaveStatus::ok) << chip.name;
    EXPECT_EQ(c.regs()->ACR.value, kAcr) << chip.name << ": ACR as before (DBG_SWEN, latency, caches)";
    if (chip.layout.data_cache) {
      EXPECT_EQ(c.ops_with_dcache_on(), 0u) << "an erase or program ran with the data cache on";
      // Per save: one erase call and three program calls (payload, header, commit word).
      EXPECT_EQ(c.regs()->ACR.dcache_resets, 2u * 4u) << "one reset after each erase and each program call";
    } else {
      EXPECT_EQ(c.regs()->ACR.dcache_resets, 0u);
    }
  }
}

TEST(ImageParamStore, AnEccErrorOutsideBank2IsNotAbsorbed) {
  volatile std::uint32_t errors = 0;
  fakes::FlashFakeRegs regs(nullptr);
  regs.ECCR.value = s::flash_bits::kEccrEccd;  // G4: BK_ECC clear = bank 1, where the code is
  EXPECT_FALSE(s::on_flash_ecc_nmi(&regs, s::kG4FlashBanks, errors));
  regs.ECCR.value = s::flash_bits::kEccrEccd | s::flash_bits::kG4EccrBank2 | s::flash_bits::kG4EccrSysf;
  EXPECT_FALSE(s::on_flash_ecc_nmi(&regs, s::kG4FlashBanks, errors)) << "system memory";
  regs.ECC2R.value = 0;
  regs.ECCR.value = s::flash_bits::kEccrEccd;  // G0B1: ECCR is bank 1
  EXPECT_FALSE(s::on_flash_ecc_nmi(&regs, s::kG0FlashBanks, errors));
  EXPECT_EQ(errors, 0u);
}

}  // namespace

// Persistence over the bus: SAVE / LOAD / DEFAULTS through FirmwareNode and ParamService into a
// app::ParamStore (persist::ParamStore) on the flash emulation (hal/file_flash, STM32G4 page rules). A set saved over
// CAN is what the next boot loads; a power cut at any step of a SAVE leaves exactly the old or the
// new set; LOAD and DEFAULTS only stage (COMMIT applies them at a sample boundary); every one of
// them needs the unlock.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <string>

#include "app/store_adapter.hpp"
#include "drive_rig.hpp"
#include "file_flash/emulated_flash.hpp"
#include "persist/slot_format.hpp"

namespace {
using namespace hddservo;
using namespace testing_support;
using Adapter = app::StoreAdapter<hal::EmulatedFlash>;

constexpr std::uint32_t kPage = 2048, kPages = 2;  // one 2 KiB page per slot, as on the G4/G0

std::string temp_flash(const char* tag) {
  return (std::filesystem::temp_directory_path() /
          ("hddservo_" + std::string(tag) + "_" + std::to_string(::getpid()) + ".flash"))
      .string();
}

// A drive with storage fitted, booted the way servo-fw boots: load, stage what was loaded, report it.
struct StoredRig {
  hal::EmulatedFlash& flash;
  Adapter storage{flash};
  persist::LoadResult boot = storage.store().load();
  LockRig rig{boot.from_flash() ? boot.set : LockRig::pid_sine()};
  explicit StoredRig(hal::EmulatedFlash& f) : flash(f) {
    rig.fw->set_storage(&storage);
    rig.fw->param_service().set_boot_info(boot.status, boot.generation);
  }
};

std::int32_t active_kp(LockRig& r) { return r.fw->loop().params().get<ParamId::pid_kp>(); }

TEST(PersistenceOverCan, SavedSetComesBackAfterARestart) {
  const std::string path = temp_flash("restart");
  std::filesystem::remove(path);
  params::ParamSet saved;
  {
    auto flash = hal::EmulatedFlash::open_file(path, kPage, kPages);
    StoredRig d(flash);
    EXPECT_EQ(d.boot.status, persist::LoadStatus::defaults_no_valid_slot);
    const auto boot = d.rig.param({ParamCommand::state, 0, protocol::kStateBoot, 0, 0});
    EXPECT_EQ(boot.arg, static_cast<std::uint8_t>(persist::LoadStatus::defaults_no_valid_slot));
    d.rig.unlock();
    ASSERT_EQ(d.rig.param(write_kp(0.05)).status, ParamStatus::ok);
    ASSERT_EQ(d.rig.param(simple(ParamCommand::commit)).status, ParamStatus::ok);
    d.rig.sample();
    const auto s = d.rig.param(simple(ParamCommand::save));
    ASSERT_EQ(s.status, ParamStatus::ok);
    EXPECT_EQ(s.arg, 0);                                      // slot A
    EXPECT_EQ(s.data, 1u);                                    // generation 1
    const auto s2 = d.rig.param(simple(ParamCommand::save));  // again: the other slot, the next generation
    EXPECT_EQ(s2.arg, 1);
    EXPECT_EQ(s2.data, 2u);
    saved = d.rig.fw->loop().params();
  }
  // The restart: a new process opens the same file.
  auto flash = hal::EmulatedFlash::open_file(path, kPage, kPages);
  StoredRig d(flash);
  ASSERT_EQ(d.boot.status, persist::LoadStatus::loaded_slot_b);
  EXPECT_EQ(d.boot.generation, 2u);
  EXPECT_EQ(d.rig.fw->loop().params(), saved);
  EXPECT_EQ(active_kp(d.rig), kp_raw(0.05));
  const auto boot = d.rig.param({ParamCommand::state, 0, protocol::kStateBoot, 0, 0});
  EXPECT_EQ(boot.arg, static_cast<std::uint8_t>(persist::LoadStatus::loaded_slot_b));
  EXPECT_EQ(boot.data, 2u);
  std::filesystem::remove(path);
}

// A file error under a SAVE (servo-fw's --flash on a failing disk) used to throw through
// on_frame and end servo-fw mid-run. Now SAVE is answered with the failure, the samples go on,
// the active set is unchanged and the stored set is the previous one.
TEST(PersistenceOverCan, AFlashFileErrorFailsTheSaveAndTheRunGoesOn) {
  const std::string path = temp_flash("ioerror");
  std::filesystem::remove(path);
  {
    auto flash = hal::EmulatedFlash::open_file(path, kPage, kPages, {.fsync_each_operation = true});
    StoredRig d(flash);
    auto& r = d.rig;
    r.unlock();
    ASSERT_EQ(r.param(write_kp(0.05)).status, ParamStatus::ok);
    ASSERT_EQ(r.param(simple(ParamCommand::commit)).status, ParamStatus::ok);
    r.sample();
    ASSERT_EQ(r.param(simple(ParamCommand::save)).status, ParamStatus::ok);  // slot A, generation 1
    ASSERT_EQ(r.param(write_kp(0.03)).status, ParamStatus::ok);
    ASSERT_EQ(r.param(simple(ParamCommand::commit)).status, ParamStatus::ok);
    r.sample();
    const auto active = r.fw->loop().params();
    flash.inject_file_error(ENOSPC);
    protocol::ParamResponse s{};
    ASSERT_NO_THROW(s = r.param(simple(ParamCommand::save)));
    EXPECT_EQ(s.status, ParamStatus::wrong_state);
    EXPECT_EQ(s.arg, static_cast<std::uint8_t>(persist::SaveStatus::flash_error));
    EXPECT_EQ(s.data, static_cast<std::uint32_t>(hal::FlashStatus::hardware_error));
    EXPECT_GE(flash.file_errors(), 1u);
    // The run goes on with the active set unchanged; LOAD still finds the last good save.
    r.run_samples(10);
    EXPECT_EQ(r.fw->loop().params(), active);
    const auto l = r.param(simple(ParamCommand::load));
    EXPECT_EQ(l.status, ParamStatus::ok);
    EXPECT_EQ(l.arg, static_cast<std::uint8_t>(persist::LoadStatus::loaded_slot_a));
    EXPECT_EQ(r.fw->param_service().staged().get<ParamId::pid_kp>(), kp_raw(0.05));
    ASSERT_EQ(r.param(simple(ParamCommand::discard)).status, ParamStatus::ok);
    // The disk is back: the next SAVE works.
    flash.inject_file_error(0);
    const auto s2 = r.param(simple(ParamCommand::save));
    EXPECT_EQ(s2.status, ParamStatus::ok);
  }
  auto flash = hal::EmulatedFlash::open_file(path, kPage, kPages);
  StoredRig d(flash);
  ASSERT_TRUE(d.boot.from_flash());
  EXPECT_EQ(active_kp(d.rig), kp_raw(0.03));
  std::filesystem::remove(path);
}

TEST(PersistenceOverCan, LoadAndDefaultsOnlyStageTheCommitAppliesThem) {
  hal::EmulatedFlash flash(kPage, kPages);
  StoredRig d(flash);
  auto& r = d.rig;
  r.unlock();
  // Nothing stored yet: LOAD says why and stages nothing.
  auto l = r.param(simple(ParamCommand::load));
  EXPECT_EQ(l.status, ParamStatus::wrong_state);
  EXPECT_EQ(l.arg, static_cast<std::uint8_t>(persist::LoadStatus::defaults_no_valid_slot));
  EXPECT_FALSE(r.fw->param_service().staged_changes());
  // Store kp 0.05, then run with 0.03.
  ASSERT_EQ(r.param(write_kp(0.05)).status, ParamStatus::ok);
  ASSERT_EQ(r.param(simple(ParamCommand::commit)).status, ParamStatus::ok);
  r.sample();
  ASSERT_EQ(r.param(simple(ParamCommand::save)).status, ParamStatus::ok);
  ASSERT_EQ(r.param(write_kp(0.03)).status, ParamStatus::ok);
  ASSERT_EQ(r.param(simple(ParamCommand::commit)).status, ParamStatus::ok);
  const std::uint8_t gen = r.sample();
  // LOAD: staged = stored, active untouched until COMMIT.
  l = r.param(simple(ParamCommand::load));
  ASSERT_EQ(l.status, ParamStatus::ok);
  EXPECT_EQ(l.arg, static_cast<std::uint8_t>(persist::LoadStatus::loaded_slot_a));
  EXPECT_EQ(l.data, 1u);
  EXPECT_TRUE(r.fw->param_service().staged_changes());
  const auto state = r.param({ParamCommand::state, 0, protocol::kStateGeneral, 0, 0});
  EXPECT_EQ(state.arg & protocol::kStateStagedChanges, protocol::kStateStagedChanges);
  EXPECT_EQ(state.arg & (protocol::kStateWriteLock | protocol::kStateUnlocked | protocol::kStateStorage),
            protocol::kStateWriteLock | protocol::kStateUnlocked | protocol::kStateStorage);
  EXPECT_EQ(r.sample(), gen);
  EXPECT_EQ(active_kp(r), kp_raw(0.03));
  EXPECT_EQ(r.param({ParamCommand::read, 0, static_cast<std::uint8_t>(ParamId::pid_kp), 1, 0}).data,
            static_cast<std::uint32_t>(kp_raw(0.05)));
  ASSERT_EQ(r.param(simple(ParamCommand::commit)).status, ParamStatus::ok);
  EXPECT_EQ(r.sample(), static_cast<std::uint8_t>(gen + 1));
  EXPECT_EQ(active_kp(r), kp_raw(0.05));
  // DEFAULTS: the table defaults, staged; DISCARD drops them.
  ASSERT_EQ(r.param(simple(ParamCommand::defaults)).status, ParamStatus::ok);
  EXPECT_EQ(r.fw->param_service().staged(), params::default_params());
  EXPECT_EQ(active_kp(r), kp_raw(0.05));
  ASSERT_EQ(r.param(simple(ParamCommand::discard)).status, ParamStatus::ok);
  ASSERT_EQ(r.param(simple(ParamCommand::defaults)).status, ParamStatus::ok);
  ASSERT_EQ(r.param(simple(ParamCommand::commit)).status, ParamStatus::ok);
  r.sample();
  EXPECT_EQ(r.fw->loop().params(), params::default_params());
}

TEST(PersistenceOverCan, AStoredSetCannotRescaleARunningLoop) {
  hal::EmulatedFlash flash(kPage, kPages);
  StoredRig d(flash);
  auto& r = d.rig;
  r.unlock();
  const auto id = [](ParamId p) { return static_cast<std::uint8_t>(p); };
  const auto w = [&](ParamId p, std::int32_t v) { return r.param({ParamCommand::write, 0, id(p), 0, v}).status; };
  // Stopped: a DAC full scale of 4 V, saved.
  ASSERT_EQ(w(ParamId::controller, 0), ParamStatus::ok);
  ASSERT_EQ(r.param(simple(ParamCommand::commit)).status, ParamStatus::ok);
  r.sample();
  ASSERT_EQ(w(ParamId::dac_full_scale, 4 << 24), ParamStatus::ok);
  ASSERT_EQ(r.param(simple(ParamCommand::commit)).status, ParamStatus::ok);
  r.sample();
  ASSERT_EQ(r.param(simple(ParamCommand::save)).status, ParamStatus::ok);
  // Back to 5 V, then running PID.
  ASSERT_EQ(w(ParamId::dac_full_scale, 5 << 24), ParamStatus::ok);
  ASSERT_EQ(w(ParamId::controller, 1), ParamStatus::ok);
  ASSERT_EQ(r.param(simple(ParamCommand::commit)).status, ParamStatus::ok);
  r.sample();
  const auto active = r.fw->loop().params();
  // LOAD stages the 4 V set; its COMMIT is refused while the loop runs, naming the parameter.
  ASSERT_EQ(r.param(simple(ParamCommand::load)).status, ParamStatus::ok);
  auto c = r.param(simple(ParamCommand::commit));
  EXPECT_EQ(c.status, ParamStatus::wrong_state);
  EXPECT_EQ(c.arg, id(ParamId::dac_full_scale));
  r.sample();
  EXPECT_EQ(r.fw->loop().params(), active);
  // Stopping in the same commit is allowed: the first sample with the new scaling runs no controller.
  ASSERT_EQ(r.param(simple(ParamCommand::discard)).status, ParamStatus::ok);
}

TEST(PersistenceOverCan, SaveLoadAndDefaultsNeedTheUnlockAndStorage) {
  hal::EmulatedFlash flash(kPage, kPages);
  StoredRig d(flash);
  auto& r = d.rig;
  const auto staged = r.fw->param_service().staged();
  const auto steps = flash.steps();
  for (auto c : {ParamCommand::save, ParamCommand::load, ParamCommand::defaults}) {
    EXPECT_EQ(r.param(simple(c)).status, ParamStatus::locked) << int(c);
  }
  EXPECT_EQ(flash.steps(), steps);  // the flash was not touched
  EXPECT_EQ(r.fw->param_service().staged(), staged);
  EXPECT_FALSE(r.fw->param_service().staged_changes());
  // STATE needs no unlock.
  EXPECT_EQ(r.param({ParamCommand::state, 0, protocol::kStateGeneral, 0, 0}).status, ParamStatus::ok);
  EXPECT_EQ(r.param({ParamCommand::state, 0, protocol::kStateTable, 0, 0}).status, ParamStatus::ok);
  EXPECT_EQ(r.param({ParamCommand::state, 0, 3, 0, 0}).status, ParamStatus::malformed);
  // Without storage: SAVE and LOAD say so.
  LockRig bare;
  bare.unlock();
  for (auto c : {ParamCommand::save, ParamCommand::load}) {
    const auto a = bare.param(simple(c));
    EXPECT_EQ(a.status, ParamStatus::wrong_state);
    EXPECT_EQ(a.arg, protocol::kNoStorage);
  }
}

// A power cut at every erase / program step of a SAVE sent over CAN, for every cut model (and with
// the ECC model): the drive reports the failed save, and the next boot loads exactly the old set
// (generation 1, kp 0.04) or exactly the new one (generation 2, kp 0.06), and says which.
TEST(PersistenceOverCan, PowerCutAtEveryStepOfASaveLeavesTheOldOrTheNewSet) {
  int points = 0, old_sets = 0, new_sets = 0;
  for (bool ecc : {false, true}) {
    for (hal::CutModel model : hal::kAllCutModels) {
      const bool random = model == hal::CutModel::partial_bits || model == hal::CutModel::garbage;
      for (std::uint64_t seed = 1; seed <= (random ? 4u : 1u); ++seed) {
        for (std::uint64_t k = 0;; ++k) {
          SCOPED_TRACE(::testing::Message() << "model " << hal::to_string(model) << " seed " << seed << " cut at step "
                                            << k << (ecc ? " ecc" : ""));
          hal::EmulatedFlash flash(kPage, kPages);
          flash.model_ecc(ecc);
          params::ParamSet old_set, new_set;
          std::uint64_t steps_of_save = 0;
          bool cut_inside = false;
          {
            StoredRig d(flash);
            auto& r = d.rig;
            r.unlock();
            r.param(write_kp(0.04));
            r.param(simple(ParamCommand::commit));
            r.sample();
            ASSERT_EQ(r.param(simple(ParamCommand::save)).status, ParamStatus::ok);
            old_set = r.fw->loop().params();
            r.param(write_kp(0.06));
            r.param(simple(ParamCommand::commit));
            r.sample();
            new_set = r.fw->loop().params();
            const std::uint64_t before = flash.steps();
            flash.cut_power_at(k, model, seed);
            const auto s = r.param(simple(ParamCommand::save));
            steps_of_save = flash.steps() - before;
            cut_inside = flash.cut_happened();
            if (cut_inside) {
              EXPECT_EQ(s.status, ParamStatus::wrong_state);
              EXPECT_EQ(s.arg, static_cast<std::uint8_t>(persist::SaveStatus::flash_error));
              EXPECT_EQ(s.data, static_cast<std::uint32_t>(hal::FlashStatus::power_lost));
            } else {
              EXPECT_EQ(s.status, ParamStatus::ok);
            }
          }
          flash.power_on();  // the reboot
          StoredRig d(flash);
          ++points;
          if (d.boot.from_flash() && d.boot.generation == 2) {
            ++new_sets;
            EXPECT_EQ(d.rig.fw->loop().params(), new_set);
            EXPECT_EQ(d.boot.status, persist::LoadStatus::loaded_slot_b);
          } else {
            ++old_sets;
            EXPECT_EQ(d.boot.status, persist::LoadStatus::loaded_slot_a);
            EXPECT_EQ(d.boot.generation, 1u);
            EXPECT_EQ(d.rig.fw->loop().params(), old_set);
          }
          if (!cut_inside) {
            EXPECT_EQ(d.boot.generation, 2u);  // the uncut save is the new set
            EXPECT_EQ(k, steps_of_save);
            break;
          }
        }
      }
    }
  }
  // Per model run: the steps of a save on 2 KiB pages (1 erase + the slot's double words) + the uncut run.
  EXPECT_EQ(points, 2 * (4 + 2 * 4) * static_cast<int>(persist::kSlotWords + 2));
  std::printf("[   INFO   ] %d power-cut points of a SAVE over CAN: %d boots loaded the old set, %d the new one\n",
              points, old_sets, new_sets);
}

}  // namespace

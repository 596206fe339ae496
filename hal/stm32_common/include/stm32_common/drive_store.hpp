// Parameter persistence of the STM32 images (docs/persistence.md, "On the MCU images"): the
// two-slot store (persist::ParamStore with the loop's validation, app::StoreAdapter) on the flash
// driver, slots A and B in bank-2 pages 123 and 124 (0x0807D800, 0x0807E000; one 2 KiB page per
// slot: a slot is 168 B, programmed as 21 double words).
//
// Boot: before the sample timer starts, boot() loads the newest valid slot and stages it on the
// loop (the first sample interrupt swaps it in, as a COMMIT would), or keeps the table defaults
// when no slot is loadable; STATE which = 1 answers the load status and generation (a refused
// slot says why: defaults_table_changed for a slot of another parameter table - its table hash
// differs -, defaults_inconsistent for a set the loop's validation refuses, defaults_no_valid_slot
// for an empty or torn pair). With option bytes that do not give the assumed flash map
// (flash_map_as_assumed) no storage is attached: boot status defaults_flash_error, SAVE / LOAD
// answered "no storage".
//
// SAVE policy: accepted while the loop runs. The save erases and programs bank 2 only; the code,
// the vectors and every constant the sample interrupt reads are in bank 1 (the linker scripts end
// FLASH at 0x08040000), and both parts read bank 1 while bank 2 is erased or programmed
// (read-while-write between the banks), so the 10 kHz interrupt is neither masked nor stalled: it
// preempts the background's busy-wait on FLASH_SR like any other background code. The background
// itself is busy for one page erase + 21 double words (up to ~42 ms worst case): one HEARTBEAT may
// be up to that late, and CAN frames arriving meanwhile wait in RX FIFO 0 (3 elements; more are
// counted as lost by the driver, never answered twice).
#pragma once

#include <cstdint>

#include "app/store_adapter.hpp"
#include "persist/param_store.hpp"
#include "persist/store_status.hpp"
#include "stm32_common/drive_lock.hpp"
#include "stm32_common/flash.hpp"

namespace hddservo::stm32 {

inline constexpr std::uint32_t kParamStoreFirstPage = 123;  // of bank 2: slot A, then slot B
inline constexpr std::uint32_t kParamStorePages = 2;
static_assert(kParamStoreFirstPage + kParamStorePages <= kLockStoreFirstPage, "the slots overlap the lock store");
static_assert(persist::kSlotBytes <= 2048, "a slot no longer fits one 2 KiB page");

template <class Regs = FlashRegs, class Word = volatile std::uint32_t>
class DriveStore {
 public:
  using Flash = StmFlash<Regs, Word>;
  using Adapter = app::StoreAdapter<Flash>;
  struct Where {
    Regs* regs;
    Word* slots;  // slot A's page, memory-mapped
    std::uint32_t first_page;
    FlashBankLayout layout;
    const volatile std::uint32_t* ecc_errors;
  };
  static Where on_chip(FlashBankLayout layout) {
    return {reinterpret_cast<Regs*>(kFlashRegsBase),
            reinterpret_cast<Word*>(kFlashBank2 + kParamStoreFirstPage * 2048u), kParamStoreFirstPage, layout,
            &g_flash_ecc_errors};
  }

  explicit DriveStore(const Where& w)
      : regs_(w.regs),
        layout_(w.layout),
        flash_({w.regs, w.slots, w.first_page, kParamStorePages, w.layout, w.ecc_errors}),
        adapter_(flash_) {}
  DriveStore(const DriveStore&) = delete;
  DriveStore& operator=(const DriveStore&) = delete;

  // Background context, once at boot, before the sample timer starts (App: drive::ServoApp of a
  // board whose Storage is Adapter). Returns the load status STATE reports.
  template <class App>
  persist::LoadStatus boot(App& app) {
    status_ = persist::LoadStatus::defaults_flash_error;
    generation_ = 0;
    if (flash_map_as_assumed(regs_, layout_)) {
      const persist::LoadResult r = adapter_.store().load();
      slot_state_[0] = r.slot[0].state;
      slot_state_[1] = r.slot[1].state;
      status_ = r.status;
      // load() ran the loop's own validation on the set (app::StageCheck): stage() takes it.
      if (r.from_flash() && app.loop().stage(r.set).ok()) {
        generation_ = r.generation;
      } else if (r.from_flash()) {
        status_ = persist::LoadStatus::defaults_inconsistent;
      }
      app.set_storage(&adapter_);
    }
    app.params().set_boot_info(status_, generation_);
    return status_;
  }

  persist::LoadStatus boot_status() const { return status_; }
  std::uint32_t boot_generation() const { return generation_; }
  persist::SlotState boot_slot_state(persist::Slot s) const { return slot_state_[s == persist::Slot::b ? 1 : 0]; }
  Adapter& adapter() { return adapter_; }
  Flash& flash() { return flash_; }

 private:
  Regs* regs_;
  FlashBankLayout layout_;
  Flash flash_;
  Adapter adapter_;
  persist::LoadStatus status_ = persist::LoadStatus::defaults_flash_error;
  std::uint32_t generation_ = 0;
  persist::SlotState slot_state_[2] = {persist::SlotState::empty, persist::SlotState::empty};
};

}  // namespace hddservo::stm32

// The write lock of the STM32 images (docs/security.md): locked by default. At boot the drive
// reads its key and id from the provisioned key page, mounts the lock's flash store (the nonce
// epoch and the persisted failure count, app/flash_lock_store.hpp) and begins the unlock session
// with the chip's RNG output where it has one (G474; the G0B1 has no RNG: the epoch alone keeps
// challenges from repeating). A drive without a valid key page, or whose store cannot be read,
// keeps the session not ready: every challenge is refused and every write stays locked.
// Only a build configured with -DHDDSERVO_BENCH_OPEN=ON links no session and answers every
// security request "open" (a bench: never a deployed drive).
//
// Flash map, bank 2 of the 512 KiB parts (0x08040000, 2 KiB pages; the code stays in bank 1,
// hal/cortex_m/ld, so programming these pages never stalls the sample interrupt's fetches):
//   bank-2 pages 123, 124   the parameter store's slots A and B (0x0807D800, drive_store.hpp)
//   bank-2 pages 125, 126   the lock store (0x0807E800)
//   bank-2 page 127         the key page (0x0807F800), written only by scripts/provision-key
#pragma once

#include <cstdint>

#include "app/flash_lock_store.hpp"
#include "app/provisioned_key.hpp"
#include "security/ct.hpp"
#include "security/unlock.hpp"
#include "stm32_common/flash.hpp"

#ifndef HDDSERVO_BENCH_OPEN
#define HDDSERVO_BENCH_OPEN 0
#endif

namespace hddservo::stm32 {

inline constexpr bool kBenchOpen = HDDSERVO_BENCH_OPEN != 0;

inline constexpr std::uintptr_t kFlashBank2 = 0x08040000u;
inline constexpr std::uintptr_t kFlashRegsBase = 0x40022000u;
inline constexpr std::uint32_t kLockStoreFirstPage = 125;  // of bank 2
inline constexpr std::uint32_t kKeyPage = 127;             // of bank 2
inline constexpr std::uintptr_t kKeyPageAddress = kFlashBank2 + kKeyPage * 2048u;

// The key page's first bytes (a memory-mapped read).
inline app::ProvisionedKey read_key_page(const volatile std::uint8_t* page, bool& ok) {
  std::uint8_t bytes[app::kKeyPageBytes];
  for (std::size_t i = 0; i < app::kKeyPageBytes; ++i) bytes[i] = page[i];
  app::ProvisionedKey k;
  ok = app::read_provisioned_key(bytes, k);
  return k;
}

template <class App, class Regs = FlashRegs>
class DriveLock {
 public:
  using Flash = StmFlash<Regs>;
  struct Where {
    Regs* regs;
    volatile std::uint32_t* store;     // the lock store's first page, memory-mapped
    const volatile std::uint8_t* key;  // the key page
    std::uint32_t store_first_page;    // in bank 2
    FlashBankLayout layout;
    const volatile std::uint32_t* ecc_errors;  // the NMI's ECC double-error count (flash.hpp)
  };
  static Where on_chip(FlashBankLayout layout) {
    return {reinterpret_cast<Regs*>(kFlashRegsBase),
            reinterpret_cast<volatile std::uint32_t*>(kFlashBank2 + kLockStoreFirstPage * 2048u),
            reinterpret_cast<const volatile std::uint8_t*>(kKeyPageAddress),
            kLockStoreFirstPage,
            layout,
            &g_flash_ecc_errors};
  }

  explicit DriveLock(const Where& w)
      : provisioned_(read_key_page(w.key, key_ok_)),
        flash_({w.regs, w.store, w.store_first_page, 2, w.layout, w.ecc_errors}),
        store_(flash_, 0),
        session_(provisioned_.key, provisioned_.device_id) {
    security::secure_zero(provisioned_.key.bytes.data(), provisioned_.key.bytes.size());
  }

  // Background context, once at boot before the sample timer starts. The session is attached in
  // any case (without it writes would be open); false: it stays not ready (locked).
  bool attach(App& app, std::uint64_t entropy) {
    app.set_write_lock(&session_);
    ready_ = key_ok_ && store_.mount() && session_.begin(store_.epochs(), entropy) &&
             session_.attach_failure_store(store_.failures(), app.now_ms());
    return ready_;
  }
  bool key_provisioned() const { return key_ok_; }
  bool ready() const { return ready_; }
  security::UnlockSession& session() { return session_; }

 private:
  bool key_ok_ = false;
  bool ready_ = false;
  app::ProvisionedKey provisioned_;
  Flash flash_;
  app::FlashLockStore<Flash> store_;
  security::UnlockSession session_;
};

}  // namespace hddservo::stm32

// The STM32G4/G0 main-flash controller (RM0440 / RM0444, "FLASH"): a hal::Flash over a region
// of whole pages in flash bank 2, so that programming and erasing it never stalls instruction
// fetch from bank 1, where the code and the vectors are (read-while-write between the banks:
// G474 with DBANK = 1, the default; G0B1 512 KiB, always dual bank). Register block and
// memory-mapped region are pointers (target: the part; host tests: fakes), so this is testable
// against a register fake (tests/mcu_drivers/test_flash.cpp).
//
// Field layout, from ST's CMSIS headers (stm32g474xx.h, stm32g0b1xx.h):
//   KEYR 0x08: 0x45670123 then 0xCDEF89AB unlocks CR;  CR 0x14: PG 0, PER 1, PNB from bit 3 (G4 7
//   bits, G0 10 bits), BKER (G4 bit 11, G0 bit 13), STRT 16, LOCK 31;  SR 0x10: OPERR 1,
//   PROGERR 3, WRPERR 4, PGAERR 5, SIZERR 6, PGSERR 7, MISERR 8, FASTERR 9 (write 1 to clear),
//   BSY 16 (G0: BSY1 16, BSY2 17, CFGBSY 18). Bank-2 page numbers in PNB: G4 0-127 with BKER,
//   G0B1 256-383 with BKER.
//   ECCR 0x18 (G4: ADDR_ECC 0-18 byte offset in the bank, BK_ECC 21, SYSF_ECC 22, ECCIE 24, ECCC 30,
//   ECCD 31; G0B1: bank 1, ADDR_ECC 0-14 double-word index), ECC2R 0x1C (G0B1 bank 2, same fields;
//   reserved on the G4), OPTR 0x20 (G4 DBANK 22; G0B1 nSWAP_BANK 20, DUAL_BANK 21).
// Programming: one double word per PG operation, two 32-bit writes (low word first); a word
// that is not erased is refused before the part would set PROGERR. On the G4 the data cache is
// off during every erase / program and reset after it (DCRST), as ST's HAL does: the cache would
// otherwise keep lines of the page as they were before (the verify and the next load read them).
// ECC: a double word whose programming or erase was cut by a power loss can hold data that does
// not match its ECC bits; reading it is an ECC double error (ECCD), which raises an NMI. The
// images' NMI handler (on_flash_ecc_nmi below) clears an ECCD of bank 2 - data only, no code
// there - and counts it; read() compares that count around every double word and reports
// hardware_error for a word that raised one (the stores treat it as unreadable, as hal/file_flash's
// ECC model does), instead of a reset loop on a torn word.
// Background context only: an erase takes up to 40 ms, a double word up to ~90 us (datasheets);
// every wait is bounded (kMaxPolls) and ends in hardware_error. Nothing here masks interrupts.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/flash.hpp"
#include "stm32_common/mmio.hpp"

namespace hddservo::stm32 {

struct FlashRegs {
  volatile std::uint32_t ACR;      // 0x00
  volatile std::uint32_t PDKEYR;   // 0x04 (G4; reserved on the G0)
  volatile std::uint32_t KEYR;     // 0x08
  volatile std::uint32_t OPTKEYR;  // 0x0C
  volatile std::uint32_t SR;       // 0x10
  volatile std::uint32_t CR;       // 0x14
  volatile std::uint32_t ECCR;     // 0x18
  volatile std::uint32_t ECC2R;    // 0x1C (G0B1 bank 2; reserved on the G4)
  volatile std::uint32_t OPTR;     // 0x20
};

namespace flash_bits {
inline constexpr std::uint32_t kKey1 = 0x45670123u;
inline constexpr std::uint32_t kKey2 = 0xCDEF89ABu;
inline constexpr std::uint32_t kCrPg = 1u << 0;
inline constexpr std::uint32_t kCrPer = 1u << 1;
inline constexpr std::uint32_t kCrPnbPos = 3;
inline constexpr std::uint32_t kCrStrt = 1u << 16;
inline constexpr std::uint32_t kCrLock = 1u << 31;
inline constexpr std::uint32_t kSrOperr = 1u << 1;
inline constexpr std::uint32_t kSrProgerr = 1u << 3;
inline constexpr std::uint32_t kSrWrperr = 1u << 4;
inline constexpr std::uint32_t kSrPgaerr = 1u << 5;
inline constexpr std::uint32_t kSrSizerr = 1u << 6;
inline constexpr std::uint32_t kSrPgserr = 1u << 7;
inline constexpr std::uint32_t kSrMiserr = 1u << 8;
inline constexpr std::uint32_t kSrFasterr = 1u << 9;
inline constexpr std::uint32_t kSrErrors =
    kSrOperr | kSrProgerr | kSrWrperr | kSrPgaerr | kSrSizerr | kSrPgserr | kSrMiserr | kSrFasterr;
inline constexpr std::uint32_t kAcrDcen = 1u << 10;    // G4 data cache enable (the G0 has none)
inline constexpr std::uint32_t kAcrDcrst = 1u << 12;   // G4 data cache reset (only with DCEN = 0)
inline constexpr std::uint32_t kEccrEccie = 1u << 24;  // G4 ECCIE, G0 ECCCIE: the only rw bit kept
inline constexpr std::uint32_t kEccrEccc = 1u << 30;
inline constexpr std::uint32_t kEccrEccd = 1u << 31;
inline constexpr std::uint32_t kG4EccrBank2 = 1u << 21;  // BK_ECC
inline constexpr std::uint32_t kG4EccrSysf = 1u << 22;   // SYSF_ECC
inline constexpr std::uint32_t kG4OptrDbank = 1u << 22;
inline constexpr std::uint32_t kG0OptrNswapBank = 1u << 20;
inline constexpr std::uint32_t kG0OptrDualBank = 1u << 21;
}  // namespace flash_bits

// One chip's bank-2 geometry (stm32g4/chip.hpp, stm32g0/chip.hpp give theirs).
struct FlashBankLayout {
  std::uint32_t bank2_first_pnb;  // PNB of bank 2's page 0: G4 0, G0B1 256
  std::uint32_t pnb_mask;         // the PNB field's width, unshifted: G4 0x7F, G0 0x3FF
  std::uint32_t bker;             // CR bit selecting bank 2: G4 1 << 11, G0 1 << 13
  std::uint32_t busy;             // SR busy bits: G4 BSY, G0 BSY1 | BSY2 | CFGBSY
  bool ecc_bank2_in_ecc2r;        // G0B1: bank 2's ECC errors in ECC2R; G4: ECCR with BK_ECC
  std::uint32_t optr_required;    // OPTR bits that must read 1 for this map (2 KiB pages, bank 2 at
                                  // 0x08040000, not swapped): G4 DBANK, G0B1 DUAL_BANK | nSWAP_BANK
  bool data_cache;                // G4: ART data cache (ACR DCEN), off while programming, reset after
};
inline constexpr FlashBankLayout kG4FlashBanks{0u, 0x7Fu, 1u << 11, 1u << 16, false, flash_bits::kG4OptrDbank, true};
inline constexpr FlashBankLayout kG0FlashBanks{256u,     0x3FFu,
                                               1u << 13, (1u << 16) | (1u << 17) | (1u << 18),
                                               true,     flash_bits::kG0OptrDualBank | flash_bits::kG0OptrNswapBank,
                                               false};

// The option bytes give the flash map the drivers assume (G474 with DBANK = 0 has one bank of
// 4 KiB pages: programming would stall the code's fetches, and bank 2's addresses mean other pages).
template <class Regs>
bool flash_map_as_assumed(const Regs* regs, const FlashBankLayout& l) {
  return (static_cast<std::uint32_t>(regs->OPTR) & l.optr_required) == l.optr_required;
}

// The flash part of the NMI handler: true if the NMI was an ECC double error in bank 2 (only the
// stores' data pages and the key page are there, never code), which is cleared and counted in
// `errors` (what StmFlash::read compares); the interrupted read then gets hardware_error and the
// program goes on. false: not ours (an ECC error in bank 1 or system memory, or another NMI
// source) - the caller goes to the safe state.
template <class Regs>
bool on_flash_ecc_nmi(Regs* regs, const FlashBankLayout& l, volatile std::uint32_t& errors) {
  namespace fb = flash_bits;
  if (l.ecc_bank2_in_ecc2r) {
    const std::uint32_t v = regs->ECC2R;
    if ((v & fb::kEccrEccd) == 0u) return false;
    regs->ECC2R = (v & fb::kEccrEccie) | fb::kEccrEccd;  // rc_w1: clears ECCD only
  } else {
    const std::uint32_t v = regs->ECCR;
    if ((v & fb::kEccrEccd) == 0u || (v & fb::kG4EccrBank2) == 0u || (v & fb::kG4EccrSysf) != 0u) return false;
    regs->ECCR = (v & fb::kEccrEccie) | fb::kEccrEccd;
  }
  errors = errors + 1u;  // one writer: the NMI
  return true;
}

// The images' count of bank-2 ECC double errors (their NMI handler's `errors`); readable over SWD.
inline volatile std::uint32_t g_flash_ecc_errors = 0;

// Makes a pending NMI of the last flash read be taken before the next instruction.
inline void flash_read_fence() {
#if defined(__arm__)
  __asm volatile("dsb 0xF\n isb 0xF" ::: "memory");
#endif
}

// Word: how a 32-bit word of the memory-mapped region is accessed (the part: volatile memory;
// the power-cut fakes: a type that sees each write, tests/mcu_drivers/flash_fake.hpp).
template <class Regs = FlashRegs, class Word = volatile std::uint32_t>
class StmFlash {
 public:
  static constexpr std::uint32_t kMaxPolls = 4'000'000;  // > 40 ms of polling at 170 MHz
  struct Config {
    Regs* regs = nullptr;
    Word* region = nullptr;        // the region's first byte in the memory map
    std::uint32_t first_page = 0;  // the region's first page, in bank 2
    std::uint32_t page_count = 0;
    FlashBankLayout layout{};
    const volatile std::uint32_t* ecc_errors = nullptr;  // on_flash_ecc_nmi's count (null: no ECC check)
  };
  static constexpr std::uint32_t kPageBytes = 2048;  // both parts

  explicit StmFlash(const Config& c) : c_(c) {}

  std::uint32_t page_size() const { return kPageBytes; }
  std::uint32_t page_count() const { return c_.page_count; }

  hal::FlashStatus erase(std::uint32_t page) {
    if (page >= c_.page_count) return hal::FlashStatus::out_of_range;
    if (!begin()) return end(hal::FlashStatus::hardware_error);
    const std::uint32_t pnb = (c_.layout.bank2_first_pnb + c_.first_page + page) & c_.layout.pnb_mask;
    const std::uint32_t select = flash_bits::kCrPer | (pnb << flash_bits::kCrPnbPos) | c_.layout.bker;
    reg_modify(c_.regs->CR, flash_bits::kCrPg | (c_.layout.pnb_mask << flash_bits::kCrPnbPos), select);
    reg_set(c_.regs->CR, flash_bits::kCrStrt);
    const bool done = wait_bits(c_.regs->SR, c_.layout.busy, 0u, kMaxPolls);
    reg_clear(c_.regs->CR, flash_bits::kCrPer | c_.layout.bker);
    return end(done ? status_of(c_.regs->SR) : hal::FlashStatus::hardware_error);
  }

  hal::FlashStatus program(std::uint32_t offset, const std::uint64_t* words, std::size_t n) {
    if (offset % hal::kWordBytes != 0) return hal::FlashStatus::unaligned;
    if (!inside(offset, n)) return hal::FlashStatus::out_of_range;
    if (!begin()) return end(hal::FlashStatus::hardware_error);
    for (std::size_t i = 0; i < n; ++i) {
      Word* at = c_.region + (offset / 4u) + 2u * i;
      std::uint64_t old = 0;
      if (!read_word(at, old)) return end(hal::FlashStatus::hardware_error);
      if (old != hal::kErasedWord) return end(hal::FlashStatus::not_erased);
      reg_set(c_.regs->CR, flash_bits::kCrPg);
      at[0] = static_cast<std::uint32_t>(words[i]);  // low word first: the part starts on the second
      at[1] = static_cast<std::uint32_t>(words[i] >> 32);
      const bool done = wait_bits(c_.regs->SR, c_.layout.busy, 0u, kMaxPolls);
      reg_clear(c_.regs->CR, flash_bits::kCrPg);
      const hal::FlashStatus s = done ? status_of(c_.regs->SR) : hal::FlashStatus::hardware_error;
      if (s != hal::FlashStatus::ok) return end(s);
    }
    return end(hal::FlashStatus::ok);
  }

  hal::FlashStatus read(std::uint32_t offset, std::uint64_t* out, std::size_t n) const {
    if (offset % hal::kWordBytes != 0) return hal::FlashStatus::unaligned;
    if (!inside(offset, n)) return hal::FlashStatus::out_of_range;
    for (std::size_t i = 0; i < n; ++i) {
      if (!read_word(c_.region + (offset / 4u) + 2u * i, out[i])) return hal::FlashStatus::hardware_error;
    }
    return hal::FlashStatus::ok;
  }

  const Config& config() const { return c_; }

 private:
  // One double word; false if reading it raised an ECC double error (the NMI counted it).
  bool read_word(const Word* at, std::uint64_t& out) const {
    const std::uint32_t before = c_.ecc_errors != nullptr ? *c_.ecc_errors : 0u;
    const std::uint32_t lo = static_cast<std::uint32_t>(at[0]);
    const std::uint32_t hi = static_cast<std::uint32_t>(at[1]);
    flash_read_fence();
    out = static_cast<std::uint64_t>(lo) | (static_cast<std::uint64_t>(hi) << 32);
    return c_.ecc_errors == nullptr || *c_.ecc_errors == before;
  }

  bool inside(std::uint32_t offset, std::size_t n) const {
    const std::uint64_t end_byte = std::uint64_t{offset} + std::uint64_t{n} * hal::kWordBytes;
    return end_byte <= std::uint64_t{c_.page_count} * kPageBytes;
  }
  // Unlocked, idle, old error flags cleared.
  bool begin() {
    if ((c_.regs->CR & flash_bits::kCrLock) != 0u) {
      c_.regs->KEYR = flash_bits::kKey1;
      c_.regs->KEYR = flash_bits::kKey2;
      if ((c_.regs->CR & flash_bits::kCrLock) != 0u) return false;  // a wrong sequence locks until reset
    }
    if (!wait_bits(c_.regs->SR, c_.layout.busy, 0u, kMaxPolls)) return false;
    c_.regs->SR = flash_bits::kSrErrors;
    if (c_.layout.data_cache) {
      const std::uint32_t acr = c_.regs->ACR;
      dcache_was_on_ = (acr & flash_bits::kAcrDcen) != 0u;
      if (dcache_was_on_) c_.regs->ACR = acr & ~flash_bits::kAcrDcen;
    }
    return true;
  }
  hal::FlashStatus end(hal::FlashStatus s) {
    c_.regs->SR = flash_bits::kSrErrors;
    reg_set(c_.regs->CR, flash_bits::kCrLock);
    if (c_.layout.data_cache && dcache_was_on_) {
      reg_set(c_.regs->ACR, flash_bits::kAcrDcrst);
      reg_clear(c_.regs->ACR, flash_bits::kAcrDcrst);
      reg_set(c_.regs->ACR, flash_bits::kAcrDcen);
      dcache_was_on_ = false;
    }
    return s;
  }
  static hal::FlashStatus status_of(std::uint32_t sr) {
    if ((sr & flash_bits::kSrProgerr) != 0u) return hal::FlashStatus::not_erased;
    if ((sr & (flash_bits::kSrPgaerr | flash_bits::kSrSizerr)) != 0u) return hal::FlashStatus::unaligned;
    if ((sr & flash_bits::kSrErrors) != 0u) return hal::FlashStatus::hardware_error;
    return hal::FlashStatus::ok;
  }

  Config c_;
  bool dcache_was_on_ = false;
};

static_assert(hal::Flash<StmFlash<FlashRegs>>);

}  // namespace hddservo::stm32

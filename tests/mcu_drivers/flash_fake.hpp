// A register fake of the STM32G4/G0 FLASH controller for the persistence tests: the key sequence
// unlocks CR, PER + STRT erases the bank-2 page PNB selects, the two 32-bit writes of a PG
// operation program one double word (low word first, the high word starts it), a double word
// whose data does not match its ECC bits raises the ECC NMI when read (ECCR / ECC2R as the layout
// says, then stm32::on_flash_ecc_nmi, the images' handler). Power cuts: cut_power_at(k, model)
// lets k more steps (erases and double-word programs) complete and leaves step k as the
// hal::CutModel says (the same models as hal/file_flash); from then on the controller is dead
// (every write ignored, SR shows an error) until reboot(), the power coming back.
#pragma once

#include <cstdint>
#include <vector>

#include "file_flash/emulated_flash.hpp"
#include "stm32_common/flash.hpp"

namespace fakes {

namespace fb = hddservo::stm32::flash_bits;

class FlashController;

// One 32-bit word of the memory-mapped region: every access goes to the controller.
class FlashWord {
 public:
  FlashWord(FlashController* c, std::uint32_t index) : c_(c), index_(index) {}
  inline FlashWord& operator=(std::uint32_t v);
  inline operator std::uint32_t() const;

 private:
  FlashController* c_;
  std::uint32_t index_;
};

struct FlashKeyReg {
  FlashController* c;
  inline FlashKeyReg& operator=(std::uint32_t v);
  operator std::uint32_t() const { return 0; }
};
struct FlashSrReg {
  FlashController* c;
  inline FlashSrReg& operator=(std::uint32_t v);
  inline operator std::uint32_t() const;
};
struct FlashCrReg {
  FlashController* c;
  inline FlashCrReg& operator=(std::uint32_t v);
  inline operator std::uint32_t() const;
};
struct FlashEccReg {  // ECCD / ECCC write 1 to clear, ECCIE read-write, the rest read-only
  std::uint32_t value = 0;
  FlashEccReg& operator=(std::uint32_t v) {
    value = (value & ~(v & (fb::kEccrEccd | fb::kEccrEccc)) & ~fb::kEccrEccie) | (v & fb::kEccrEccie);
    return *this;
  }
  operator std::uint32_t() const { return value; }
};
// ACR: DCRST resets the data cache only while DCEN = 0 (RM0440); the fake counts effective resets.
struct FlashAcrReg {
  std::uint32_t value = 0;
  std::uint32_t dcache_resets = 0;
  FlashAcrReg& operator=(std::uint32_t v) {
    if ((v & fb::kAcrDcrst) != 0u && (v & fb::kAcrDcen) == 0u) ++dcache_resets;
    value = v;
    return *this;
  }
  operator std::uint32_t() const { return value; }
};
struct FlashFakeRegs {
  explicit FlashFakeRegs(FlashController* c) : KEYR{c}, SR{c}, CR{c} {}
  FlashAcrReg ACR;
  FlashKeyReg KEYR;
  FlashSrReg SR;
  FlashCrReg CR;
  FlashEccReg ECCR;
  FlashEccReg ECC2R;
  std::uint32_t OPTR = 0;
};

class FlashController {
 public:
  static constexpr std::uint32_t kPageWords = 2048 / 4;

  // `pages` pages of bank 2 from page `first_page`, erased.
  FlashController(hddservo::stm32::FlashBankLayout layout, std::uint32_t first_page, std::uint32_t pages)
      : layout_(layout),
        first_page_(first_page),
        pages_(pages),
        mem_(pages * kPageWords, 0xFFFFFFFFu),
        ecc_bad_(pages * kPageWords / 2, false),
        regs_(this) {
    regs_.OPTR = layout.optr_required;
    words_.reserve(mem_.size());
    for (std::uint32_t i = 0; i < mem_.size(); ++i) words_.emplace_back(this, i);
  }
  FlashController(const FlashController&) = delete;
  FlashController& operator=(const FlashController&) = delete;

  FlashFakeRegs* regs() { return &regs_; }
  FlashWord* region() { return words_.data(); }
  const volatile std::uint32_t* ecc_errors() const { return &ecc_errors_; }
  const hddservo::stm32::FlashBankLayout& layout() const { return layout_; }
  hddservo::stm32::StmFlash<FlashFakeRegs, FlashWord>::Config config(std::uint32_t first, std::uint32_t count) {
    return {&regs_, region() + (first - first_page_) * kPageWords, first, count, layout_, &ecc_errors_};
  }

  // --- fault injection -------------------------------------------------------------------------
  void cut_power_at(std::uint64_t steps_from_now, hddservo::hal::CutModel model, std::uint64_t seed = 1) {
    cut_at_ = steps_ + steps_from_now;
    armed_ = true;
    model_ = model;
    rng_ = seed * 0x9E3779B97F4A7C15ull + 1u;
  }
  bool cut_happened() const { return cut_happened_; }
  void reboot() {  // power back: controller reset, the array as the cut left it
    powered_ = true;
    armed_ = false;
    cr_ = fb::kCrLock;
    sr_ = 0;
    keys_ = 0;
    have_low_ = false;
  }
  std::uint64_t steps() const { return steps_; }
  // Erases / programs that ran with the data cache on (it would keep the old lines of the page).
  std::uint32_t ops_with_dcache_on() const { return ops_with_dcache_on_; }
  std::uint32_t ecc_nmis() const { return ecc_errors_; }
  std::uint32_t word(std::uint32_t index) const { return mem_[index]; }
  void set_optr(std::uint32_t v) { regs_.OPTR = v; }

  // --- the hardware side -----------------------------------------------------------------------
  void key(std::uint32_t v) {
    if (!powered_) return;
    keys_ = (keys_ == 0 && v == fb::kKey1) ? 1 : (keys_ == 1 && v == fb::kKey2) ? 2 : -1;
    if (keys_ == 2) cr_ &= ~fb::kCrLock;
  }
  std::uint32_t sr() const { return powered_ ? sr_ : fb::kSrPgserr; }
  void write_sr(std::uint32_t v) { sr_ &= ~(v & fb::kSrErrors); }
  std::uint32_t cr() const { return cr_; }
  void write_cr(std::uint32_t v) {
    if (!powered_ || (cr_ & fb::kCrLock) != 0u) return;
    cr_ = v & ~fb::kCrStrt;
    if ((v & fb::kCrLock) != 0u) keys_ = 0;
    if ((v & fb::kCrStrt) != 0u && (v & fb::kCrPer) != 0u) erase(v);
  }
  void write_word(std::uint32_t index, std::uint32_t v) {
    if (!powered_) return;
    if ((cr_ & fb::kCrPg) == 0u) {
      sr_ |= fb::kSrPgserr;  // a write to flash outside a PG operation
      return;
    }
    if (index % 2 == 0) {
      low_ = v;
      have_low_ = true;
      return;
    }
    if (!have_low_) {
      sr_ |= fb::kSrPgaerr;  // the high word without the low one
      return;
    }
    have_low_ = false;
    program(index / 2, (static_cast<std::uint64_t>(v) << 32) | low_);
  }
  std::uint32_t read_word(std::uint32_t index) {
    if (ecc_bad_[index / 2]) raise_ecc_nmi(index / 2);
    return mem_[index];
  }

 private:
  std::uint64_t next_random() {
    rng_ ^= rng_ << 13;
    rng_ ^= rng_ >> 7;
    rng_ ^= rng_ << 17;
    return rng_;
  }
  bool cut_now() {
    const bool cut = armed_ && steps_ == cut_at_;
    ++steps_;
    if (cut) {
      armed_ = false;
      cut_happened_ = true;
    }
    return cut;
  }
  std::uint64_t get(std::uint32_t dw) const {
    return (static_cast<std::uint64_t>(mem_[2 * dw + 1]) << 32) | mem_[2 * dw];
  }
  void put(std::uint32_t dw, std::uint64_t v) {
    mem_[2 * dw] = static_cast<std::uint32_t>(v);
    mem_[2 * dw + 1] = static_cast<std::uint32_t>(v >> 32);
  }
  void note_cache() {
    if ((regs_.ACR.value & fb::kAcrDcen) != 0u) ++ops_with_dcache_on_;
  }
  void program(std::uint32_t dw, std::uint64_t v) {
    note_cache();
    if (get(dw) != hddservo::hal::kErasedWord) {
      sr_ |= fb::kSrProgerr;
      return;
    }
    if (!cut_now()) {
      put(dw, v);
      return;
    }
    using hddservo::hal::CutModel;
    const std::uint64_t old = get(dw);
    switch (model_) {
      case CutModel::not_started:
        break;
      case CutModel::completed:
        put(dw, v);
        break;
      case CutModel::half_low:
        put(dw, (old & ~0xFFFFFFFFull) | (v & 0xFFFFFFFFull));
        ecc_bad_[dw] = true;
        break;
      case CutModel::half_high:
        put(dw, (old & 0xFFFFFFFFull) | (v & ~0xFFFFFFFFull));
        ecc_bad_[dw] = true;
        break;
      case CutModel::partial_bits:
        put(dw, old & (v | next_random()));
        ecc_bad_[dw] = true;
        break;
      case CutModel::garbage:
        put(dw, next_random());
        ecc_bad_[dw] = true;
        break;
    }
    powered_ = false;
  }
  void erase(std::uint32_t cr) {
    const std::uint32_t pnb = (cr >> fb::kCrPnbPos) & layout_.pnb_mask;
    if ((cr & layout_.bker) == 0u || pnb < layout_.bank2_first_pnb + first_page_ ||
        pnb >= layout_.bank2_first_pnb + first_page_ + pages_) {
      sr_ |= fb::kSrWrperr;  // outside the pages this fake models: a test would be wrong
      return;
    }
    note_cache();
    const std::uint32_t page = pnb - layout_.bank2_first_pnb - first_page_;
    const std::uint32_t first_dw = page * kPageWords / 2;
    constexpr std::uint32_t kDws = kPageWords / 2;
    const bool cut = cut_now();
    using hddservo::hal::CutModel;
    for (std::uint32_t i = 0; i < kDws; ++i) {
      const std::uint32_t dw = first_dw + i;
      bool erase_it = true;
      if (cut) {
        switch (model_) {
          case CutModel::not_started:
            erase_it = false;
            break;
          case CutModel::completed:
            break;
          case CutModel::half_low:
            erase_it = i < kDws / 2;
            break;
          case CutModel::half_high:
            erase_it = i >= kDws / 2;
            break;
          case CutModel::partial_bits:
            put(dw, get(dw) | next_random());
            ecc_bad_[dw] = get(dw) != hddservo::hal::kErasedWord;
            erase_it = false;
            break;
          case CutModel::garbage:
            put(dw, next_random());
            ecc_bad_[dw] = true;
            erase_it = false;
            break;
        }
      }
      if (erase_it) {
        put(dw, hddservo::hal::kErasedWord);
        ecc_bad_[dw] = false;
      }
    }
    if (cut) powered_ = false;
  }
  void raise_ecc_nmi(std::uint32_t dw) {
    const std::uint32_t bank_dw = (first_page_ * 2048u) / 8u + dw;  // double word index in bank 2
    if (layout_.ecc_bank2_in_ecc2r) {
      regs_.ECC2R.value |= fb::kEccrEccd | (bank_dw & 0x7FFFu);
    } else {
      regs_.ECCR.value |= fb::kEccrEccd | fb::kG4EccrBank2 | ((bank_dw * 8u) & 0x7FFFFu);
    }
    // The NMI preempts the read at once; the images' handler decides.
    if (!hddservo::stm32::on_flash_ecc_nmi(&regs_, layout_, ecc_errors_)) unhandled_nmis_++;
  }

  hddservo::stm32::FlashBankLayout layout_;
  std::uint32_t first_page_;
  std::uint32_t pages_;
  std::vector<std::uint32_t> mem_;
  std::vector<bool> ecc_bad_;
  std::vector<FlashWord> words_;
  FlashFakeRegs regs_;
  volatile std::uint32_t ecc_errors_ = 0;
  std::uint32_t unhandled_nmis_ = 0;
  std::uint32_t ops_with_dcache_on_ = 0;
  std::uint32_t cr_ = fb::kCrLock;
  std::uint32_t sr_ = 0;
  int keys_ = 0;
  std::uint32_t low_ = 0;
  bool have_low_ = false;
  bool powered_ = true;
  bool armed_ = false;
  bool cut_happened_ = false;
  std::uint64_t cut_at_ = 0;
  std::uint64_t steps_ = 0;
  hddservo::hal::CutModel model_ = hddservo::hal::CutModel::not_started;
  std::uint64_t rng_ = 1;

 public:
  std::uint32_t unhandled_nmis() const { return unhandled_nmis_; }
};

inline FlashWord& FlashWord::operator=(std::uint32_t v) {
  c_->write_word(index_, v);
  return *this;
}
inline FlashWord::operator std::uint32_t() const { return c_->read_word(index_); }
inline FlashKeyReg& FlashKeyReg::operator=(std::uint32_t v) {
  c->key(v);
  return *this;
}
inline FlashSrReg& FlashSrReg::operator=(std::uint32_t v) {
  c->write_sr(v);
  return *this;
}
inline FlashSrReg::operator std::uint32_t() const { return c->sr(); }
inline FlashCrReg& FlashCrReg::operator=(std::uint32_t v) {
  c->write_cr(v);
  return *this;
}
inline FlashCrReg::operator std::uint32_t() const { return c->cr(); }

}  // namespace fakes

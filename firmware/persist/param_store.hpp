// ParamStore<Flash>: save, load and defaults of the parameter set in non-volatile storage.
//
// Two slots (A and B, each one or more whole pages) hold a parameter set each, with a generation
// number. load() takes the newest slot that is complete, CRC-valid, written by a firmware with
// this parameter table, and whose set passes validation: params::check_ranges, then the store
// owner's validator V (the drive's is app::StageCheck, the validation of ServoLoop::stage(): see
// app/store_adapter.hpp). save() never touches that slot: it
// erases the other one, programs the payload, then the header, and the commit word last, so at
// every instant of a save (power may fail at any erase or program step) the flash holds either
// the old set as the newest valid slot or, once the commit word is complete, the new one.
// docs/persistence.md explains the protocol, the power-cut test and the timing.
//
// Background context only: a save is one page erase per slot page (~22 ms each on the G4/G0)
// plus kSlotWords double-word programs (~85 us each); a load reads 2 * kSlotWords double words
// and runs the validator at most twice. Never call either from the 10 kHz interrupt.
// Not reentrant: one caller (the CAN service / boot code) owns the store.
#pragma once

#include <concepts>
#include <cstddef>
#include <cstdint>

#include "hal/flash.hpp"
#include "params/param_table.hpp"
#include "persist/crc32.hpp"
#include "persist/slot_format.hpp"
#include "persist/store_status.hpp"

namespace hddservo::persist {

struct [[nodiscard]] SlotInfo {
  SlotState state = SlotState::empty;
  std::uint32_t generation = 0;  // meaningful when CRC-valid
  params::SetCheck check{};      // inconsistent: why, which parameter
  constexpr bool crc_valid() const {
    return state == SlotState::foreign || state == SlotState::inconsistent || state == SlotState::valid;
  }
};

struct [[nodiscard]] LoadResult {
  LoadStatus status = LoadStatus::defaults_no_valid_slot;
  std::uint32_t generation = 0;  // of the loaded slot; 0 with defaults
  params::ParamSet set = params::default_params();
  SlotInfo slot[2]{};  // what each slot held (A, B)
  constexpr bool from_flash() const {
    return status == LoadStatus::loaded_slot_a || status == LoadStatus::loaded_slot_b;
  }
  constexpr Slot loaded_slot() const {
    return status == LoadStatus::loaded_slot_a ? Slot::a : status == LoadStatus::loaded_slot_b ? Slot::b : Slot::none;
  }
};

struct [[nodiscard]] SaveResult {
  SaveStatus status = SaveStatus::ok;
  hal::FlashStatus flash = hal::FlashStatus::ok;
  params::SetCheck check{};      // refused: why, which parameter
  std::uint32_t generation = 0;  // the generation written (or attempted)
  Slot slot = Slot::none;        // the slot written (or attempted)
};

// The check a set passes, after the ranges, before it is saved or offered as loaded. Supplied by
// the store's owner, who knows what the loop accepts; it may keep scratch state (called from the
// store's one background caller only).
template <class V>
concept SetValidator = requires(V& validate, const params::ParamSet& set) {
  { validate(set) } -> std::same_as<params::SetCheck>;
};

template <hal::Flash F, SetValidator V>
class ParamStore {
 public:
  // Pages one slot occupies on a flash with this page size.
  static constexpr std::uint32_t pages_per_slot(std::uint32_t page_size) {
    return page_size == 0 ? 0 : (kSlotBytes + page_size - 1) / page_size;
  }

  // Slot A from page 0, slot B right after it.
  explicit ParamStore(F& flash, V validator = V{})
      : ParamStore(flash, 0, pages_per_slot(flash.page_size()), static_cast<V&&>(validator)) {}
  // Slots at explicit first pages (e.g. the last pages of the MCU's flash, reserved in the
  // linker script). layout_ok() says whether they fit; load/save refuse a bad layout.
  ParamStore(F& flash, std::uint32_t first_page_a, std::uint32_t first_page_b, V validator = V{})
      : flash_(flash),
        first_page_{first_page_a, first_page_b},
        pages_(pages_per_slot(flash.page_size())),
        validator_(static_cast<V&&>(validator)) {}

  bool layout_ok() const {
    const std::uint32_t ps = flash_.page_size();
    const std::uint32_t n = flash_.page_count();
    if (ps == 0 || ps % hal::kWordBytes != 0 || pages_ == 0) return false;
    for (std::uint32_t first : first_page_) {
      if (first > n || n - first < pages_) return false;
    }
    const std::uint32_t a = first_page_[0];
    const std::uint32_t b = first_page_[1];
    return a + pages_ <= b || b + pages_ <= a;
  }
  std::uint32_t slot_pages() const { return pages_; }
  std::uint32_t first_page(Slot s) const { return first_page_[index(s)]; }

  // Flash operations of one save: erases (one per slot page) and double-word programs.
  std::uint32_t save_erase_steps() const { return pages_; }
  static constexpr std::uint32_t save_program_steps() { return kSlotWords; }

  // What a slot holds; fills *set with its payload when the slot is of this table (valid or
  // inconsistent). Reads only.
  SlotInfo inspect(Slot s, params::ParamSet* set = nullptr) {
    params::ParamSet tmp{};
    return scan(index(s), set != nullptr ? *set : tmp);
  }

  // The boot path: reads both slots, never writes.
  LoadResult load() {
    LoadResult r;
    if (!layout_ok()) {
      r.status = LoadStatus::defaults_flash_error;
      return r;
    }
    params::ParamSet sets[2]{};
    r.slot[0] = scan(0, sets[0]);
    r.slot[1] = scan(1, sets[1]);
    const int best = newest(r.slot, [](const SlotInfo& i) { return i.state == SlotState::valid; });
    if (best >= 0) {
      const auto b = static_cast<std::size_t>(best);
      r.status = best == 0 ? LoadStatus::loaded_slot_a : LoadStatus::loaded_slot_b;
      r.generation = r.slot[b].generation;
      r.set = sets[b];
      return r;
    }
    const int complete = newest(r.slot, [](const SlotInfo& i) { return i.crc_valid(); });
    if (complete >= 0) {
      r.status = r.slot[static_cast<std::size_t>(complete)].state == SlotState::foreign
                     ? LoadStatus::defaults_table_changed
                     : LoadStatus::defaults_inconsistent;
    } else if (r.slot[0].state == SlotState::read_error && r.slot[1].state == SlotState::read_error) {
      // Neither slot could be read at all. One unreadable slot next to an empty or corrupt one
      // is what an interrupted save leaves on a flash with ECC: "no valid slot" (slot[] tells).
      r.status = LoadStatus::defaults_flash_error;
    } else {
      r.status = LoadStatus::defaults_no_valid_slot;
    }
    return r;
  }

  // Validates set, then writes it as generation (newest complete slot's + 1) into the slot that
  // load() would not return. On any failure the slot load() returns is untouched.
  SaveResult save(const params::ParamSet& set) {
    SaveResult r;
    r.check = validate(set);
    if (!r.check.ok()) {
      r.status = SaveStatus::refused;
      return r;
    }
    if (!layout_ok()) {
      r.status = SaveStatus::bad_layout;
      return r;
    }
    params::ParamSet scratch_set{};
    SlotInfo info[2];
    info[0] = scan(0, scratch_set);
    info[1] = scan(1, scratch_set);
    // Keep the slot load() returns; if none is loadable keep the newest complete one.
    int keep = newest(info, [](const SlotInfo& i) { return i.state == SlotState::valid; });
    if (keep < 0) keep = newest(info, [](const SlotInfo& i) { return i.crc_valid(); });
    const std::size_t target = keep == 0 ? 1u : 0u;
    const int top = newest(info, [](const SlotInfo& i) { return i.crc_valid(); });
    r.generation = top >= 0 ? info[static_cast<std::size_t>(top)].generation + 1u : 1u;
    r.slot = target == 0 ? Slot::a : Slot::b;

    const SlotImage img = encode_slot(set, r.generation);
    const std::uint32_t base = slot_offset(target);
    // 1. erase every page of the target slot (even if it reads erased: an interrupted erase can
    //    leave a page that reads all 1s but is not reliably erased).
    for (std::uint32_t p = 0; p < pages_; ++p) {
      r.flash = flash_.erase(first_page_[target] + p);
      if (r.flash != hal::FlashStatus::ok) return fail(r);
    }
    // 2. payload, 3. header, 4. the commit word, last.
    r.flash = flash_.program(base + kHeaderWords * hal::kWordBytes, &img.words[kHeaderWords], kPayloadWords);
    if (r.flash != hal::FlashStatus::ok) return fail(r);
    r.flash = flash_.program(base, &img.words[0], kHeaderWords);
    if (r.flash != hal::FlashStatus::ok) return fail(r);
    r.flash = flash_.program(base + (kSlotWords - 1) * hal::kWordBytes, &img.words[kSlotWords - 1], 1);
    if (r.flash != hal::FlashStatus::ok) return fail(r);
    // 5. read back.
    const SlotInfo written = scan(target, scratch_set);
    if (written.state != SlotState::valid || written.generation != r.generation || !(scratch_set == set)) {
      r.status = SaveStatus::verify_failed;
    }
    return r;
  }

  // Restores the table defaults by saving them as a new generation: the same atomic protocol as
  // save() (erasing both slots instead could not be atomic, and a cut between the two erases
  // would bring back the older of the two stored sets). The previous set stays in the other slot
  // until the next save.
  SaveResult defaults() { return save(params::default_params()); }

  // The validation a set passes before it is saved or offered as loaded: the ranges, then V.
  [[nodiscard]] params::SetCheck validate(const params::ParamSet& set) {
    const params::SetCheck ranges = params::check_ranges(set);
    if (!ranges.ok()) return ranges;
    return validator_(set);
  }

 private:
  static constexpr std::size_t index(Slot s) { return s == Slot::b ? 1u : 0u; }
  std::uint32_t slot_offset(std::size_t i) const { return first_page_[i] * flash_.page_size(); }

  static SaveResult fail(SaveResult r) {
    r.status = SaveStatus::flash_error;
    return r;
  }

  // Serial-number order (RFC 1982): correct across the 2^32 wrap, which 10^4-cycle flash never
  // reaches anyway.
  static constexpr bool newer(std::uint32_t a, std::uint32_t b) { return static_cast<std::int32_t>(a - b) > 0; }

  template <class Pred>
  static int newest(const SlotInfo (&info)[2], Pred pred) {
    const bool a = pred(info[0]);
    const bool b = pred(info[1]);
    if (a && b) return newer(info[1].generation, info[0].generation) ? 1 : 0;  // tie: A
    if (a) return 0;
    if (b) return 1;
    return -1;
  }

  SlotInfo scan(std::size_t i, params::ParamSet& set) {
    SlotInfo info;
    const std::uint32_t base = slot_offset(i);
    const std::uint32_t capacity_words = pages_ * flash_.page_size() / hal::kWordBytes;
    std::uint64_t hw[2];
    if (flash_.read(base, hw, 2) != hal::FlashStatus::ok) return read_error(info);
    const SlotHeader h = SlotHeader::from_words(hw[0], hw[1]);
    if (h.magic != kSlotMagic) {
      // Empty only if the whole slot reads erased (an interrupted erase may erase the header).
      for (std::uint32_t w = 0; w < capacity_words; ++w) {
        std::uint64_t v;
        if (flash_.read(base + w * hal::kWordBytes, &v, 1) != hal::FlashStatus::ok) return read_error(info);
        if (v != hal::kErasedWord) {
          info.state = SlotState::corrupt;
          return info;
        }
      }
      info.state = SlotState::empty;
      return info;
    }
    const std::uint32_t payload_words = (static_cast<std::uint32_t>(h.count) + 1u) / 2u;
    if (kHeaderWords + payload_words + 1u > capacity_words) {
      info.state = SlotState::corrupt;  // a header claiming more than the slot holds
      return info;
    }
    const bool current = h.current();
    Crc32 crc;
    crc.add_word(hw[0]);
    crc.add_word(hw[1]);
    for (std::uint32_t w = 0; w < payload_words; ++w) {
      std::uint64_t v;
      if (flash_.read(base + (kHeaderWords + w) * hal::kWordBytes, &v, 1) != hal::FlashStatus::ok)
        return read_error(info);
      crc.add_word(v);
      if (current) {
        const std::size_t k = 2u * w;
        set.raw[k] = static_cast<std::int32_t>(lo32(v));
        if (k + 1 < params::kParamCount) set.raw[k + 1] = static_cast<std::int32_t>(hi32(v));
      }
    }
    std::uint64_t commit;
    if (flash_.read(base + (kHeaderWords + payload_words) * hal::kWordBytes, &commit, 1) != hal::FlashStatus::ok)
      return read_error(info);
    if (commit != commit_word(crc.value())) {
      info.state = SlotState::corrupt;
      return info;
    }
    info.generation = h.generation;
    if (!current) {
      info.state = SlotState::foreign;
      return info;
    }
    info.check = validate(set);
    info.state = info.check.ok() ? SlotState::valid : SlotState::inconsistent;
    return info;
  }

  static SlotInfo read_error(SlotInfo info) {
    info.state = SlotState::read_error;
    return info;
  }

  F& flash_;
  std::uint32_t first_page_[2];
  std::uint32_t pages_;
  V validator_;
};

}  // namespace hddservo::persist

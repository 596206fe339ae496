// The parameter store's verdicts (persist/param_store.hpp): which slot, what a slot holds, how a
// load and a save went. Their values travel unchanged in the CAN responses to SAVE, LOAD and
// STATE (protocol/param_frames.hpp), so they are fixed: append, never renumber.
#pragma once

#include <cstdint>
#include <string_view>

namespace hddservo::persist {

enum class Slot : std::uint8_t { a = 0, b = 1, none = 2 };

constexpr std::string_view to_string(Slot s) {
  switch (s) {
    case Slot::a:
      return "A";
    case Slot::b:
      return "B";
    case Slot::none:
      return "none";
  }
  return "?";
}

// What one slot holds, as found by a scan.
enum class SlotState : std::uint8_t {
  empty = 0,         // every double word of the slot erased
  corrupt = 1,       // not erased, but no complete commit word or a CRC mismatch (an interrupted
                     // save, an interrupted erase, bit rot)
  foreign = 2,       // complete and CRC-valid, but another format version or parameter table
  inconsistent = 3,  // complete, CRC-valid, this table, but the set is refused by validation
  valid = 4,         // loadable
  read_error = 5,    // the flash driver failed to read it
};

constexpr std::string_view to_string(SlotState s) {
  switch (s) {
    case SlotState::empty:
      return "empty";
    case SlotState::corrupt:
      return "corrupt";
    case SlotState::foreign:
      return "other parameter table or format";
    case SlotState::inconsistent:
      return "set refused by validation";
    case SlotState::valid:
      return "valid";
    case SlotState::read_error:
      return "read error";
  }
  return "?";
}

enum class [[nodiscard]] LoadStatus : std::uint8_t{
    loaded_slot_a = 0, loaded_slot_b = 1,
    defaults_no_valid_slot = 2,  // both slots empty or corrupt: first boot, or flash damaged
    defaults_table_changed = 3,  // the newest complete slot was written by a firmware with another
                                 // parameter table (or slot format): its set cannot be mapped
    defaults_inconsistent = 4,   // the newest complete slot of this table is refused by validation
                                 // and no other slot is loadable (slot[].check says why)
    defaults_flash_error = 5,    // the layout does not fit the flash, or neither slot could be read
};

constexpr std::string_view to_string(LoadStatus s) {
  switch (s) {
    case LoadStatus::loaded_slot_a:
      return "loaded slot A";
    case LoadStatus::loaded_slot_b:
      return "loaded slot B";
    case LoadStatus::defaults_no_valid_slot:
      return "defaults: no valid slot";
    case LoadStatus::defaults_table_changed:
      return "defaults: parameter table changed";
    case LoadStatus::defaults_inconsistent:
      return "defaults: stored set inconsistent";
    case LoadStatus::defaults_flash_error:
      return "defaults: flash error";
  }
  return "?";
}

enum class [[nodiscard]] SaveStatus : std::uint8_t{
    ok = 0,
    refused = 1,        // the set fails validation (SaveResult::check says why); flash untouched
    bad_layout = 2,     // the slots do not fit the flash or overlap; flash untouched
    flash_error = 3,    // an erase or program failed (flash says how); the previous set is intact
    verify_failed = 4,  // all operations reported ok but the slot does not read back valid
};

constexpr std::string_view to_string(SaveStatus s) {
  switch (s) {
    case SaveStatus::ok:
      return "ok";
    case SaveStatus::refused:
      return "refused: set fails validation";
    case SaveStatus::bad_layout:
      return "slot layout does not fit the flash";
    case SaveStatus::flash_error:
      return "flash erase/program failed";
    case SaveStatus::verify_failed:
      return "read-back verification failed";
  }
  return "?";
}

}  // namespace hddservo::persist

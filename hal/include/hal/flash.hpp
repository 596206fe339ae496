// The non-volatile storage the parameter store (firmware/persist) writes to, as a compile-time
// concept like the drivers of interfaces.hpp: no virtual calls, one backend type per build.
//
// The rules are the STM32G4/G0 main-flash rules (RM0440 / RM0444, "Flash program and erase
// operations"), and every backend - the MCU FLASH controller driver, the host's file-backed
// emulation and the in-RAM fake (hal/file_flash) - enforces the same ones:
//   * The region is page_count() pages of page_size() bytes; addresses are byte offsets from the
//     start of the region (the MCU driver adds the region's base address and bank/page number).
//   * Erased state is all 1s. erase(page) sets the whole page to 0xFF.
//   * Programming granularity is a 64-bit double word at an 8-byte aligned offset (the G4/G0
//     program 64 bits at once). program(offset, words, n) programs n consecutive double words,
//     one hardware operation each, in ascending order.
//   * A double word may be programmed only once after an erase: programming a double word that is
//     not erased is an error (the real part sets PROGERR and leaves the word as it is); the
//     operation stops at that word and reports not_erased. Earlier words of the same call stay
//     programmed (each double word is its own operation).
//   * Reads are plain memory reads (on the MCU the region is memory-mapped); read() copies.
// Every operation is background work: an erase takes tens of milliseconds, a double word tens of
// microseconds (docs/persistence.md), never from the 10 kHz sample interrupt.
#pragma once

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace hddservo::hal {

inline constexpr std::uint64_t kErasedWord = ~std::uint64_t{0};
inline constexpr std::uint32_t kWordBytes = 8;

enum class [[nodiscard]] FlashStatus : std::uint8_t{
    ok = 0,
    out_of_range = 1,    // page or offset + length outside the region
    unaligned = 2,       // offset not a multiple of 8 (PGAERR on the part)
    not_erased = 3,      // programming a double word that is not erased (PROGERR on the part)
    power_lost = 4,      // the operation was cut (fault injection of the emulation; brown-out)
    hardware_error = 5,  // anything else the controller reports: write protection (WRPERR),
                         // sequence errors (PGSERR), a BSY that never clears, a locked controller
};

constexpr std::string_view to_string(FlashStatus s) {
  switch (s) {
    case FlashStatus::ok:
      return "ok";
    case FlashStatus::out_of_range:
      return "address outside the flash region";
    case FlashStatus::unaligned:
      return "offset not 8-byte aligned";
    case FlashStatus::not_erased:
      return "double word not erased (programmed twice)";
    case FlashStatus::power_lost:
      return "power lost during the operation";
    case FlashStatus::hardware_error:
      return "flash controller error";
  }
  return "unknown flash status";
}

template <class F>
concept Flash = requires(F& flash, const F& cflash, std::uint32_t page, std::uint32_t offset,
                         const std::uint64_t* words, std::uint64_t* out, std::size_t n) {
  { cflash.page_size() } -> std::same_as<std::uint32_t>;  // bytes, a multiple of 8
  { cflash.page_count() } -> std::same_as<std::uint32_t>;
  { flash.erase(page) } -> std::same_as<FlashStatus>;
  { flash.program(offset, words, n) } -> std::same_as<FlashStatus>;
  { cflash.read(offset, out, n) } -> std::same_as<FlashStatus>;  // n double words from offset
};

}  // namespace hddservo::hal

// The on-flash format of one parameter slot (docs/persistence.md has the picture).
//
// A slot is a sequence of 64-bit double words at the start of its first page:
//   dw 0          magic (u32, low half) | format version (u16) | parameter count (u16, high)
//   dw 1          generation (u32, low half) | table hash (u32, high half)
//   dw 2 .. 2+P-1 payload: the ParamSet's int32 raw values in table order, two per double word
//                 (low half first); an odd count pads the last high half with 0
//   dw 2+P        commit word: CRC-32 over dw 0 .. dw 2+P-1 (low half) | its complement (high)
// with P = ceil(count / 2). The commit word is programmed last; a slot counts only when the
// commit word is complete, its halves are complements of each other and the CRC matches.
// The first two double words keep this layout in every format version, so a firmware can
// always tell "another table or format" from "no slot".
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/flash.hpp"
#include "params/param_table.hpp"
#include "params/table_hash.hpp"
#include "persist/crc32.hpp"

namespace hddservo::persist {

inline constexpr std::uint32_t kSlotMagic = 0x50534448u;  // "HDSP" in little-endian bytes
inline constexpr std::uint16_t kFormatVersion = 1;

// Identity of the parameter table: count, and per entry (in order) id, Q format and name. A
// firmware whose table differs in any of these refuses the stored set (defaults_table_changed).
// Limits and defaults are deliberately not part of it: a set that a changed range no longer
// admits is caught by params::check_ranges (defaults_inconsistent / the other slot).
inline constexpr std::uint32_t kTableHash = params::kLayoutHash;

inline constexpr std::uint32_t kPayloadWords = static_cast<std::uint32_t>((params::kParamCount + 1) / 2);
inline constexpr std::uint32_t kHeaderWords = 2;
inline constexpr std::uint32_t kSlotWords = kHeaderWords + kPayloadWords + 1;  // + commit word
inline constexpr std::uint32_t kSlotBytes = kSlotWords * hal::kWordBytes;

constexpr std::uint64_t make_word(std::uint32_t lo, std::uint32_t hi) {
  return static_cast<std::uint64_t>(lo) | (static_cast<std::uint64_t>(hi) << 32);
}
constexpr std::uint32_t lo32(std::uint64_t w) { return static_cast<std::uint32_t>(w); }
constexpr std::uint32_t hi32(std::uint64_t w) { return static_cast<std::uint32_t>(w >> 32); }

struct SlotHeader {
  std::uint32_t magic = kSlotMagic;
  std::uint16_t version = kFormatVersion;
  std::uint16_t count = static_cast<std::uint16_t>(params::kParamCount);
  std::uint32_t generation = 0;
  std::uint32_t table_hash = kTableHash;

  constexpr std::uint64_t word0() const {
    return make_word(magic, static_cast<std::uint32_t>(version) | (static_cast<std::uint32_t>(count) << 16));
  }
  constexpr std::uint64_t word1() const { return make_word(generation, table_hash); }
  static constexpr SlotHeader from_words(std::uint64_t w0, std::uint64_t w1) {
    SlotHeader h;
    h.magic = lo32(w0);
    h.version = static_cast<std::uint16_t>(hi32(w0));
    h.count = static_cast<std::uint16_t>(hi32(w0) >> 16);
    h.generation = lo32(w1);
    h.table_hash = hi32(w1);
    return h;
  }
  // This firmware's format and table.
  constexpr bool current() const {
    return magic == kSlotMagic && version == kFormatVersion && count == params::kParamCount && table_hash == kTableHash;
  }
};

// The whole image of a slot as this firmware writes it: header, payload, commit word.
struct SlotImage {
  std::uint64_t words[kSlotWords]{};
};

constexpr std::uint64_t commit_word(std::uint32_t crc) { return make_word(crc, ~crc); }

constexpr SlotImage encode_slot(const params::ParamSet& set, std::uint32_t generation) {
  SlotImage img;
  SlotHeader h;
  h.generation = generation;
  img.words[0] = h.word0();
  img.words[1] = h.word1();
  for (std::uint32_t i = 0; i < kPayloadWords; ++i) {
    const std::size_t a = 2u * i;
    const std::size_t b = a + 1;
    const std::uint32_t lo = static_cast<std::uint32_t>(set.raw[a]);
    const std::uint32_t hi = b < params::kParamCount ? static_cast<std::uint32_t>(set.raw[b]) : 0u;
    img.words[kHeaderWords + i] = make_word(lo, hi);
  }
  Crc32 crc;
  for (std::uint32_t i = 0; i < kSlotWords - 1; ++i) crc.add_word(img.words[i]);
  img.words[kSlotWords - 1] = commit_word(crc.value());
  return img;
}

constexpr params::ParamSet decode_payload(const std::uint64_t* payload) {
  params::ParamSet set{};
  for (std::size_t i = 0; i < params::kParamCount; ++i) {
    const std::uint64_t w = payload[i / 2];
    set.raw[i] = static_cast<std::int32_t>((i % 2 == 0) ? lo32(w) : hi32(w));
  }
  return set;
}

}  // namespace hddservo::persist

// SipHash-2-4: a keyed 64-bit PRF/MAC (Aumasson and Bernstein, "SipHash: a fast short-input PRF",
// INDOCRYPT 2012), written here from the paper's specification. 128-bit key, 64-bit tag.
//
// Why this MAC (docs/security.md has the long form): the tag is 8 bytes, exactly one classic CAN
// payload; the messages are short (21 bytes: two compressions); it needs only 64-bit add, xor
// and rotate (a handful of 32-bit instructions each on a Cortex-M0+, no multiply, no tables), so
// it runs in constant time with a few hundred bytes of code. HMAC-SHA-256 would need four SHA-256
// compressions, 256 bytes of round constants and a truncation to fit the same frame.
//
// Constant time: no branch or memory index depends on the key or the message contents; only the
// (public) length decides the number of compressions.
#pragma once

#include <cstddef>
#include <cstdint>

namespace hddservo::security {

struct SipKey {
  std::uint64_t k0 = 0;
  std::uint64_t k1 = 0;
};

constexpr std::uint64_t load_le64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (unsigned i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8u * i);
  return v;
}
constexpr void store_le64(std::uint8_t* p, std::uint64_t v) {
  for (unsigned i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8u * i));
}

// The 16 key bytes k[0..15]: k0 = k[0..7], k1 = k[8..15], both little-endian (the paper's
// convention, which its test vectors use).
constexpr SipKey sip_key(const std::uint8_t* key16) { return SipKey{load_le64(key16), load_le64(key16 + 8)}; }

namespace detail {
constexpr std::uint64_t rotl(std::uint64_t x, unsigned b) { return (x << b) | (x >> (64u - b)); }

struct SipState {
  std::uint64_t v0, v1, v2, v3;
  // SipRound, in the order of the paper's Fig. 2.
  constexpr void round() {
    v0 += v1;
    v2 += v3;
    v1 = rotl(v1, 13);
    v3 = rotl(v3, 16);
    v1 ^= v0;
    v3 ^= v2;
    v0 = rotl(v0, 32);
    v2 += v1;
    v0 += v3;
    v1 = rotl(v1, 17);
    v3 = rotl(v3, 21);
    v1 ^= v2;
    v3 ^= v0;
    v2 = rotl(v2, 32);
  }
  constexpr void compress(std::uint64_t m) {
    v3 ^= m;
    round();  // c = 2
    round();
    v0 ^= m;
  }
};
}  // namespace detail

// SipHash-2-4 of data[0..length) under key; the tag as a number (its bytes are little-endian).
constexpr std::uint64_t siphash24(const SipKey& key, const std::uint8_t* data, std::size_t length) {
  detail::SipState s{key.k0 ^ 0x736f6d6570736575ULL, key.k1 ^ 0x646f72616e646f6dULL, key.k0 ^ 0x6c7967656e657261ULL,
                     key.k1 ^ 0x7465646279746573ULL};
  const std::size_t full = length - (length % 8u);
  for (std::size_t i = 0; i < full; i += 8) s.compress(load_le64(data + i));
  // Last word: the remaining 0..7 bytes, zero padded, with length mod 256 in the top byte.
  std::uint64_t last = static_cast<std::uint64_t>(length & 0xFFu) << 56;
  for (std::size_t i = full; i < length; ++i) last |= static_cast<std::uint64_t>(data[i]) << (8u * (i - full));
  s.compress(last);
  s.v2 ^= 0xFFu;
  s.round();  // d = 4
  s.round();
  s.round();
  s.round();
  return s.v0 ^ s.v1 ^ s.v2 ^ s.v3;
}

// The same tag as 8 bytes (the order the reference code writes and the CAN frame carries).
constexpr void siphash24(const SipKey& key, const std::uint8_t* data, std::size_t length, std::uint8_t* tag8) {
  store_le64(tag8, siphash24(key, data, length));
}

}  // namespace hddservo::security

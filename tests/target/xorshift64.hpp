// xorshift64* (Vigna 2016): the pseudo-random inputs of the on-target check images
// (nn_weights_check, rbf_axes_check, step_arith_check). Deterministic, so a check's checksum is
// the same on every core; an image may reseed xorshift_state before its first draw.
#pragma once

#include <cstdint>

namespace target_test {

inline std::uint64_t xorshift_state = 0x2545F4914F6CDD1Du;

inline std::uint64_t next() {
  xorshift_state ^= xorshift_state >> 12;
  xorshift_state ^= xorshift_state << 25;
  xorshift_state ^= xorshift_state >> 27;
  return xorshift_state * 0x2545F4914F6CDD1Du;
}

// Uniform-ish in [0, n) (the modulo bias is irrelevant for test inputs).
inline std::uint32_t below(std::uint32_t n) { return static_cast<std::uint32_t>(next() >> 32) % n; }

}  // namespace target_test

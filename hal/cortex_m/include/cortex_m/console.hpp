// A printf-free text console on top of semihosting: strings, decimal and hex integers.
// Formatting is pure (format_dec/format_hex) and the buffer is static: no heap, no locale,
// no floating point.
#pragma once

#include <cstddef>
#include <cstdint>

namespace cortex_m {

// Writes the decimal form of v into out (no terminator); returns the number of characters
// (at most 11 for int32, 20 for uint64).
std::size_t format_dec(char* out, std::int32_t v);
std::size_t format_udec(char* out, std::uint32_t v);
// Fixed-width, lower-case, no prefix.
std::size_t format_hex(char* out, std::uint32_t v, unsigned digits = 8);

class Console {
 public:
  Console& str(const char* s);
  Console& chr(char c);
  Console& dec(std::int32_t v);
  Console& udec(std::uint32_t v);
  Console& hex(std::uint32_t v, unsigned digits = 8);  // "0x" + digits
  Console& hex64(std::uint64_t v);                     // "0x" + 16 digits
  Console& nl() { return chr('\n'); }
  void flush();

 private:
  static constexpr std::size_t capacity = 120;
  char buf_[capacity + 1] = {};
  std::size_t len_ = 0;
};

// The console (buffered; flushed on newline and when full).
Console& console();

}  // namespace cortex_m

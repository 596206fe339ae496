// Fingerprints of the parameter table, computed by the compiler (constants on the drive).
//   kLayoutHash:   count, and per entry id, Q format and name - what a stored parameter set
//                  depends on (persist/slot_format.hpp: a set stored under another layout is
//                  refused).
//   kDescribeHash: everything DESCRIBE answers, per entry: id, Q format, flags, name, unit, min,
//                  max, default. A host may cache the table under it (STATE which = 2): any change
//                  a host could see over DESCRIBE changes it.
// FNV-1a 32 bit, strings 0-terminated so that "ab","c" and "a","bc" differ.
#pragma once

#include <cstdint>
#include <string_view>

#include "params/param_table.hpp"

namespace hddservo::params {

struct Fnv1a {
  std::uint32_t h = 0x811C9DC5u;
  constexpr void add(std::uint8_t b) {
    h ^= b;
    h *= 0x01000193u;
  }
  constexpr void add_u16(std::uint16_t v) {
    add(static_cast<std::uint8_t>(v));
    add(static_cast<std::uint8_t>(v >> 8));
  }
  constexpr void add_u32(std::uint32_t v) {
    add_u16(static_cast<std::uint16_t>(v));
    add_u16(static_cast<std::uint16_t>(v >> 16));
  }
  constexpr void add_str(std::string_view s) {
    for (char c : s) add(static_cast<std::uint8_t>(c));
    add(0);
  }
};

// One entry as DESCRIBE gives it (the host rebuilds these from the frames and checks a cached
// table against the drive's hash with the same function).
struct DescribedParam {
  std::uint8_t id;
  std::int8_t frac_bits;
  std::uint8_t flags;
  std::string_view name, unit;
  std::int32_t min_raw, max_raw, default_raw;
};

constexpr void add_described(Fnv1a& f, const DescribedParam& p) {
  f.add(p.id);
  f.add(static_cast<std::uint8_t>(p.frac_bits));
  f.add(p.flags);
  f.add_str(p.name);
  f.add_str(p.unit);
  f.add_u32(static_cast<std::uint32_t>(p.min_raw));
  f.add_u32(static_cast<std::uint32_t>(p.max_raw));
  f.add_u32(static_cast<std::uint32_t>(p.default_raw));
}

namespace detail {
consteval std::uint32_t layout_hash() {
  Fnv1a f;
  f.add_u16(static_cast<std::uint16_t>(kParamCount));
  for (const ParamInfo& info : kParamTable) {
    f.add_u16(static_cast<std::uint16_t>(info.id));
    f.add(static_cast<std::uint8_t>(info.frac_bits));
    f.add_str(info.name);
  }
  return f.h;
}
consteval std::uint32_t describe_hash() {
  Fnv1a f;
  f.add_u16(static_cast<std::uint16_t>(kParamCount));
  for (const ParamInfo& info : kParamTable)
    add_described(f, {static_cast<std::uint8_t>(info.id), info.frac_bits, info.flags, info.name, info.unit,
                      info.min_raw, info.max_raw, info.default_raw});
  return f.h;
}
}  // namespace detail

inline constexpr std::uint32_t kLayoutHash = detail::layout_hash();
inline constexpr std::uint32_t kDescribeHash = detail::describe_hash();

}  // namespace hddservo::params

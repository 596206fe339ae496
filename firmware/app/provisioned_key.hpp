// The drive's own key and id, read from the flash page a host provisions over SWD before the
// drive is deployed (never over the bus: scripts/provision-key, docs/security.md). The images
// read it at boot; a page that is erased or fails its check gives no key, and the write lock then
// refuses every challenge (the drive stays locked: fail closed).
//
// Layout (40 bytes at the page start, little-endian; the rest of the page erased):
//   0  magic 0x4B444448 ("HDDK")   4  version 1   8  device id   12  reserved (0)
//   16 the 16 key bytes, in key-file order   32  CRC-32 (persist/crc32.hpp) of bytes 0-31
//   36 its complement (an all-zero page cannot pass)
#pragma once

#include <cstddef>
#include <cstdint>

#include "persist/crc32.hpp"
#include "security/device_key.hpp"

namespace hddservo::app {

inline constexpr std::uint32_t kKeyPageMagic = 0x4B444448u;
inline constexpr std::uint32_t kKeyPageVersion = 1;
inline constexpr std::size_t kKeyPageBytes = 40;

struct ProvisionedKey {
  security::DeviceKey key{};
  std::uint32_t device_id = 0;
};

constexpr std::uint32_t key_page_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

// false: not provisioned (erased), another layout, or a failed check.
constexpr bool read_provisioned_key(const std::uint8_t (&page)[kKeyPageBytes], ProvisionedKey& out) {
  if (key_page_u32(page) != kKeyPageMagic || key_page_u32(page + 4) != kKeyPageVersion || key_page_u32(page + 12) != 0u)
    return false;
  const std::uint32_t crc = persist::crc32(page, 32);
  if (key_page_u32(page + 32) != crc || key_page_u32(page + 36) != ~crc) return false;
  out.device_id = key_page_u32(page + 8);
  for (std::size_t i = 0; i < security::kDeviceKeyBytes; ++i) out.key.bytes[i] = page[16 + i];
  return true;
}

}  // namespace hddservo::app

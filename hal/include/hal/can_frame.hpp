// CAN frames as plain values: classic (up to 8 bytes) and CAN FD (up to 64, optional bit-rate
// switch). No backend types leak through: SocketCAN's struct canfd_frame and FDCAN's message RAM
// are converted at the backend edge.
#pragma once

#include <array>
#include <cstdint>

namespace hddservo::hal {

struct CanFrame {
  std::uint32_t id = 0;  // 11-bit (standard) or 29-bit (extended) identifier
  bool extended = false;
  bool fd = false;               // CAN FD frame format
  bool bit_rate_switch = false;  // FD data phase at the fast rate
  std::uint8_t length = 0;       // payload bytes: 0..8 classic; 0..8,12,16,20,24,32,48,64 FD
  std::array<std::uint8_t, 64> data{};

  constexpr bool operator==(const CanFrame&) const = default;
};

// The FD lengths a DLC can encode; a payload is padded up to the next one.
constexpr std::uint8_t fd_padded_length(std::uint8_t n) {
  if (n <= 8) return n;
  constexpr std::uint8_t steps[] = {12, 16, 20, 24, 32, 48, 64};
  for (std::uint8_t s : steps)
    if (n <= s) return s;
  return 64;
}

enum class CanErrorState : std::uint8_t { active = 0, warning = 1, passive = 2, bus_off = 3 };

enum class [[nodiscard]] CanSendStatus : std::uint8_t{ok = 0, queue_full = 1, bus_off = 2, invalid_frame = 3};

// Counters a controller keeps; a full RX queue is counted, never silently overwritten.
struct CanCounters {
  std::uint32_t rx_frames = 0;
  std::uint32_t tx_frames = 0;
  std::uint32_t rx_overruns = 0;  // frames lost because the RX queue (or the kernel's) was full
  std::uint32_t tx_dropped = 0;   // refused because the TX queue was full
  std::uint32_t error_frames = 0;
};

// Acceptance filter: a frame passes when (frame.id & mask) == (id & mask).
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  bool extended = false;
};

}  // namespace hddservo::hal

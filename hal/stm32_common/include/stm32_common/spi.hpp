// SPI master, 16-bit frames, polled with bounded waits (same SPI IP on the STM32G4 and G0: 32-bit
// CR1/CR2/SR, DS field in CR2, 4-deep FIFO). The register block is a template parameter so that
// host tests can script DR.
#pragma once

#include <cstdint>

#include "stm32_common/mmio.hpp"
#include "stm32_common/regs.hpp"

namespace hddservo::stm32 {

enum class SpiMode : std::uint32_t {
  mode0 = 0,
  mode1 = spi::kCr1Cpha,
  mode2 = spi::kCr1Cpol,
  mode3 = spi::kCr1Cpol | spi::kCr1Cpha
};

// BR field for the fastest SCLK = f_PCLK / 2^(BR+1) not above max_sclk_hz; 8 if none fits.
constexpr std::uint32_t spi_baud_field(std::uint32_t pclk_hz, std::uint32_t max_sclk_hz) {
  for (std::uint32_t br = 0; br < 8u; ++br) {
    if ((pclk_hz >> (br + 1u)) <= max_sclk_hz) return br;
  }
  return 8u;
}
constexpr std::uint32_t spi_sclk_hz(std::uint32_t pclk_hz, std::uint32_t br) { return pclk_hz >> (br + 1u); }

// CR1 of a software-NSS master (SPE clear) and CR2 for 16-bit frames, RXNE at 16 bits.
constexpr std::uint32_t spi_cr1(std::uint32_t br, SpiMode mode) {
  return spi::kCr1Mstr | spi::kCr1Ssm | spi::kCr1Ssi | (br << spi::kCr1BrPos) | static_cast<std::uint32_t>(mode);
}
inline constexpr std::uint32_t kSpiCr2Frame16 = 15u << spi::kCr2DsPos;

// Polls allowed for one 16-bit frame: at the slowest SCLK used here (f_CPU / 8, the G474's ADC) a
// frame is 128 CPU cycles; a poll is >= 3 cycles. 256 polls is several frames: only a dead SPI
// exhausts it.
inline constexpr std::uint32_t kSpiFramePolls = 256;

template <class Spi>
inline void spi_configure(Spi* s, std::uint32_t cr1, std::uint32_t cr2) {
  s->CR1 = cr1 & ~spi::kCr1Spe;  // CR2 is written with the SPI disabled
  s->CR2 = cr2;
  s->CR1 = cr1 | spi::kCr1Spe;
}

// Empties the RX FIFO (a stale frame would be read as the next sample).
template <class Spi>
inline void spi_drain(Spi* s) {
  for (std::uint32_t i = 0; i < 4u && (s->SR & spi::kSrRxne) != 0u; ++i) (void)static_cast<std::uint16_t>(s->DR);
}

// One full-duplex 16-bit frame. False if the frame did not complete within the poll bound.
template <class Spi>
inline bool spi_transfer16(Spi* s, std::uint16_t tx, std::uint16_t& rx) {
  s->DR = tx;
  if (!wait_bits(s->SR, spi::kSrRxne, spi::kSrRxne, kSpiFramePolls)) return false;
  rx = static_cast<std::uint16_t>(s->DR);
  return true;
}

// Waits until the last frame has left the shift register (BSY clear).
template <class Spi>
[[nodiscard]] inline bool spi_wait_idle(Spi* s) {
  return wait_bits(s->SR, spi::kSrBsy, 0u, kSpiFramePolls);
}

}  // namespace hddservo::stm32

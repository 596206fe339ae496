// Boot entropy for the write lock's challenge key on the STM32G474: 64 bits from the RNG
// (RM0440 "RNG"; addresses and bits from ST's stm32g474xx.h): its 48 MHz kernel clock is HSI48
// (RCC_CRRCR 0x98: HSI48ON bit 0, HSI48RDY bit 1; RCC_CCIPR 0x88 CLK48SEL bits 27:26 = 00, the
// reset value), RCC_AHB2ENR 0x4C bit 26 RNGEN; RNG at 0x50060800: CR RNGEN bit 2, SR DRDY bit 0,
// CECS bit 1, SECS bit 2, DR 0x08. 0 when the RNG reports a clock or seed error or never gets
// ready (bounded waits): the flash epoch alone then keeps challenges from repeating.
#pragma once

#include <cstdint>

#include "stm32_common/mmio.hpp"

namespace hddservo::stm32g4 {

struct RccRngRegs {
  volatile std::uint32_t* ahb2enr;
  volatile std::uint32_t* ccipr;
  volatile std::uint32_t* crrcr;
};
struct RngRegs {
  volatile std::uint32_t CR;  // 0x00
  volatile std::uint32_t SR;  // 0x04
  volatile std::uint32_t DR;  // 0x08
};

inline std::uint64_t rng_boot_entropy(const RccRngRegs& rcc, RngRegs* rng) {
  constexpr std::uint32_t kPolls = 100000;
  stm32::reg_set(*rcc.crrcr, 1u << 0);
  if (!stm32::wait_bits(*rcc.crrcr, 1u << 1, 1u << 1, kPolls)) return 0;
  stm32::reg_clear(*rcc.ccipr, 3u << 26);
  stm32::reg_set(*rcc.ahb2enr, 1u << 26);
  rng->CR = 1u << 2;
  std::uint64_t out = 0;
  for (int half = 0; half < 2; ++half) {
    if (!stm32::wait_bits(rng->SR, 1u << 0, 1u << 0, kPolls)) return 0;
    if ((rng->SR & ((1u << 1) | (1u << 2))) != 0u) return 0;
    out = (out << 32) | rng->DR;
  }
  return out;
}

inline std::uint64_t rng_boot_entropy() {
  constexpr std::uintptr_t kRcc = 0x40021000u;
  return rng_boot_entropy(
      {reinterpret_cast<volatile std::uint32_t*>(kRcc + 0x4Cu), reinterpret_cast<volatile std::uint32_t*>(kRcc + 0x88u),
       reinterpret_cast<volatile std::uint32_t*>(kRcc + 0x98u)},
      reinterpret_cast<RngRegs*>(0x50060800u));
}

}  // namespace hddservo::stm32g4

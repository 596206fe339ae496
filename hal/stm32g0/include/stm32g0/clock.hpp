// STM32G0B1 clock tree at register level (RM0444 chapter 5), over register blocks passed in: the
// firmware passes the RCC/FLASH addresses (chip.cpp), the host tests structs in RAM
// (tests/mcu_drivers/test_clock.cpp). The PLL runs from HSI16 by default (G0B1::kPllSource): the
// NUCLEO-G0B1RE has no HSE crystal fitted. Every ready flag is polled with a bound; the first one that does not come up is
// returned (run_firmware() then goes to the safe state and keeps the code in g_bringup).
#pragma once

#include <cstdint>

#include "stm32_common/bringup.hpp"
#include "stm32_common/mmio.hpp"
#include "stm32g0/chip.hpp"

namespace hddservo::stm32g0 {

// HSI16 and the PLL lock in tens of us; a poll is >= 2 cycles at 16 MHz: 100000 polls >= 12 ms.
inline constexpr std::uint32_t kClockReadyPolls = 100000;

inline stm32::BringUp clock_init(RccRegs* r, FlashRegs* f, PllSource source = G0B1::kPllSource) {
  using stm32::BringUp;
  using stm32::reg_modify;
  using stm32::reg_set;
  using stm32::wait_bits;
  // 1. HSI16 (on at reset, and the SYSCLK until the switch; HSIDIV /1), or the 8 MHz HSE bypass.
  reg_modify(r->CR, rcc::kCrHsidivMask, rcc::kCrHsion);
  if (!wait_bits(r->CR, rcc::kCrHsirdy, rcc::kCrHsirdy, kClockReadyPolls)) return BringUp::hsi_not_ready;
  if (source == PllSource::hse_bypass_8mhz) {
    reg_set(r->CR, rcc::kCrHsebyp);  // HSEBYP is written while HSE is off
    reg_set(r->CR, rcc::kCrHseon);
    if (!wait_bits(r->CR, rcc::kCrHserdy, rcc::kCrHserdy, kClockReadyPolls)) return BringUp::hse_not_ready;
  }
  // 2. Flash wait states before the clock goes up, read-modify-write: the other ACR bits
  //    (DBG_SWEN: SWD stays usable) keep their values. Read back until in effect.
  reg_modify(f->ACR, flash::kLatencyMask | flash::kPrften | flash::kIcen,
             G0B1::kFlashLatency | flash::kPrften | flash::kIcen);
  if (!wait_bits(f->ACR, flash::kLatencyMask, G0B1::kFlashLatency, kClockReadyPolls)) return BringUp::flash_latency;
  // 3. PLL: 8 MHz input (HSI16 / 2 or HSE / 1) * N / R (SYSCLK) and / Q (FDCAN).
  r->PLLCFGR = (source == PllSource::hsi16 ? rcc::kPllSrcHsi : rcc::kPllSrcHse) |
               ((pll_m(source) - 1u) << rcc::kPllMPos) | (G0B1::kPllN << rcc::kPllNPos) | rcc::kPllRen |
               ((G0B1::kPllR - 1u) << rcc::kPllRPos) | rcc::kPllQen | ((G0B1::kPllQ - 1u) << rcc::kPllQPos);
  reg_set(r->CR, rcc::kCrPllon);
  if (!wait_bits(r->CR, rcc::kCrPllrdy, rcc::kCrPllrdy, kClockReadyPolls)) return BringUp::pll_not_locked;
  // 4. SYSCLK = PLLR, AHB /1, APB /1.
  reg_modify(r->CFGR, rcc::kCfgrHpreMask | rcc::kCfgrPpreMask | rcc::kCfgrSwMask, rcc::kCfgrSwPll);
  if (!wait_bits(r->CFGR, rcc::kCfgrSwsMask, rcc::kCfgrSwsPll, kClockReadyPolls)) return BringUp::sysclk_not_switched;
  // 5. FDCAN kernel clock = PLLQ.
  reg_modify(r->CCIPR2, rcc::kCcipr2FdcanMask, rcc::kCcipr2FdcanPllq);
  return BringUp::ok;
}

}  // namespace hddservo::stm32g0

// STM32G474 clock tree at register level (RM0440 chapter 7), over register blocks passed in: the
// firmware passes the RCC/FLASH/PWR addresses (chip.cpp), the host tests structs in RAM
// (tests/mcu_drivers/test_clock.cpp). Every ready flag is polled with a bound; the first one that
// does not come up is returned and the part stays on HSI16 (run_firmware() then goes to the safe
// state and keeps the code in g_bringup).
#pragma once

#include <cstdint>

#include "stm32_common/bringup.hpp"
#include "stm32_common/mmio.hpp"
#include "stm32g4/chip.hpp"

namespace hddservo::stm32g4 {

// HSE start-up is ~2 ms at worst; a poll is >= 2 cycles at 16 MHz (HSI16): 200000 polls >= 25 ms.
inline constexpr std::uint32_t kClockReadyPolls = 200000;

inline stm32::BringUp clock_init(RccRegs* r, FlashRegs* f, PwrRegs* pwr_regs) {
  using stm32::BringUp;
  using stm32::reg_clear;
  using stm32::reg_modify;
  using stm32::reg_set;
  using stm32::wait_bits;
  // 1. HSE on (the NUCLEO-G474RE's 24 MHz crystal X3).
  reg_set(r->CR, rcc::kCrHseon);
  if (!wait_bits(r->CR, rcc::kCrHserdy, rcc::kCrHserdy, kClockReadyPolls)) return BringUp::hse_not_ready;
  // 2. Range 1 boost mode for 170 MHz (PWR clock first).
  reg_set(r->APB1ENR1, rcc::kApb1Pwr);
  (void)static_cast<std::uint32_t>(r->APB1ENR1);  // the enable takes effect before PWR is written
  reg_clear(pwr_regs->CR5, pwr::kCr5R1mode);
  // 3. Flash wait states before the clock goes up, read-modify-write: the other ACR bits
  //    (DBG_SWEN: SWD stays usable) keep their values. Read back until in effect.
  reg_modify(f->ACR, flash::kLatencyMask | flash::kPrften | flash::kIcen | flash::kDcen,
             G474::kFlashLatency | flash::kPrften | flash::kIcen | flash::kDcen);
  if (!wait_bits(f->ACR, flash::kLatencyMask, G474::kFlashLatency, kClockReadyPolls)) return BringUp::flash_latency;
  // 4. PLL: HSE / M * N / R (SYSCLK) and / Q (FDCAN).
  r->PLLCFGR = rcc::kPllSrcHse | ((G474::kPllM - 1u) << rcc::kPllMPos) | (G474::kPllN << rcc::kPllNPos) | rcc::kPllRen |
               ((G474::kPllR / 2u - 1u) << rcc::kPllRPos) | rcc::kPllQen | ((G474::kPllQ / 2u - 1u) << rcc::kPllQPos);
  reg_set(r->CR, rcc::kCrPllon);
  if (!wait_bits(r->CR, rcc::kCrPllrdy, rcc::kCrPllrdy, kClockReadyPolls)) return BringUp::pll_not_locked;
  // 5. Switch through AHB / 2 (85 MHz) for at least 1 us, then AHB / 1; APB1 = APB2 = HCLK.
  reg_modify(r->CFGR, rcc::kCfgrHpreMask | rcc::kCfgrPpre1Mask | rcc::kCfgrPpre2Mask | rcc::kCfgrSwMask,
             rcc::kCfgrHpreDiv2 | rcc::kCfgrSwPll);
  if (!wait_bits(r->CFGR, rcc::kCfgrSwsMask, rcc::kCfgrSwsPll, kClockReadyPolls)) return BringUp::sysclk_not_switched;
  for (std::uint32_t i = 0; i < 200u; ++i) __asm volatile("nop");  // >= 2 cycles each at 85 MHz: > 4 us
  reg_modify(r->CFGR, rcc::kCfgrHpreMask, 0u);
  // 6. FDCAN kernel clock = PLLQ.
  reg_modify(r->CCIPR, rcc::kCcipFdcanMask, rcc::kCcipFdcanPllq);
  return BringUp::ok;
}

}  // namespace hddservo::stm32g4

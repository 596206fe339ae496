// STM32G474 (RM0440): what the shared STM32 board (stm32_common/board.hpp) needs to know about this
// part and this board. Cortex-M4 at 170 MHz (FPU never enabled), 4 NVIC priority bits.
//
// Clock tree (board_early_init, chip.cpp):
//   HSE 24 MHz crystal -> PLL: /M 6 = 4 MHz -> xN 85 = VCO 340 MHz -> /R 2 = SYSCLK 170 MHz
//                                                                   -> /Q 4 = 85 MHz FDCAN kernel
//   AHB /1, APB1 /1, APB2 /1: HCLK = PCLK1 = PCLK2 = 170 MHz, TIM3 clock = PCLK1 = 170 MHz
//   Range 1 boost mode (PWR_CR5.R1MODE = 0), flash 4 wait states + prefetch + I/D caches; the
//   switch to 170 MHz goes through AHB /2 for >= 1 us (RM0440 6.1.5).
// Pins (board): SPI1 PA5 SCK / PA6 MISO / PA7 MOSI (AF5) + PA4 ADC CONVST/CS (TIM3_CH2, AF2); SPI2 PB13 SCK /
// PB14 MISO / PB15 MOSI (AF5) + PB12 DAC CS; PB1 VCM amplifier enable (active high, external
// pull-down: off while the MCU is in reset); FDCAN1 PA11 RX / PA12 TX (AF9).
#pragma once

#include <cstddef>
#include <cstdint>

#include "stm32_common/bringup.hpp"
#include "stm32_common/fdcan_bit_timing.hpp"
#include "stm32_common/gpio.hpp"

namespace hddservo::stm32g4 {

// --- RCC, FLASH, PWR: only the registers and bits used --------------------------------------
struct RccRegs {
  volatile std::uint32_t CR;        // 0x00
  volatile std::uint32_t ICSCR;     // 0x04
  volatile std::uint32_t CFGR;      // 0x08
  volatile std::uint32_t PLLCFGR;   // 0x0C
  std::uint32_t reserved0[14];      // 0x10..0x44
  volatile std::uint32_t AHB1ENR;   // 0x48
  volatile std::uint32_t AHB2ENR;   // 0x4C
  volatile std::uint32_t AHB3ENR;   // 0x50
  std::uint32_t reserved1;          // 0x54
  volatile std::uint32_t APB1ENR1;  // 0x58
  volatile std::uint32_t APB1ENR2;  // 0x5C
  volatile std::uint32_t APB2ENR;   // 0x60
  std::uint32_t reserved2[9];       // 0x64..0x84
  volatile std::uint32_t CCIPR;     // 0x88
};
static_assert(offsetof(RccRegs, PLLCFGR) == 0x0C && offsetof(RccRegs, AHB1ENR) == 0x48 &&
              offsetof(RccRegs, APB1ENR1) == 0x58);
static_assert(offsetof(RccRegs, APB2ENR) == 0x60 && offsetof(RccRegs, CCIPR) == 0x88);

namespace rcc {
inline constexpr std::uint32_t kCrHseon = 1u << 16, kCrHserdy = 1u << 17, kCrPllon = 1u << 24, kCrPllrdy = 1u << 25;
inline constexpr std::uint32_t kCfgrSwMask = 3u, kCfgrSwPll = 3u, kCfgrSwsMask = 3u << 2, kCfgrSwsPll = 3u << 2;
inline constexpr std::uint32_t kCfgrHpreMask = 0xFu << 4, kCfgrHpreDiv2 = 8u << 4;
inline constexpr std::uint32_t kCfgrPpre1Mask = 7u << 8, kCfgrPpre2Mask = 7u << 11;
inline constexpr std::uint32_t kPllSrcHse = 3u, kPllMPos = 4, kPllNPos = 8, kPllQen = 1u << 20, kPllQPos = 21;
inline constexpr std::uint32_t kPllRen = 1u << 24, kPllRPos = 25;
inline constexpr std::uint32_t kAhb2GpioA = 1u << 0, kAhb2GpioB = 1u << 1;
inline constexpr std::uint32_t kApb1Tim3 = 1u << 1, kApb1Spi2 = 1u << 14, kApb1Fdcan = 1u << 25, kApb1Pwr = 1u << 28;
inline constexpr std::uint32_t kApb2Spi1 = 1u << 12;
inline constexpr std::uint32_t kCcipFdcanMask = 3u << 24, kCcipFdcanPllq = 1u << 24;
}  // namespace rcc

struct FlashRegs {
  volatile std::uint32_t ACR;  // 0x00
};
namespace flash {
inline constexpr std::uint32_t kLatencyMask = 0xFu, kPrften = 1u << 8, kIcen = 1u << 9, kDcen = 1u << 10;
inline constexpr std::uint32_t kDbgSwen = 1u << 18;  // SWD enabled (reset value 1)
}  // namespace flash
struct PwrRegs {
  volatile std::uint32_t CR1;   // 0x00
  std::uint32_t reserved0[31];  // 0x04..0x7C
  volatile std::uint32_t CR5;   // 0x80
};
static_assert(offsetof(PwrRegs, CR5) == 0x80);
namespace pwr {
inline constexpr std::uint32_t kCr5R1mode = 1u << 8;  // 0: range 1 boost (needed above 150 MHz)
}

struct G474 {
  // Clocks
  static constexpr std::uint32_t kHse_Hz = 24000000;
  static constexpr std::uint32_t kPllM = 6, kPllN = 85, kPllR = 2, kPllQ = 4;
  static constexpr std::uint32_t kPllIn_Hz = kHse_Hz / kPllM;
  static constexpr std::uint32_t kVco_Hz = kPllIn_Hz * kPllN;
  static constexpr std::uint32_t kSysclk_Hz = kVco_Hz / kPllR;
  static constexpr std::uint32_t kFdcanKernel_Hz = kVco_Hz / kPllQ;
  static constexpr std::uint32_t kPclk1_Hz = kSysclk_Hz, kPclk2_Hz = kSysclk_Hz;
  static constexpr std::uint32_t kTimerClock_Hz = kPclk1_Hz;   // TIM3 on APB1, prescaler 1: x1
  static constexpr std::uint32_t kAdcSpiClock_Hz = kPclk2_Hz;  // SPI1 on APB2
  static constexpr std::uint32_t kDacSpiClock_Hz = kPclk1_Hz;  // SPI2 on APB1
  static constexpr std::uint32_t kFlashLatency = 4;            // range 1 boost, 136 < HCLK <= 170 MHz
  static_assert(kHse_Hz % kPllM == 0 && kPllIn_Hz >= 2660000 && kPllIn_Hz <= 16000000, "PLL input 2.66..16 MHz");
  static_assert(kVco_Hz >= 96000000 && kVco_Hz <= 344000000, "VCO 96..344 MHz");
  static_assert(kPllR % 2 == 0 && kPllQ % 2 == 0 && kPllR <= 8 && kPllQ <= 8, "PLLR/PLLQ are 2, 4, 6 or 8");
  static_assert(kSysclk_Hz == 170000000, "SYSCLK 170 MHz");
  static_assert(kFdcanKernel_Hz == 85000000);

  // SPI master MISO setup time tsu(MI) (the part's datasheet, SPI characteristics; the value the
  // ADC's SCLK is derived from, ChipChecks). 5 ns: see docs/hal.md for its source.
  static constexpr std::uint32_t kSpiMisoSetup_ns = 5;

  // Base addresses (RM0440 2.2.2)
  static constexpr std::uintptr_t kRcc = 0x40021000, kFlash = 0x40022000, kPwr = 0x40007000;
  static constexpr std::uintptr_t kGpioA = 0x48000000;        // + 0x400 per port
  static constexpr std::uintptr_t kAdcSpi = 0x40013000;       // SPI1
  static constexpr std::uintptr_t kDacSpi = 0x40003800;       // SPI2
  static constexpr std::uintptr_t kSampleTimer = 0x40000400;  // TIM3
  static constexpr std::uintptr_t kFdcan1 = 0x40006400, kFdcanConfig = 0x40006500;
  static constexpr std::uintptr_t kFdcan1Ram = 0x4000A400;  // SRAMCAN, FDCAN1's 0x350 bytes first

  // CONVST/CS = TIM3 channel 2 output on PA4 (AF2).
  static constexpr std::uint32_t kConvstChannel = 2;

  // Interrupts (vector positions) and priorities (4 bits: 0 highest .. 15)
  static constexpr std::uint32_t kNvicPrioBits = 4;
  static constexpr std::uint32_t kIrqSampleTimer = 29;  // TIM3
  static constexpr std::uint32_t kIrqFdcan = 21;        // FDCAN1_IT0
  static constexpr std::uint32_t kPrioSample = 0;
  static constexpr std::uint32_t kPrioCan = 8;

  // Pins
  static constexpr stm32::Pin kAdcSck{0, 5, 5}, kAdcMiso{0, 6, 5}, kAdcMosi{0, 7, 5}, kAdcConvst{0, 4, 2};
  static constexpr stm32::Pin kDacSck{1, 13, 5}, kDacMiso{1, 14, 5}, kDacMosi{1, 15, 5}, kDacCs{1, 12};
  static constexpr stm32::Pin kAmpEnable{1, 1};
  static constexpr stm32::Pin kCanRx{0, 11, 9}, kCanTx{0, 12, 9};

  // CAN FD: 1 Mbit/s arbitration, 5 Mbit/s data, sample points ~80%.
  static constexpr std::uint32_t kCanNominal_bps = 1000000, kCanData_bps = 5000000, kCanSamplePoint_permille = 800;
  static constexpr stm32::FdcanTiming kCanTiming =
      stm32::fdcan_timing(kFdcanKernel_Hz, kCanNominal_bps, kCanData_bps, kCanSamplePoint_permille);

  // chip.cpp (target only)
  // HSE + PLL -> 170 MHz (stm32g4/clock.hpp); the first step that did not come up otherwise (HSI16 kept).
  [[nodiscard]] static stm32::BringUp clock_init();
  static void enable_peripheral_clocks();
};

}  // namespace hddservo::stm32g4

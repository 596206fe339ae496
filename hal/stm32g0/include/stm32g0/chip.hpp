// STM32G0B1 (RM0444): what the shared STM32 board (stm32_common/board.hpp) needs to know about this
// part and this board. Cortex-M0+ at 64 MHz, 2 NVIC priority bits.
//
// Clock tree (board_early_init, chip.cpp):
//   HSI16 -> PLL: /M 2 = 8 MHz -> xN 40 = VCO 320 MHz -> /R 5 = SYSCLK 64 MHz
//                                                      -> /Q 4 = 80 MHz FDCAN kernel
//   (HSI16, not HSE: the NUCLEO-G0B1RE has no HSE crystal fitted; see docs/hal.md for what
//   HSI16's accuracy means for the CAN FD data phase.)
//   AHB /1, APB /1: HCLK = PCLK = 64 MHz, TIM14 clock = PCLK = 64 MHz
//   Range 1 (reset default), flash 2 wait states + prefetch + instruction cache.
// Pins (board): SPI1 PA5 SCK / PA6 MISO / PA7 MOSI (AF0) + PA4 ADC CONVST/CS (TIM14_CH1, AF4); SPI2 PB13 SCK /
// PB14 MISO / PB15 MOSI (AF0) + PB12 DAC CS; PB1 VCM amplifier enable (active high, external
// pull-down); FDCAN1 PA11 RX / PA12 TX (AF3).
#pragma once

#include <cstddef>
#include <cstdint>

#include "stm32_common/bringup.hpp"
#include "stm32_common/fdcan_bit_timing.hpp"
#include "stm32_common/gpio.hpp"

namespace hddservo::stm32g0 {

struct RccRegs {
  volatile std::uint32_t CR;       // 0x00
  volatile std::uint32_t ICSCR;    // 0x04
  volatile std::uint32_t CFGR;     // 0x08
  volatile std::uint32_t PLLCFGR;  // 0x0C
  std::uint32_t reserved0[9];      // 0x10..0x30
  volatile std::uint32_t IOPENR;   // 0x34
  volatile std::uint32_t AHBENR;   // 0x38
  volatile std::uint32_t APBENR1;  // 0x3C
  volatile std::uint32_t APBENR2;  // 0x40
  std::uint32_t reserved1[4];      // 0x44..0x50
  volatile std::uint32_t CCIPR;    // 0x54
  volatile std::uint32_t CCIPR2;   // 0x58
};
static_assert(offsetof(RccRegs, IOPENR) == 0x34 && offsetof(RccRegs, APBENR2) == 0x40 &&
              offsetof(RccRegs, CCIPR2) == 0x58);

namespace rcc {
inline constexpr std::uint32_t kCrHsion = 1u << 8, kCrHsirdy = 1u << 10, kCrHsidivMask = 7u << 11;
inline constexpr std::uint32_t kCrHseon = 1u << 16, kCrHserdy = 1u << 17, kCrHsebyp = 1u << 18;
inline constexpr std::uint32_t kCrPllon = 1u << 24, kCrPllrdy = 1u << 25;
inline constexpr std::uint32_t kCfgrSwMask = 7u, kCfgrSwPll = 2u, kCfgrSwsMask = 7u << 3, kCfgrSwsPll = 2u << 3;
inline constexpr std::uint32_t kCfgrHpreMask = 0xFu << 8, kCfgrPpreMask = 7u << 12;
inline constexpr std::uint32_t kPllSrcHsi = 2u, kPllSrcHse = 3u, kPllMPos = 4, kPllNPos = 8, kPllQen = 1u << 24,
                               kPllQPos = 25;
inline constexpr std::uint32_t kPllRen = 1u << 28, kPllRPos = 29;
inline constexpr std::uint32_t kIopGpioA = 1u << 0, kIopGpioB = 1u << 1;
inline constexpr std::uint32_t kApb1Fdcan = 1u << 12, kApb1Spi2 = 1u << 14;
inline constexpr std::uint32_t kApb2Spi1 = 1u << 12, kApb2Tim14 = 1u << 15;
inline constexpr std::uint32_t kCcipr2FdcanMask = 3u << 8, kCcipr2FdcanPllq = 1u << 8;
}  // namespace rcc

struct FlashRegs {
  volatile std::uint32_t ACR;  // 0x00
};
namespace flash {
inline constexpr std::uint32_t kLatencyMask = 7u, kPrften = 1u << 8, kIcen = 1u << 9;
inline constexpr std::uint32_t kDbgSwen = 1u << 18;  // SWD enabled (reset value 1)
}  // namespace flash

// The PLL's source. HSI16 boots a NUCLEO-G0B1RE as shipped (no HSE crystal fitted) but is only
// good to -2/+1.5 % over temperature: enough for the servo timing, not for the CAN FD data
// phase's ~0.2 % (docs/hal.md). hse_bypass_8mhz takes an 8 MHz clock on PF0-OSC_IN (the ST-LINK's
// MCO or an oscillator) once the board provides one.
enum class PllSource : std::uint8_t { hsi16, hse_bypass_8mhz };
// PLLM for an 8 MHz PLL input from either source.
constexpr std::uint32_t pll_m(PllSource src) { return src == PllSource::hsi16 ? 2u : 1u; }

struct G0B1 {
  // Clocks
  static constexpr PllSource kPllSource = PllSource::hsi16;
  static constexpr std::uint32_t kHsi16_Hz = 16000000, kHseBypass_Hz = 8000000;
  static constexpr std::uint32_t kPllM = pll_m(kPllSource), kPllN = 40, kPllR = 5, kPllQ = 4;
  static constexpr std::uint32_t kPllIn_Hz = (kPllSource == PllSource::hsi16 ? kHsi16_Hz : kHseBypass_Hz) / kPllM;
  static constexpr std::uint32_t kVco_Hz = kPllIn_Hz * kPllN;
  static constexpr std::uint32_t kSysclk_Hz = kVco_Hz / kPllR;
  static constexpr std::uint32_t kFdcanKernel_Hz = kVco_Hz / kPllQ;
  static constexpr std::uint32_t kPclk_Hz = kSysclk_Hz;
  static constexpr std::uint32_t kTimerClock_Hz = kPclk_Hz;  // APB prescaler 1: x1
  static constexpr std::uint32_t kAdcSpiClock_Hz = kPclk_Hz;
  static constexpr std::uint32_t kDacSpiClock_Hz = kPclk_Hz;
  static constexpr std::uint32_t kFlashLatency = 2;  // range 1, 48 < HCLK <= 64 MHz
  static_assert(kHsi16_Hz / pll_m(PllSource::hsi16) == kHseBypass_Hz / pll_m(PllSource::hse_bypass_8mhz),
                "both sources give the same 8 MHz PLL input");
  static_assert(kPllM >= 1 && kPllM <= 8 && kPllIn_Hz >= 2660000 && kPllIn_Hz <= 16000000, "PLL input 2.66..16 MHz");
  static_assert(kPllN >= 8 && kPllN <= 86 && kVco_Hz >= 64000000 && kVco_Hz <= 344000000, "VCO 64..344 MHz");
  static_assert(kPllR >= 2 && kPllR <= 8 && kPllQ >= 2 && kPllQ <= 8 && kVco_Hz % kPllR == 0 && kVco_Hz % kPllQ == 0);
  static_assert(kSysclk_Hz == 64000000, "SYSCLK 64 MHz");
  static_assert(kFdcanKernel_Hz == 80000000);

  // SPI master MISO setup time tsu(MI) (the part's datasheet, SPI characteristics; the value the
  // ADC's SCLK is derived from, ChipChecks). 5 ns: see docs/hal.md for its source.
  static constexpr std::uint32_t kSpiMisoSetup_ns = 5;

  // Base addresses (RM0444 2.2)
  static constexpr std::uintptr_t kRcc = 0x40021000, kFlash = 0x40022000;
  static constexpr std::uintptr_t kGpioA = 0x50000000;        // IOPORT, + 0x400 per port
  static constexpr std::uintptr_t kAdcSpi = 0x40013000;       // SPI1
  static constexpr std::uintptr_t kDacSpi = 0x40003800;       // SPI2
  static constexpr std::uintptr_t kSampleTimer = 0x40002000;  // TIM14
  static constexpr std::uintptr_t kFdcan1 = 0x40006400, kFdcanConfig = 0x40006500;
  static constexpr std::uintptr_t kFdcan1Ram = 0x4000B400;  // SRAMCAN, FDCAN1's 0x350 bytes first

  // CONVST/CS = TIM14 channel 1 output on PA4 (AF4).
  static constexpr std::uint32_t kConvstChannel = 1;

  // Interrupts and priorities (2 bits: 0 highest .. 3)
  static constexpr std::uint32_t kNvicPrioBits = 2;
  static constexpr std::uint32_t kIrqSampleTimer = 19;  // TIM14
  static constexpr std::uint32_t kIrqFdcan = 21;        // TIM16_FDCAN_IT0 (interrupt line 0 of FDCAN1/2)
  static constexpr std::uint32_t kPrioSample = 0;
  static constexpr std::uint32_t kPrioCan = 2;

  // Pins
  static constexpr stm32::Pin kAdcSck{0, 5, 0}, kAdcMiso{0, 6, 0}, kAdcMosi{0, 7, 0}, kAdcConvst{0, 4, 4};
  static constexpr stm32::Pin kDacSck{1, 13, 0}, kDacMiso{1, 14, 0}, kDacMosi{1, 15, 0}, kDacCs{1, 12};
  static constexpr stm32::Pin kAmpEnable{1, 1};
  static constexpr stm32::Pin kCanRx{0, 11, 3}, kCanTx{0, 12, 3};

  static constexpr std::uint32_t kCanNominal_bps = 1000000, kCanData_bps = 5000000, kCanSamplePoint_permille = 800;
  static constexpr stm32::FdcanTiming kCanTiming =
      stm32::fdcan_timing(kFdcanKernel_Hz, kCanNominal_bps, kCanData_bps, kCanSamplePoint_permille);

  // HSI16 + PLL -> 64 MHz (stm32g0/clock.hpp); the first step that did not come up otherwise.
  [[nodiscard]] static stm32::BringUp clock_init();
  static void enable_peripheral_clocks();
};

}  // namespace hddservo::stm32g0

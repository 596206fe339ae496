// Register blocks of the peripherals the STM32G4 and STM32G0 backends share (same IP on both
// parts: RM0440 for the STM32G474, RM0444 for the STM32G0B1). Only what the drivers use; layouts
// and bit positions written from the reference manuals, offsets checked below. Chip-specific
// blocks (RCC, FLASH, PWR) and base addresses live in stm32g4/config.hpp and stm32g0/config.hpp.
#pragma once

#include <cstddef>
#include <cstdint>

namespace hddservo::stm32 {

// --- GPIO (G4: AHB2 at 0x48000000; G0: IOPORT at 0x50000000, 0x400 per port) -------------------
// The G0's IOPORT is reachable by the Cortex-M0+ core only (not by DMA): pins that must move at a
// hardware instant are timer outputs (sample_timer.hpp).
struct GpioRegs {
  volatile std::uint32_t MODER;    // 0x00: 2 bits per pin: 00 input, 01 output, 10 AF, 11 analog
  volatile std::uint32_t OTYPER;   // 0x04: 0 push-pull
  volatile std::uint32_t OSPEEDR;  // 0x08: 2 bits per pin: 11 very high
  volatile std::uint32_t PUPDR;    // 0x0C
  volatile std::uint32_t IDR;      // 0x10
  volatile std::uint32_t ODR;      // 0x14
  volatile std::uint32_t BSRR;     // 0x18: write-only, bit n sets pin n, bit n+16 resets it
  volatile std::uint32_t LCKR;     // 0x1C
  volatile std::uint32_t AFR[2];   // 0x20, 0x24: 4 bits per pin
  volatile std::uint32_t BRR;      // 0x28
};
static_assert(offsetof(GpioRegs, BSRR) == 0x18 && offsetof(GpioRegs, AFR) == 0x20 && offsetof(GpioRegs, BRR) == 0x28);

// --- SPI (SPI1 0x40013000, SPI2 0x40003800 on both parts) -------------------------------------
// DR is accessed 16 bits wide: with DS = 16 bits a 32-bit write would queue two frames.
struct SpiRegs {
  volatile std::uint32_t CR1;  // 0x00
  volatile std::uint32_t CR2;  // 0x04
  volatile std::uint32_t SR;   // 0x08
  volatile std::uint16_t DR;   // 0x0C
  std::uint16_t reserved0;
  volatile std::uint32_t CRCPR;    // 0x10
  volatile std::uint32_t RXCRCR;   // 0x14
  volatile std::uint32_t TXCRCR;   // 0x18
  volatile std::uint32_t I2SCFGR;  // 0x1C
  volatile std::uint32_t I2SPR;    // 0x20
};
static_assert(offsetof(SpiRegs, SR) == 0x08 && offsetof(SpiRegs, DR) == 0x0C && offsetof(SpiRegs, I2SPR) == 0x20);

namespace spi {
inline constexpr std::uint32_t kCr1Cpha = 1u << 0;
inline constexpr std::uint32_t kCr1Cpol = 1u << 1;
inline constexpr std::uint32_t kCr1Mstr = 1u << 2;
inline constexpr std::uint32_t kCr1BrPos = 3;  // BR[2:0]: f_PCLK / 2^(BR+1)
inline constexpr std::uint32_t kCr1Spe = 1u << 6;
inline constexpr std::uint32_t kCr1Ssi = 1u << 8;
inline constexpr std::uint32_t kCr1Ssm = 1u << 9;
inline constexpr std::uint32_t kCr2DsPos = 8;  // DS[3:0]: data size - 1
inline constexpr std::uint32_t kCr2Frxth = 1u << 12;
inline constexpr std::uint32_t kSrRxne = 1u << 0;
inline constexpr std::uint32_t kSrTxe = 1u << 1;
inline constexpr std::uint32_t kSrOvr = 1u << 6;
inline constexpr std::uint32_t kSrBsy = 1u << 7;
}  // namespace spi

// --- General-purpose timer (G474 TIM3 0x40000400, G0B1 TIM14 0x40002000) ----------------------
// The layout of TIM2/3/4 (RM0440) and TIM14 (RM0444; its CR2, SMCR, CCMR2, RCR, CCR2-4 are
// reserved and never written for channel 1).
struct TimerRegs {
  volatile std::uint32_t CR1;      // 0x00
  volatile std::uint32_t CR2;      // 0x04
  volatile std::uint32_t SMCR;     // 0x08
  volatile std::uint32_t DIER;     // 0x0C
  volatile std::uint32_t SR;       // 0x10
  volatile std::uint32_t EGR;      // 0x14
  volatile std::uint32_t CCMR[2];  // 0x18, 0x1C: channels 1-2, 3-4
  volatile std::uint32_t CCER;     // 0x20
  volatile std::uint32_t CNT;      // 0x24
  volatile std::uint32_t PSC;      // 0x28
  volatile std::uint32_t ARR;      // 0x2C
  volatile std::uint32_t RCR;      // 0x30
  volatile std::uint32_t CCR[4];   // 0x34..0x40
};
static_assert(offsetof(TimerRegs, DIER) == 0x0C && offsetof(TimerRegs, CCMR) == 0x18 &&
              offsetof(TimerRegs, CCER) == 0x20);
static_assert(offsetof(TimerRegs, CNT) == 0x24 && offsetof(TimerRegs, ARR) == 0x2C && offsetof(TimerRegs, CCR) == 0x34);

namespace tim {
inline constexpr std::uint32_t kCr1Cen = 1u << 0;
inline constexpr std::uint32_t kCr1Urs = 1u << 2;  // only overflow raises the update IRQ
inline constexpr std::uint32_t kCr1Arpe = 1u << 7;
inline constexpr std::uint32_t kDierUie = 1u << 0;
inline constexpr std::uint32_t kSrUif = 1u << 0;
inline constexpr std::uint32_t kEgrUg = 1u << 0;
// CCMRx output compare, channel 1 positions (channel 2: + 8): OC1PE bit 3, OC1M[2:0] bits 6:4,
// OC1M[3] bit 16.
inline constexpr std::uint32_t kCcmrOcPe = 1u << 3;
inline constexpr std::uint32_t kCcmrOcmPos = 4;
inline constexpr std::uint32_t kCcmrOcm3Pos = 16;
inline constexpr std::uint32_t kOcmForcedInactive = 4u;  // 0100: OCxREF low
inline constexpr std::uint32_t kOcmPwm1 = 6u;            // 0110: active while CNT < CCR (upcounting)
inline constexpr std::uint32_t kCcerCcE = 1u << 0;       // CC1E; CC1P (bit 1) 0 = active high
}  // namespace tim

// --- FDCAN (FDCAN1 0x40006400, FDCAN_CONFIG 0x40006500 on both parts; message RAM differs) ------
struct FdcanRegs {
  volatile std::uint32_t CREL;    // 0x000
  volatile std::uint32_t ENDN;    // 0x004
  std::uint32_t reserved0;        // 0x008
  volatile std::uint32_t DBTP;    // 0x00C
  volatile std::uint32_t TEST;    // 0x010
  volatile std::uint32_t RWD;     // 0x014
  volatile std::uint32_t CCCR;    // 0x018
  volatile std::uint32_t NBTP;    // 0x01C
  volatile std::uint32_t TSCC;    // 0x020
  volatile std::uint32_t TSCV;    // 0x024
  volatile std::uint32_t TOCC;    // 0x028
  volatile std::uint32_t TOCV;    // 0x02C
  std::uint32_t reserved1[4];     // 0x030..0x03C
  volatile std::uint32_t ECR;     // 0x040
  volatile std::uint32_t PSR;     // 0x044
  volatile std::uint32_t TDCR;    // 0x048
  std::uint32_t reserved2;        // 0x04C
  volatile std::uint32_t IR;      // 0x050
  volatile std::uint32_t IE;      // 0x054
  volatile std::uint32_t ILS;     // 0x058
  volatile std::uint32_t ILE;     // 0x05C
  std::uint32_t reserved3[8];     // 0x060..0x07C
  volatile std::uint32_t RXGFC;   // 0x080
  volatile std::uint32_t XIDAM;   // 0x084
  volatile std::uint32_t HPMS;    // 0x088
  std::uint32_t reserved4;        // 0x08C
  volatile std::uint32_t RXF0S;   // 0x090
  volatile std::uint32_t RXF0A;   // 0x094
  volatile std::uint32_t RXF1S;   // 0x098
  volatile std::uint32_t RXF1A;   // 0x09C
  std::uint32_t reserved5[8];     // 0x0A0..0x0BC
  volatile std::uint32_t TXBC;    // 0x0C0
  volatile std::uint32_t TXFQS;   // 0x0C4
  volatile std::uint32_t TXBRP;   // 0x0C8
  volatile std::uint32_t TXBAR;   // 0x0CC
  volatile std::uint32_t TXBCR;   // 0x0D0
  volatile std::uint32_t TXBTO;   // 0x0D4
  volatile std::uint32_t TXBCF;   // 0x0D8
  volatile std::uint32_t TXBTIE;  // 0x0DC
  volatile std::uint32_t TXBCIE;  // 0x0E0
  volatile std::uint32_t TXEFS;   // 0x0E4
  volatile std::uint32_t TXEFA;   // 0x0E8
};
static_assert(offsetof(FdcanRegs, DBTP) == 0x00C && offsetof(FdcanRegs, CCCR) == 0x018 &&
              offsetof(FdcanRegs, NBTP) == 0x01C);
static_assert(offsetof(FdcanRegs, ECR) == 0x040 && offsetof(FdcanRegs, PSR) == 0x044 &&
              offsetof(FdcanRegs, TDCR) == 0x048);
static_assert(offsetof(FdcanRegs, IR) == 0x050 && offsetof(FdcanRegs, ILE) == 0x05C &&
              offsetof(FdcanRegs, RXGFC) == 0x080);
static_assert(offsetof(FdcanRegs, RXF0S) == 0x090 && offsetof(FdcanRegs, RXF0A) == 0x094);
static_assert(offsetof(FdcanRegs, TXBC) == 0x0C0 && offsetof(FdcanRegs, TXFQS) == 0x0C4 &&
              offsetof(FdcanRegs, TXBAR) == 0x0CC);
static_assert(offsetof(FdcanRegs, TXEFA) == 0x0E8);

struct FdcanConfigRegs {
  volatile std::uint32_t CKDIV;  // 0x000 (FDCAN_CONFIG base): kernel clock divider, 0 = /1
};

// --- NVIC (0xE000E100, architectural) ----------------------------------------------------------
// IPR is accessed as words: ARMv6-M (the G0's Cortex-M0+) has no byte access to it.
struct NvicRegs {
  volatile std::uint32_t ISER[16];  // 0x000
  std::uint32_t reserved0[16];
  volatile std::uint32_t ICER[16];  // 0x080
  std::uint32_t reserved1[16];
  volatile std::uint32_t ISPR[16];  // 0x100
  std::uint32_t reserved2[16];
  volatile std::uint32_t ICPR[16];  // 0x180
  std::uint32_t reserved3[16];
  volatile std::uint32_t IABR[16];  // 0x200
  std::uint32_t reserved4[48];
  volatile std::uint32_t IPR[124];  // 0x300
};
static_assert(offsetof(NvicRegs, ICER) == 0x080 && offsetof(NvicRegs, ICPR) == 0x180 &&
              offsetof(NvicRegs, IPR) == 0x300);
inline constexpr std::uintptr_t kNvicBase = 0xE000E100u;

}  // namespace hddservo::stm32

// The servo board of both STM32 backends, over a chip description (stm32g4/chip.hpp,
// stm32g0/chip.hpp): models hal::Board. The peripherals are the same IP on both parts; the chip
// supplies base addresses, clocks, pins, interrupt numbers, DMAMUX request ids and the RCC enables.
//
//   adc    ADS8681 on SPI1, CONVST/CS a PWM output of the sample timer (ads8681.hpp)
//   dac    DAC8831 on SPI2 + amplifier enable pin (dac8831.hpp)
//   can    FDCAN1, 1 Mbit/s nominal, 5 Mbit/s data, RX FIFO 0 + TX FIFO (fdcan.hpp)
//   timer  G474 TIM3 / G0B1 TIM14, update = sample instant, 10 kHz (sample_timer.hpp)
//   flash  the parameter store and the write lock's store in bank 2 (drive_store.hpp, drive_lock.hpp)
#pragma once

#include <cstdint>

#include "control/signals.hpp"
#include "hal/interfaces.hpp"
#include "stm32_common/ads8681.hpp"
#include "stm32_common/bringup.hpp"
#include "stm32_common/dac8831.hpp"
#include "stm32_common/drive_lock.hpp"
#include "stm32_common/drive_store.hpp"
#include "stm32_common/fdcan.hpp"
#include "stm32_common/gpio.hpp"
#include "stm32_common/nvic.hpp"
#include "stm32_common/regs.hpp"
#include "stm32_common/safe_state.hpp"
#include "stm32_common/sample_timer.hpp"
#include "stm32_common/spi.hpp"

namespace hddservo::stm32 {

template <class T>
inline T* peripheral(std::uintptr_t address) {
  return reinterpret_cast<T*>(address);
}

// Compile-time facts every chip description must satisfy.
template <class Chip>
struct ChipChecks {
  using Timer =
      SampleTimer<Chip::kTimerClock_Hz, static_cast<std::uint32_t>(control::kSampleRate_Hz), Chip::kConvstChannel>;
  static_assert(Timer::kPeriod_ns == 100000u, "the sample period must be exactly 100 us");
  static_assert(Timer::kPeriod_ns == 1000000000u / static_cast<std::uint32_t>(control::kSampleRate_Hz),
                "the sample timer must run at the rate the control law was discretized for");
  static constexpr FdcanTiming kCan = Chip::kCanTiming;
  static_assert(kCan.nominal.valid && kCan.data.valid, "no exact FDCAN bit timing at this kernel clock");
  static_assert(kCan.nominal.bit_rate(Chip::kFdcanKernel_Hz) * kCan.nominal.brp * kCan.nominal.quanta() ==
                Chip::kFdcanKernel_Hz);
  static_assert(kCan.nominal.bit_rate(Chip::kFdcanKernel_Hz) == Chip::kCanNominal_bps, "nominal bit rate not exact");
  static_assert(kCan.data.bit_rate(Chip::kFdcanKernel_Hz) == Chip::kCanData_bps, "data bit rate not exact");
  static_assert(kCan.nominal.sample_point_permille() >= 750 && kCan.nominal.sample_point_permille() <= 850,
                "nominal sample point not ~80%");
  static_assert(kCan.data.sample_point_permille() >= 750 && kCan.data.sample_point_permille() <= 850,
                "data sample point not ~80%");
  // ADC SCLK from the SDO timing (ads8681.hpp): the fastest divider whose half period covers
  // tD_CKDO + wiring + tsu(MI); checked again in picoseconds on the divider actually chosen.
  static constexpr std::uint32_t kAdcMaxSclk_Hz = Ads8681Traits::max_sclk_hz(Chip::kSpiMisoSetup_ns);
  static constexpr std::uint32_t kAdcSpiBr = spi_baud_field(Chip::kAdcSpiClock_Hz, kAdcMaxSclk_Hz);
  static_assert(kAdcSpiBr < 8, "ADC SPI clock too fast");
  static constexpr std::uint32_t kAdcSclk_Hz = spi_sclk_hz(Chip::kAdcSpiClock_Hz, kAdcSpiBr);
  static constexpr std::uint64_t kAdcHalfPeriod_ps = 500000000000ull / kAdcSclk_Hz;
  static_assert(kAdcHalfPeriod_ps >= 1000ull * Ads8681Traits::required_half_period_ns(Chip::kSpiMisoSetup_ns),
                "ADS8681 SDO is not valid at the master's capture edge at this SCLK");
  static_assert(spi_baud_field(Chip::kDacSpiClock_Hz, Dac8831Traits::kMaxSclk_Hz) < 8, "DAC SPI clock too fast");
  static constexpr std::uint32_t kAdcCr1 = spi_cr1(kAdcSpiBr, Ads8681Traits::kSpiMode);
  static constexpr std::uint32_t kDacCr1 =
      spi_cr1(spi_baud_field(Chip::kDacSpiClock_Hz, Dac8831Traits::kMaxSclk_Hz), Dac8831Traits::kSpiMode);
  static constexpr std::uint32_t kConversionTicks =
      Timer::ticks_for_ns(Ads8681Traits::kConversionTime_ns + Ads8681Traits::kConvstEdgeMargin_ns);
  static_assert(kConversionTicks < Timer::kArr, "the conversion must end inside the sample period");
  // The ADS8681's power-up time in sample-timer periods, rounded up.
  static constexpr std::uint32_t kAdcPowerUpPeriods =
      (Ads8681Traits::kPowerUp_us * 1000u + Timer::kPeriod_ns - 1u) / Timer::kPeriod_ns;
  static constexpr SafeStateConfig kSafeState{Chip::kAmpEnable.pin, Chip::kDacCs.pin, kDacCr1, kSpiCr2Frame16};
};

template <class Chip>
struct ServoBoard {
  using Checks = ChipChecks<Chip>;
  using Timer = typename Checks::Timer;
  using Adc = Ads8681<SpiRegs, GpioRegs, TimerRegs>;
  using Dac = Dac8831<SpiRegs, GpioRegs>;
  using Can = Fdcan;
  using Nv = Nvic<Chip::kNvicPrioBits>;
  // Telemetry and capture in ServoApp with a 512-word (2 KiB) capture buffer: 512 samples of one
  // signal, 128 of four (servo-fw's is 64 KiB; the images' RAM budget is 16 KiB, docs/telemetry.md).
  static constexpr std::uint32_t kCaptureWords = 512;
  // The write lock (stm32_common/drive_lock.hpp): fitted unless the build says bench
  // (-DHDDSERVO_BENCH_OPEN=ON), which answers every security request "open".
  static constexpr bool kWriteLockFitted = !kBenchOpen;
  // SAVE / LOAD on the two-slot store in bank 2 (stm32_common/drive_store.hpp), bench or not.
  using Storage = DriveStore<>::Adapter;

  static GpioRegs* port(std::uint32_t index) { return peripheral<GpioRegs>(Chip::kGpioA + 0x400u * index); }
  Adc adc;
  Dac dac;
  Can can;
  Timer timer;

  ServoBoard()
      : adc({peripheral<SpiRegs>(Chip::kAdcSpi), port(Chip::kAdcConvst.port_index), Chip::kAdcConvst.pin,
             peripheral<TimerRegs>(Chip::kSampleTimer), Checks::kConversionTicks}),
        dac({peripheral<SpiRegs>(Chip::kDacSpi), port(Chip::kDacCs.port_index), Chip::kDacCs.pin,
             port(Chip::kAmpEnable.port_index), Chip::kAmpEnable.pin}),
        can({peripheral<FdcanRegs>(Chip::kFdcan1), peripheral<volatile std::uint32_t>(Chip::kFdcan1Ram),
             peripheral<FdcanConfigRegs>(Chip::kFdcanConfig), Chip::kCanTiming, true}),
        timer(peripheral<TimerRegs>(Chip::kSampleTimer)) {}

  // Clocks of the peripherals, pins, converters (amplifier off, zero code), the sample timer
  // (stopped, CONVST forced low) and then the CONVST pin handed to it, FDCAN and the interrupt
  // priorities. The first step that failed otherwise.
  [[nodiscard]] BringUp init() {
    Chip::enable_peripheral_clocks();
    for (const Pin& p : {Chip::kAdcSck, Chip::kAdcMiso, Chip::kAdcMosi, Chip::kDacSck, Chip::kDacMiso, Chip::kDacMosi,
                         Chip::kCanRx, Chip::kCanTx}) {
      gpio_configure(port(p.port_index), p.pin, PinMode::alternate, p.af);
    }
    // Outputs get their idle level before they drive: amplifier off, DAC CS high, CONVST low.
    gpio_reset(port(Chip::kAmpEnable.port_index), Chip::kAmpEnable.pin);
    gpio_set(port(Chip::kDacCs.port_index), Chip::kDacCs.pin);
    gpio_reset(port(Chip::kAdcConvst.port_index), Chip::kAdcConvst.pin);
    for (const Pin& p : {Chip::kAmpEnable, Chip::kDacCs, Chip::kAdcConvst}) {
      gpio_configure(port(p.port_index), p.pin, PinMode::output);
    }
    dac.init(Checks::kDacCr1);
    timer.init(Checks::kConversionTicks);
    // The ADS8681 powered up with the board: its power-up time, counted by the sample timer.
    if (!timer.wait_periods(Checks::kAdcPowerUpPeriods)) return BringUp::timer_stalled;
    if (const BringUp adc_result = adc.init(Checks::kAdcCr1); adc_result != BringUp::ok) return adc_result;
    // From here the timer drives CONVST/CS (forced low until start()).
    gpio_configure(port(Chip::kAdcConvst.port_index), Chip::kAdcConvst.pin, PinMode::alternate, Chip::kAdcConvst.af);
    const bool can_ok = can.init();
    NvicRegs* nvic = peripheral<NvicRegs>(kNvicBase);
    Nv::set_priority(nvic, Chip::kIrqSampleTimer, Chip::kPrioSample);
    Nv::set_priority(nvic, Chip::kIrqFdcan, Chip::kPrioCan);
    Nv::clear_pending(nvic, Chip::kIrqSampleTimer);
    Nv::enable(nvic, Chip::kIrqSampleTimer);
    Nv::enable(nvic, Chip::kIrqFdcan);
    return can_ok ? BringUp::ok : BringUp::fdcan_init;
  }

  // Amplifier on, sample timer running: the first sample interrupt follows 100 us later.
  void start() {
    dac.write_zero();
    dac.enable_amplifier(true);
    timer.start();
  }

  // The safe state from constants only (see safe_state.hpp); board_safe_state() calls this.
  static void safe_state() {
    mask_interrupts();
    vcm_safe_state(port(Chip::kAmpEnable.port_index), port(Chip::kDacCs.port_index), peripheral<SpiRegs>(Chip::kDacSpi),
                   Checks::kSafeState);
  }
};

}  // namespace hddservo::stm32

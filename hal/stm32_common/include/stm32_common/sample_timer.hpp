// The sample timer: a general-purpose timer (G474 TIM3, G0B1 TIM14) whose update event is the
// sample instant and whose output-compare channel drives the ADC's CONVST/CS pin in hardware.
// Its update interrupt is the sample interrupt. PSC/ARR are computed at compile time from the
// timer clock and the sample rate, and the build fails unless the period is exact.
//
// CONVST/CS in PWM mode 1 (active high while CNT < CCR): the pin rises at the update event (the
// conversion starts on the timer edge, not when the handler gets to run) and falls at CNT = CCR =
// the conversion time, which opens the ADC's data frame; the sample interrupt clocks the frame
// once CNT shows it has fallen (ads8681.hpp). Timer pins are driven from every bus master's
// point of view alike: nothing depends on a DMA reaching GPIO (on the G0B1 it cannot: IOPORT is
// on the core's private bus only).
#pragma once

#include <cstdint>

#include "stm32_common/mmio.hpp"
#include "stm32_common/regs.hpp"

namespace hddservo::stm32 {

struct TimerDivider {
  std::uint32_t psc = 0;  // register values: the counter clock is f / (PSC + 1)
  std::uint32_t arr = 0;  // the period is ARR + 1 counter ticks
  bool exact = false;
};

// The smallest prescaler that lets a 16-bit ARR hold the period, exactly: the finest counter
// resolution (the ADC driver reads CNT to time the conversion from the update event).
constexpr TimerDivider timer_divider(std::uint32_t clock_hz, std::uint32_t rate_hz) {
  if (rate_hz == 0 || clock_hz % rate_hz != 0) return {};
  const std::uint32_t ticks = clock_hz / rate_hz;
  for (std::uint32_t prescale = 1; prescale <= 65536u; ++prescale) {
    if (ticks % prescale == 0 && ticks / prescale <= 65536u && ticks / prescale >= 2u) {
      return {prescale - 1u, ticks / prescale - 1u, true};
    }
  }
  return {};
}

// CCMRx bits of output-compare channel `channel` (1..4): CCxS (00 = output), OCxFE, OCxPE,
// OCxM[2:0], OCxCE and OCxM[3]; the odd/even channel of a CCMR word sit 8 bits apart.
constexpr std::uint32_t tim_ccmr_shift(std::uint32_t channel) { return 8u * ((channel - 1u) & 1u); }
constexpr std::uint32_t tim_ccmr_mask(std::uint32_t channel) { return (0xFFu | (1u << 16)) << tim_ccmr_shift(channel); }
constexpr std::uint32_t tim_ccmr_oc(std::uint32_t channel, std::uint32_t ocm) {
  return (tim::kCcmrOcPe | ((ocm & 7u) << tim::kCcmrOcmPos) | ((ocm >> 3) << tim::kCcmrOcm3Pos))
         << tim_ccmr_shift(channel);
}
constexpr std::uint32_t tim_ccer_mask(std::uint32_t channel) { return 0xFu << (4u * (channel - 1u)); }
constexpr std::uint32_t tim_ccer_enable(std::uint32_t channel) { return tim::kCcerCcE << (4u * (channel - 1u)); }

// Regs: TimerRegs on the target; host tests pass a fake whose SR raises UIF.
template <std::uint32_t kClock_Hz, std::uint32_t kRate_Hz, std::uint32_t kConvstChannel, class Regs = TimerRegs>
class SampleTimer {
 public:
  static_assert(kConvstChannel >= 1 && kConvstChannel <= 4, "timer channels are 1..4");
  static constexpr TimerDivider kDivider = timer_divider(kClock_Hz, kRate_Hz);
  static_assert(kDivider.exact, "no PSC/ARR pair gives this sample rate exactly from this timer clock");
  static constexpr std::uint32_t kPsc = kDivider.psc;
  static constexpr std::uint32_t kArr = kDivider.arr;
  static constexpr std::uint64_t kPeriodClocks = std::uint64_t{kPsc + 1u} * (kArr + 1u);
  static_assert(kPeriodClocks * kRate_Hz == kClock_Hz, "the timer period is not exactly 1 / rate");
  static_assert((kPeriodClocks * 1000000000ull) % kClock_Hz == 0, "the period is not a whole number of ns");
  static constexpr std::uint32_t kPeriod_ns = static_cast<std::uint32_t>(kPeriodClocks * 1000000000ull / kClock_Hz);
  static constexpr std::uint32_t kCounterClock_Hz = kClock_Hz / (kPsc + 1u);
  static constexpr std::uint32_t kChannel = kConvstChannel;
  // Polls of SR for one update event: a period is kPeriodClocks CPU cycles at most (timer clock =
  // CPU clock here), a poll >= 2 cycles.
  static constexpr std::uint32_t kPeriodPolls = static_cast<std::uint32_t>(kPeriodClocks);

  // Counter ticks covering at least `ns` (rounded up).
  static constexpr std::uint32_t ticks_for_ns(std::uint32_t ns) {
    return static_cast<std::uint32_t>((std::uint64_t{ns} * kCounterClock_Hz + 999999999ull) / 1000000000ull);
  }

  explicit SampleTimer(Regs* regs) : regs_(regs) {}

  // Stopped, prescaler loaded, CONVST channel in forced-inactive mode (pin low) with CCR =
  // convst_ticks, update interrupt enabled.
  void init(std::uint32_t convst_ticks) {
    regs_->CR1 = tim::kCr1Arpe | tim::kCr1Urs;
    regs_->PSC = kPsc;
    regs_->ARR = kArr;
    regs_->CNT = 0u;
    regs_->CCR[kChannel - 1u] = convst_ticks;
    reg_modify(regs_->CCMR[(kChannel - 1u) / 2u], tim_ccmr_mask(kChannel),
               tim_ccmr_oc(kChannel, tim::kOcmForcedInactive));
    reg_modify(regs_->CCER, tim_ccer_mask(kChannel), tim_ccer_enable(kChannel));  // active high
    regs_->EGR = tim::kEgrUg;  // load PSC/ARR/CCR now (URS: no interrupt for this)
    regs_->SR = 0u;
    regs_->DIER = tim::kDierUie;
  }
  // CONVST in PWM mode 1, then the counter: the pin rises now (a conversion nobody reads) and at
  // every update from here on.
  void start() {
    reg_modify(regs_->CCMR[(kChannel - 1u) / 2u], tim_ccmr_mask(kChannel), tim_ccmr_oc(kChannel, tim::kOcmPwm1));
    reg_set(regs_->CR1, tim::kCr1Cen);
  }
  void stop() {
    reg_clear(regs_->CR1, tim::kCr1Cen);
    reg_modify(regs_->CCMR[(kChannel - 1u) / 2u], tim_ccmr_mask(kChannel),
               tim_ccmr_oc(kChannel, tim::kOcmForcedInactive));
  }

  // Before start(), interrupt not yet enabled in the NVIC: lets `periods` update events pass
  // (CONVST stays forced low), then leaves the timer stopped at 0 with no flag pending. A wait
  // timed by the timer, not by instruction counts. False if an update never came (timer dead).
  [[nodiscard]] bool wait_periods(std::uint32_t periods) {
    regs_->CNT = 0u;
    regs_->SR = 0u;
    reg_set(regs_->CR1, tim::kCr1Cen);
    bool ok = true;
    for (std::uint32_t i = 0; i < periods && ok; ++i) {
      ok = wait_bits(regs_->SR, tim::kSrUif, tim::kSrUif, kPeriodPolls);
      regs_->SR = ~tim::kSrUif;
    }
    reg_clear(regs_->CR1, tim::kCr1Cen);
    regs_->CNT = 0u;
    regs_->SR = 0u;
    return ok;
  }

  // In the interrupt handler: true (and the flag cleared) if this was the update event. SR is
  // rc_w0: writing 0 to UIF clears it, the other bits are not touched by writing 1.
  [[nodiscard]] bool acknowledge() {
    if ((regs_->SR & tim::kSrUif) == 0u) return false;
    regs_->SR = ~tim::kSrUif;
    return true;
  }
  // Counter ticks since the last update event.
  std::uint32_t counter() const { return regs_->CNT; }
  Regs* regs() const { return regs_; }

 private:
  Regs* regs_;
};

}  // namespace hddservo::stm32

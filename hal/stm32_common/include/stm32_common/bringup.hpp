// Why the board did not come up: the first failing step of clock_init() or ServoBoard::init().
// run_firmware() keeps it in g_bringup (readable over SWD: `p hddservo::stm32::g_bringup`) before
// it puts the board in the safe state; no step waits without a bound, so a missing crystal, a dead
// converter or a stalled timer ends here instead of hanging.
#pragma once

#include <cstdint>

namespace hddservo::stm32 {

enum class BringUp : std::uint8_t {
  ok = 0,
  hsi_not_ready = 1,        // HSI16 did not report ready
  hse_not_ready = 2,        // HSE (crystal) did not start
  flash_latency = 3,        // the flash wait states did not read back
  pll_not_locked = 4,       // PLLRDY never set
  sysclk_not_switched = 5,  // SWS did not show the PLL
  timer_stalled = 6,        // the sample timer's update flag never set (power-up wait)
  adc_spi = 7,              // an ADS8681 command frame did not complete
  adc_range = 8,            // RANGE_SEL_REG read back other than written
  fdcan_init = 9,           // FDCAN did not answer the INIT handshake
};

}  // namespace hddservo::stm32

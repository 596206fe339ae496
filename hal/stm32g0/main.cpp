// hddservo firmware for the STM32G0B1: ServoApp over the G0B1 board.
//   TIM14 (IRQ 19, priority 0)            the sample interrupt: ADC latch -> step -> DAC write
//   TIM16_FDCAN_IT0 (IRQ 21, priority 2)  counts RX FIFO 0 message-lost events
//   main, background                      ServoApp::service(): CAN parameter service, SAVE/LOAD, HEARTBEAT,
//                                         FAULT
//   NMI                                   a bank-2 flash ECC error is absorbed, else safe state
//   HardFault / Default_Handler           board_safe_state(): amplifier off + zero code, first
// Note: the adaptive NN law does not fit the 100 us period on this core (docs/targets.md); PID does.
#include "cortex_m/startup.h"
#include "stm32_common/firmware.hpp"
#include "stm32g0/board.hpp"

namespace {
using hddservo::stm32g0::Board;
using hddservo::stm32g0::G0B1;
Board board;
hddservo::drive::ServoApp<Board> app{board, hddservo::stm32::kNodeId};
hddservo::stm32::BringUp clock_status =
    hddservo::stm32::BringUp::ok;  // set by board_early_init (before the constructors)
// The parameter store in bank 2: the stored set at boot, SAVE while running (drive_store.hpp).
using Store = hddservo::stm32::DriveStore<>;
Store store{Store::on_chip(hddservo::stm32::kG0FlashBanks)};
#if !HDDSERVO_BENCH_OPEN
// Locked by default: key page, flash epoch + failure count (stm32_common/drive_lock.hpp); the
// G0B1 has no RNG (stm32g0b1xx.h defines none), so no boot entropy.
using Lock = hddservo::stm32::DriveLock<hddservo::drive::ServoApp<Board>>;
Lock lock{Lock::on_chip(hddservo::stm32::kG0FlashBanks)};
#endif
}  // namespace

extern "C" void board_early_init() { clock_status = G0B1::clock_init(); }
extern "C" void board_safe_state() { Board::safe_state(); }
// An ECC double error on reading a torn bank-2 double word (a save or a lock record cut by a
// power loss) is absorbed: the reading store sees it as unreadable. Anything else: safe state.
extern "C" void NMI_Handler() {
  namespace s = hddservo::stm32;
  if (s::on_flash_ecc_nmi(reinterpret_cast<s::FlashRegs*>(s::kFlashRegsBase), s::kG0FlashBanks, s::g_flash_ecc_errors))
    return;
  Board::safe_state();
  for (;;) __asm volatile("wfi");
}

extern "C" void IRQ19_Handler() {  // TIM14 update (its CH1 output is CONVST/CS)
  if (board.timer.acknowledge()) app.on_sample_interrupt();
}
extern "C" void IRQ21_Handler() { board.can.on_interrupt(); }

int main() {
  // Before the sample timer starts: the first sample runs with the stored set (or the defaults).
  (void)store.boot(app);
#if !HDDSERVO_BENCH_OPEN
  (void)lock.attach(app, 0);  // not ready: stays locked
#endif
  hddservo::stm32::run_firmware(board, app, clock_status);
}

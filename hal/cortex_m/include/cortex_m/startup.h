/* Board hooks of the chip-independent Cortex-M startup (hal/cortex_m/startup.c, vectors.S).
 * Every hook is a weak symbol with a safe default; a board or test image overrides it by
 * defining a function with the same name (C linkage). Usable from C and C++. */
#ifndef CORTEX_M_STARTUP_H
#define CORTEX_M_STARTUP_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Called FIRST by HardFault_Handler and by Default_Handler (any unexpected exception or
 * interrupt), before anything else runs: drive the VCM current to zero (DAC to mid-scale /
 * driver disable). Must work from any state: only a few register writes, no RAM state
 * assumptions, no calls that can fault. Default: does nothing. */
void board_safe_state(void);

/* Called by Reset_Handler after .data/.bss are initialised, before static constructors and
 * main(): clocks, flash wait states, power. Default: does nothing (reset clock). */
void board_early_init(void);

/* Called with main()'s return value. Default: board_safe_state(), then sleep forever. Semihosted
 * test images exit the emulator with the status (hal/cortex_m/semihosting_exit.c). */
void board_exit(int status) __attribute__((noreturn));

enum cortex_m_fault_kind { CORTEX_M_UNEXPECTED_EXCEPTION = 0, CORTEX_M_HARD_FAULT = 1 };

struct cortex_m_fault_record {
  uint32_t kind;                              /* enum cortex_m_fault_kind */
  uint32_t exception;                         /* IPSR: exception number (3 = HardFault, 16 + n = IRQ n) */
  uint32_t exc_return;                        /* LR at entry */
  uint32_t sp;                                /* stack pointer the hardware frame was pushed on */
  uint32_t r0, r1, r2, r3, r12, lr, pc, xpsr; /* stacked frame (0 if the frame is unreadable) */
  uint32_t cfsr, hfsr, mmfar, bfar;           /* ARMv7-M fault status; 0 on ARMv6-M */
};

/* The last fault, filled in before board_fault() is called. */
extern struct cortex_m_fault_record cortex_m_last_fault;

/* Called after board_safe_state() with the decoded fault. Default: sleep forever (the
 * watchdog, if any, resets the part). Never returns. */
void board_fault(const struct cortex_m_fault_record* record) __attribute__((noreturn));

/* Main stack: size reserved by the linker script, and the deepest use so far measured by the
 * paint pattern written at reset (bytes from the top). */
uint32_t cortex_m_stack_size(void);
uint32_t cortex_m_stack_high_water(void);

/* Entry points (vectors.S / startup.c). */
void Reset_Handler(void) __attribute__((noreturn));
void cortex_m_fault(uint32_t kind, uint32_t exc_return, uint32_t msp, uint32_t psp) __attribute__((noreturn));

#ifdef __cplusplus
}
#endif

#endif

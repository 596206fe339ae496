/* Chip-independent Cortex-M reset and fault handling (ARMv6-M and ARMv7-M).
 * No libc: .data copy, .bss zeroing, stack painting and static constructors are done here. */
#include "cortex_m/startup.h"

#include <stddef.h>
#include <stdint.h>

extern uint32_t _estack[], __stack_limit[];
extern uint32_t __data_load[], __data_start[], __data_end[];
extern uint32_t __bss_start[], __bss_end[];
typedef void (*cortex_m_init_fn)(void);
extern cortex_m_init_fn __preinit_array_start[], __preinit_array_end[];
extern cortex_m_init_fn __init_array_start[], __init_array_end[];

extern int main(void);

#define CORTEX_M_STACK_PAINT 0xC5C5C5C5u

struct cortex_m_fault_record cortex_m_last_fault;

__attribute__((weak)) void board_safe_state(void) {}
__attribute__((weak)) void board_early_init(void) {}

__attribute__((weak, noreturn)) void board_exit(int status) {
  (void)status;
  board_safe_state();
  for (;;) __asm volatile("wfi");
}

__attribute__((weak, noreturn)) void board_fault(const struct cortex_m_fault_record* record) {
  (void)record;
  for (;;) __asm volatile("wfi");
}

/* Static constructors. Kept out of line: its indirect calls go exactly to the entries of
 * .preinit_array/.init_array, which scripts/check-image resolves when it bounds the stack. */
__attribute__((noinline)) void cortex_m_run_init_arrays(void) {
  for (cortex_m_init_fn* f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (cortex_m_init_fn* f = __init_array_start; f < __init_array_end; ++f) (*f)();
}

__attribute__((noreturn)) void Reset_Handler(void) {
  /* volatile: keeps the compiler from turning these loops into memcpy/memset calls. */
  volatile uint32_t* dst = __data_start;
  const volatile uint32_t* src = __data_load;
  while (dst < __data_end) *dst++ = *src++;
  for (dst = __bss_start; dst < __bss_end; ++dst) *dst = 0;

  /* Paint the unused part of the main stack for cortex_m_stack_high_water(). */
  uint32_t sp;
  __asm volatile("mov %0, sp" : "=r"(sp));
  for (dst = __stack_limit; (uint32_t)dst < sp - 32u; ++dst) *dst = CORTEX_M_STACK_PAINT;

  board_early_init();
  cortex_m_run_init_arrays();
  board_exit(main());
}

uint32_t cortex_m_stack_size(void) { return (uint32_t)((uintptr_t)_estack - (uintptr_t)__stack_limit); }

uint32_t cortex_m_stack_high_water(void) {
  const uint32_t* p = __stack_limit;
  while (p < _estack && *p == CORTEX_M_STACK_PAINT) ++p;
  return (uint32_t)((uintptr_t)_estack - (uintptr_t)p);
}

static int frame_readable(uint32_t sp) {
  /* Only frames on the main stack are read; anything else (a corrupt or process stack outside
   * the reserved region) is reported by address only, so decoding cannot fault again. */
  return (sp & 3u) == 0 && sp >= (uint32_t)(uintptr_t)__stack_limit && sp + 32u <= (uint32_t)(uintptr_t)_estack;
}

__attribute__((noreturn)) void cortex_m_fault(uint32_t kind, uint32_t exc_return, uint32_t msp, uint32_t psp) {
  struct cortex_m_fault_record* r = &cortex_m_last_fault;
  uint32_t ipsr;
  __asm volatile("mrs %0, ipsr" : "=r"(ipsr));
  r->kind = kind;
  r->exception = ipsr & 0x1FFu;
  r->exc_return = exc_return;
  r->sp = (exc_return & 4u) ? psp : msp;
  if (frame_readable(r->sp)) {
    const volatile uint32_t* f = (const volatile uint32_t*)(uintptr_t)r->sp;
    r->r0 = f[0];
    r->r1 = f[1];
    r->r2 = f[2];
    r->r3 = f[3];
    r->r12 = f[4];
    r->lr = f[5];
    r->pc = f[6];
    r->xpsr = f[7];
  }
#if defined(__ARM_ARCH_7M__) || defined(__ARM_ARCH_7EM__)
  r->cfsr = *(volatile uint32_t*)0xE000ED28u;
  r->hfsr = *(volatile uint32_t*)0xE000ED2Cu;
  r->mmfar = *(volatile uint32_t*)0xE000ED34u;
  r->bfar = *(volatile uint32_t*)0xE000ED38u;
#endif
  board_fault(r);
}

/* ARMv6-M (Cortex-M0/M0+) has no LDREX/STREX: GCC turns every atomic read-modify-write
 * (std::atomic<T>::exchange, fetch_add, compare_exchange, ...) into a call to __atomic_*_N,
 * and arm-none-eabi ships no libatomic. These implement them for 1-, 2- and 4-byte objects by
 * masking interrupts (PRIMASK) around the access: correct on a single core, where the only
 * concurrency is interrupts. Cost: a call plus about ten instructions. Plain loads and stores
 * of std::atomic stay inline instructions and never come here. Empty on ARMv7-M. */
#include <stdbool.h>
#include <stdint.h>

#if defined(__ARM_ARCH_6M__)

static inline uint32_t irq_save(void) {
  uint32_t primask;
  __asm volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask)::"memory");
  return primask;
}
static inline void irq_restore(uint32_t primask) { __asm volatile("msr primask, %0" ::"r"(primask) : "memory"); }

#define HDDSERVO_ATOMIC_RMW(N, T, NAME, EXPR)                     \
  T __atomic_##NAME##_##N(volatile void* mem, T val, int model);  \
  T __atomic_##NAME##_##N(volatile void* mem, T val, int model) { \
    (void)model;                                                  \
    volatile T* p = (volatile T*)mem;                             \
    const uint32_t s = irq_save();                                \
    const T old = *p;                                             \
    *p = (T)(EXPR);                                               \
    irq_restore(s);                                               \
    return old;                                                   \
  }

#define HDDSERVO_ATOMIC_CAS(N, T)                                                                           \
  bool __atomic_compare_exchange_##N(volatile void* mem, void* expected, T desired, bool weak, int success, \
                                     int failure);                                                          \
  bool __atomic_compare_exchange_##N(volatile void* mem, void* expected, T desired, bool weak, int success, \
                                     int failure) {                                                         \
    (void)weak;                                                                                             \
    (void)success;                                                                                          \
    (void)failure;                                                                                          \
    volatile T* p = (volatile T*)mem;                                                                       \
    T* e = (T*)expected;                                                                                    \
    const uint32_t s = irq_save();                                                                          \
    const T cur = *p;                                                                                       \
    const bool ok = cur == *e;                                                                              \
    if (ok)                                                                                                 \
      *p = desired;                                                                                         \
    else                                                                                                    \
      *e = cur;                                                                                             \
    irq_restore(s);                                                                                         \
    return ok;                                                                                              \
  }

#define HDDSERVO_ATOMIC_ALL(N, T)                 \
  HDDSERVO_ATOMIC_RMW(N, T, exchange, val)        \
  HDDSERVO_ATOMIC_RMW(N, T, fetch_add, old + val) \
  HDDSERVO_ATOMIC_RMW(N, T, fetch_sub, old - val) \
  HDDSERVO_ATOMIC_RMW(N, T, fetch_and, old& val)  \
  HDDSERVO_ATOMIC_RMW(N, T, fetch_or, old | val)  \
  HDDSERVO_ATOMIC_RMW(N, T, fetch_xor, old ^ val) \
  HDDSERVO_ATOMIC_CAS(N, T)

HDDSERVO_ATOMIC_ALL(1, uint8_t)
HDDSERVO_ATOMIC_ALL(2, uint16_t)
HDDSERVO_ATOMIC_ALL(4, unsigned int) /* GCC declares the 4-byte ones with unsigned int */

#endif

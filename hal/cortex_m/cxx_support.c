/* The few C++ ABI entry points a freestanding -fno-exceptions -fno-rtti build can still
 * reference. Linked only when referenced (each is in this archive member). No heap, no
 * exceptions: destructors of static objects are never registered (main never returns). */
#include <stddef.h>

void* __dso_handle = 0;

int __aeabi_atexit(void* object, void (*destructor)(void*), void* dso);
int __aeabi_atexit(void* object, void (*destructor)(void*), void* dso) {
  (void)object;
  (void)destructor;
  (void)dso;
  return 0;
}

int __cxa_atexit(void (*destructor)(void*), void* object, void* dso);
int __cxa_atexit(void (*destructor)(void*), void* object, void* dso) {
  (void)object;
  (void)destructor;
  (void)dso;
  return 0;
}

/* A pure virtual call is a bug: fault (HardFault -> board_safe_state -> board_fault). */
void __cxa_pure_virtual(void);
void __cxa_pure_virtual(void) { __builtin_trap(); }

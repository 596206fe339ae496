// Board hooks for semihosted images (QEMU tests, debugger runs): main()'s return value becomes
// the emulator's exit status; a fault prints its record and exits with
// cortex_m::exit_status_fault_base + kind (100 unexpected exception, 101 HardFault).
// Linked as an object (not from an archive) so these strong definitions replace the weak ones.
// The fault report uses hex only (no division): it is on every image's worst-case stack path.
#include "cortex_m/console.hpp"
#include "cortex_m/semihosting.hpp"
#include "cortex_m/startup.h"

extern "C" [[noreturn]] void board_exit(int status) {
  cortex_m::console().flush();
  cortex_m::semihosting::exit(status);
}

extern "C" [[noreturn]] void board_fault(const cortex_m_fault_record* r) {
  auto& c = cortex_m::console();
  c.flush();
  c.str(r->kind == CORTEX_M_HARD_FAULT ? "FAULT: HardFault" : "FAULT: unexpected exception")
      .str(" exception=")
      .hex(r->exception, 3)
      .str(" pc=")
      .hex(r->pc)
      .str(" lr=")
      .hex(r->lr)
      .str(" sp=")
      .hex(r->sp)
      .str(" xpsr=")
      .hex(r->xpsr)
      .str(" cfsr=")
      .hex(r->cfsr)
      .str(" hfsr=")
      .hex(r->hfsr)
      .nl();
  cortex_m::semihosting::exit(100 + static_cast<int>(r->kind));
}

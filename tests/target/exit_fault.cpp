// Startup/fault-path image for run_qemu_test.sh. Semihosting command line selects the action:
//   exit N   return N from main (exit status passed through SYS_EXIT_EXTENDED)
//   fault    execute an undefined instruction: HardFault -> board_safe_state() -> board_fault()
//   irq      enable and pend external interrupt 0, which nothing handles: Default_Handler
//   hang     spin forever (run-qemu's timeout must end it)
//   ctor     report whether the static constructor ran and .data/.bss were initialised
#include <cstdint>
#include <string_view>

#include "cortex_m/console.hpp"
#include "cortex_m/semihosting.hpp"
#include "cortex_m/startup.h"

namespace {
char cmdline[128];
volatile std::uint32_t data_word = 0x12345678u;  // .data
volatile std::uint32_t bss_word;                 // .bss
volatile bool safe_state_called = false;

struct Constructed {
  Constructed() { value = 42; }
  volatile int value = 0;
};
Constructed constructed;  // dynamic initialisation: runs from .init_array
}  // namespace

// The board's safe-state hook: a real board zeroes the VCM current here.
extern "C" void board_safe_state() {
  safe_state_called = true;
  cortex_m::semihosting::write0("board_safe_state: VCM current to zero\n");
}

int main() {
  auto& out = cortex_m::console();
  if (!cortex_m::semihosting::get_cmdline(cmdline, sizeof cmdline)) return 2;
  // No substr()/at(): they can throw (std::__throw_out_of_range_fmt), which does not link here.
  std::string_view cmd(cmdline);
  const auto sp = cmd.find(' ');
  if (sp == std::string_view::npos) return 2;
  cmd.remove_prefix(sp + 1);
  if (cmd.starts_with("exit ")) {
    cmd.remove_prefix(5);
    int v = 0;
    for (char c : cmd) v = v * 10 + (c - '0');
    return v;
  }
  if (cmd == "fault") {
    out.str("about to fault").nl();
    __builtin_trap();
  }
  if (cmd == "irq") {
    *reinterpret_cast<volatile std::uint32_t*>(0xE000E100u) = 1u;  // NVIC_ISER0: enable IRQ0
    *reinterpret_cast<volatile std::uint32_t*>(0xE000E200u) = 1u;  // NVIC_ISPR0: pend IRQ0
    __asm volatile("dsb\n\tisb" ::: "memory");
    for (;;) {
    }
  }
  if (cmd == "hang") {
    for (;;) {
    }
  }
  if (cmd == "ctor") {
    out.str("ctor=")
        .dec(constructed.value)
        .str(" data=")
        .hex(data_word)
        .str(" bss=")
        .hex(bss_word)
        .str(" safe_state=")
        .dec(safe_state_called ? 1 : 0)
        .nl();
    return (constructed.value == 42 && data_word == 0x12345678u && bss_word == 0 && !safe_state_called) ? 0 : 1;
  }
  out.str("unknown command").nl();
  return 2;
}

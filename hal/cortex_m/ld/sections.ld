/* Common Cortex-M section layout. A board script defines MEMORY { FLASH, RAM } and INCLUDEs this.
 *
 * FLASH: vector table, code, read-only data, init arrays, the load image of .data.
 * RAM:   the main stack FIRST (at the lowest addresses), then .data, then .bss. The stack grows
 *        down towards ORIGIN(RAM): an overflow runs off the bottom of RAM and faults instead of
 *        silently overwriting .data/.bss. The linker refuses an image whose stack + data + bss
 *        does not fit.
 *
 * Stack size: __stack_size (default 2 KiB), overridable with -Wl,--defsym=__stack_size=N.
 * Symbols used by hal/cortex_m/startup.c: _estack, __stack_limit, __data_load, __data_start,
 * __data_end, __bss_start, __bss_end, __preinit_array_{start,end}, __init_array_{start,end}.
 */
ENTRY(Reset_Handler)
EXTERN(cortex_m_vector_table)

__stack_size = DEFINED(__stack_size) ? __stack_size : 0x800;

SECTIONS
{
  .text :
  {
    __vectors_start = .;
    KEEP(*(.isr_vector))
    __vectors_end = .;
    *(.text .text.* .gnu.linkonce.t.*)
    *(.glue_7 .glue_7t .vfp11_veneer .v4_bx)
    . = ALIGN(4);
  } > FLASH

  .rodata :
  {
    *(.rodata .rodata.* .gnu.linkonce.r.*)
    . = ALIGN(4);
  } > FLASH

  /* Only present if something was built with unwind tables; scripts/check-image flags it. */
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  .preinit_array :
  {
    . = ALIGN(4);
    __preinit_array_start = .;
    KEEP(*(.preinit_array))
    __preinit_array_end = .;
  } > FLASH

  .init_array :
  {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT_BY_INIT_PRIORITY(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  /* Destructors of statics never run on the MCU (main does not return); kept out of the image. */
  /DISCARD/ : { *(.fini_array*) *(.fini) *(.init) *(.comment) *(.note.GNU-stack) }

  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    __stack_limit = .;
    . = . + __stack_size;
    . = ALIGN(8);
    _estack = .;
  } > RAM

  .data :
  {
    . = ALIGN(4);
    __data_start = .;
    *(.data .data.* .gnu.linkonce.d.*)
    *(.ramfunc .ramfunc.*)
    . = ALIGN(4);
    __data_end = .;
  } > RAM AT > FLASH
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start = .;
    *(.bss .bss.* .gnu.linkonce.b.*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end = .;
  } > RAM

  /* Not zeroed, not loaded: what a test keeps across an emulated reset (tests/target/servo_service.cpp). */
  .noinit (NOLOAD) :
  {
    . = ALIGN(4);
    *(.noinit .noinit.*)
    . = ALIGN(4);
  } > RAM

  __ram_used_end = .;
  __flash_used_end = LOADADDR(.data) + SIZEOF(.data);

  /* Debug sections stay in the ELF (not loaded). */
  .ARM.attributes 0 : { KEEP(*(.ARM.attributes)) }
}

# Shared part of the arm-none-eabi toolchain files (cortex-m4.cmake, cortex-m0plus.cmake).
# Debian bookworm: gcc-arm-none-eabi 12.2 + libstdc++-arm-none-eabi-newlib (headers only are used).
#
# The including file sets, before include():
#   HDDSERVO_CPU         gcc -mcpu value (cortex-m4, cortex-m0plus)
#   HDDSERVO_CPU_FLAGS   the full CPU/ABI flag set
#   HDDSERVO_QEMU_BOARD  board the test images run on (qemu-system-arm -M ...)
#   HDDSERVO_CHIP        the real part the same code is linked for (size/budget check only)
#
# Link model: -nostdlib (no newlib, no crt0, no libstdc++/libsupc++), then libgcc explicitly for
# the compiler helpers (__aeabi_lmul, __aeabi_uldivmod, ...). Startup, memcpy/memset and the
# semihosting console come from hal/cortex_m. Nothing can pull in malloc/_sbrk: there is no libc.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR ${HDDSERVO_CPU})

set(_tc_prefix arm-none-eabi-)
find_program(HDDSERVO_ARM_GCC ${_tc_prefix}gcc)
if(NOT HDDSERVO_ARM_GCC)
  message(FATAL_ERROR "arm-none-eabi-gcc not found: run scripts/setup (gcc-arm-none-eabi, "
                      "libstdc++-arm-none-eabi-newlib, binutils-arm-none-eabi)")
endif()
get_filename_component(_tc_bin ${HDDSERVO_ARM_GCC} DIRECTORY)

set(CMAKE_C_COMPILER   ${_tc_bin}/${_tc_prefix}gcc)
set(CMAKE_CXX_COMPILER ${_tc_bin}/${_tc_prefix}g++)
set(CMAKE_ASM_COMPILER ${_tc_bin}/${_tc_prefix}gcc)
set(CMAKE_AR           ${_tc_bin}/${_tc_prefix}ar CACHE FILEPATH "" FORCE)
set(CMAKE_RANLIB       ${_tc_bin}/${_tc_prefix}ranlib CACHE FILEPATH "" FORCE)
set(CMAKE_OBJCOPY      ${_tc_bin}/${_tc_prefix}objcopy CACHE FILEPATH "" FORCE)
set(CMAKE_OBJDUMP      ${_tc_bin}/${_tc_prefix}objdump CACHE FILEPATH "" FORCE)
set(CMAKE_SIZE         ${_tc_bin}/${_tc_prefix}size CACHE FILEPATH "")
set(CMAKE_NM           ${_tc_bin}/${_tc_prefix}nm CACHE FILEPATH "" FORCE)

# try_compile() builds a static library: no startup code or linker script is needed to probe.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
set(CMAKE_TRY_COMPILE_PLATFORM_VARIABLES HDDSERVO_CPU HDDSERVO_CPU_FLAGS HDDSERVO_QEMU_BOARD HDDSERVO_CHIP)

# Code generation for every language. -fstack-usage writes <object>.su, -fcallgraph-info=su
# writes <object>.ci (per-function frame sizes + direct/indirect call edges) beside each object:
# scripts/check-image reads them to bound the stack.
set(_tc_common "${HDDSERVO_CPU_FLAGS} -g -ffreestanding -ffunction-sections -fdata-sections -fstack-usage -fcallgraph-info=su")
# ccache does not keep -fcallgraph-info output: a cache hit leaves no .ci, and check-image would
# lose the source locations of indirect calls. Cross builds never go through a compiler launcher.
set(CMAKE_C_COMPILER_LAUNCHER "")
set(CMAKE_CXX_COMPILER_LAUNCHER "")
set(CMAKE_C_FLAGS_INIT   "${_tc_common}")
set(CMAKE_CXX_FLAGS_INIT "${_tc_common} -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-unwind-tables -fno-asynchronous-unwind-tables")
set(CMAKE_ASM_FLAGS_INIT "${HDDSERVO_CPU_FLAGS}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${HDDSERVO_CPU_FLAGS} -nostdlib -Wl,--gc-sections -Wl,--no-warn-rwx-segments")
# Only libgcc (compiler runtime helpers) is linked, after the objects.
set(CMAKE_C_STANDARD_LIBRARIES   "-lgcc" CACHE STRING "" FORCE)
set(CMAKE_CXX_STANDARD_LIBRARIES "-lgcc" CACHE STRING "" FORCE)

# Never look for host libraries or headers.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
set(CMAKE_EXECUTABLE_SUFFIX_C   .elf)
set(CMAKE_EXECUTABLE_SUFFIX_CXX .elf)
set(CMAKE_EXECUTABLE_SUFFIX_ASM .elf)

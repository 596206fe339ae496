# hal/stm32g0: the G0B1 backend (chip description, clock tree, firmware main) and the firmware
# image hddservo_fw_stm32g0b1.elf, made by hddservo_stm32_firmware()
# (hal/stm32_common/CMakeLists.txt). Only in the cross build whose real part is the stm32g0b1
# (HDDSERVO_CHIP, set by the toolchain file).
if(NOT HDDSERVO_CHIP STREQUAL "stm32g0b1")
  return()
endif()
# Startup and vectors are assembly (enabled here, before hal/cortex_m is added below it).
enable_language(ASM)
if(NOT TARGET hddservo_cortex_m)
  add_subdirectory(${PROJECT_SOURCE_DIR}/hal/cortex_m ${CMAKE_BINARY_DIR}/hal/cortex_m)
endif()
if(NOT TARGET hddservo_stm32_common)
  add_subdirectory(${PROJECT_SOURCE_DIR}/hal/stm32_common ${CMAKE_BINARY_DIR}/hal/stm32_common)
endif()
hddservo_stm32_firmware(BACKEND hddservo_stm32g0 CHIP stm32g0b1)

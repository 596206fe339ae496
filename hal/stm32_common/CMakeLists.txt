# hal/stm32_common: register-level drivers shared by the STM32G4 and STM32G0 backends (same
# FDCAN, SPI, basic timer, GPIO, DMA/DMAMUX IP), header-only. Used by hal/stm32g4, hal/stm32g0
# (cross builds) and tests/mcu_drivers (host, against register fakes).
add_library(hddservo_stm32_common INTERFACE)
target_include_directories(hddservo_stm32_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hddservo_stm32_common INTERFACE hddservo_hal hddservo_drive)

# hddservo_stm32_firmware(BACKEND <lib> CHIP <part>), called from a chip backend's CMakeLists.txt
# (hal/stm32g4, hal/stm32g0) in the cross build of that part: the backend library <lib> (the
# directory's include/ + stm32_common + the HAL interfaces + the servo core) and the firmware image
# hddservo_fw_<part>.elf (+ .elf.map, .bin) from the directory's main.cpp and chip.cpp, checked by
# scripts/check-image against toolchain/budgets/hddservo_fw_<part>.txt (ctest
# target.hddservo_fw_<part>.check).
function(hddservo_stm32_firmware)
  cmake_parse_arguments(PARSE_ARGV 0 arg "" "BACKEND;CHIP" "")
  if(NOT arg_BACKEND OR NOT arg_CHIP OR arg_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "hddservo_stm32_firmware(BACKEND <lib> CHIP <part>): got '${ARGN}'")
  endif()
  add_library(${arg_BACKEND} INTERFACE)
  target_include_directories(${arg_BACKEND} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${arg_BACKEND} INTERFACE hddservo_stm32_common hddservo_hal hddservo_core)
  set(image hddservo_fw_${arg_CHIP})
  hddservo_cortex_m_image(${image} BOARD ${arg_CHIP}
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/chip.cpp LIBS ${arg_BACKEND})
  target_compile_options(${image} PRIVATE -Wconversion -Wsign-conversion -Wdouble-promotion)
  # Main stack reservation = the stack budget of toolchain/budgets/hddservo_fw_<part>.txt: 3 KiB,
  # the boot load / SAVE / LOAD path of the parameter store (two slots scanned and validated).
  target_link_options(${image} PRIVATE -Wl,--defsym=__stack_size=3072)
  set(budget ${PROJECT_SOURCE_DIR}/toolchain/budgets/${image}.txt)
  if(HDDSERVO_BENCH_OPEN)
    target_compile_definitions(${image} PRIVATE HDDSERVO_BENCH_OPEN=1)  # docs/security.md: bench only
    # No session in the image: the budget without the write lock's indirect-call lines.
    file(STRINGS ${budget} budget_lines)
    list(FILTER budget_lines EXCLUDE REGEX "^indirect _ZN8hddservo8security13UnlockSession")
    list(JOIN budget_lines "\n" budget_text)
    set(budget ${CMAKE_CURRENT_BINARY_DIR}/${image}.bench.txt)
    file(WRITE ${budget} "${budget_text}\n")
  endif()
  add_test(NAME target.${image}.check
    COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-image $<TARGET_FILE:${image}> ${budget})
endfunction()

# Register-level driver logic of the STM32 backends (hal/stm32_common, hal/stm32g4, hal/stm32g0),
# built for the host and run against register fakes: plain register structs in RAM, or fake types
# that log writes / script the SPI data register.
if(NOT TARGET hddservo_stm32_common)
  add_subdirectory(${PROJECT_SOURCE_DIR}/hal/stm32_common ${CMAKE_BINARY_DIR}/hal/stm32_common)
endif()
file(GLOB mcu_driver_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(mcu_driver_tests ${mcu_driver_sources})
target_include_directories(mcu_driver_tests PRIVATE ${PROJECT_SOURCE_DIR}/hal/stm32g4/include
                                                   ${PROJECT_SOURCE_DIR}/hal/stm32g0/include)
target_link_libraries(mcu_driver_tests PRIVATE hddservo_stm32_common hddservo_hal hddservo_hal_file_flash hddservo_core
                                               GTest::gtest_main)
# The same conversion discipline as the firmware core.
target_compile_options(mcu_driver_tests PRIVATE -Wconversion -Wsign-conversion -Wdouble-promotion)
gtest_discover_tests(mcu_driver_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

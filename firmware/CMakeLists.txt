# hddservo_core: the target-independent servo core. No OS, no HAL backend headers, no Eigen,
# no heap, no exceptions, no RTTI, no floating point. Builds the same for the host and the MCUs.
file(GLOB_RECURSE core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# The NN weight loop in assembly for the Cortex-M cores (control/nn_weights.hpp); empty elsewhere.
if(CMAKE_CROSSCOMPILING)
  file(GLOB core_asm CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/control/*.S)
  list(APPEND core_sources ${core_asm})
  # The command switch of the telemetry service compiles to an `ldr pc, [table]` jump, which
  # scripts/check-image cannot bound (an indirect jump): plain compares instead, 8 cases.
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/app/telemetry_service.cpp PROPERTIES COMPILE_OPTIONS -fno-jump-tables)
endif()
add_library(hddservo_core STATIC ${core_sources})
# Includes name their module: #include "fixed/q.hpp", "control/pid.hpp", "app/servo_loop.hpp".
target_include_directories(hddservo_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(hddservo_core PUBLIC cxx_std_20)
target_compile_options(hddservo_core PRIVATE
  -Wconversion -Wsign-conversion -Wdouble-promotion -Wfloat-equal
  -ffreestanding -fno-exceptions -fno-rtti -fno-threadsafe-statics)

# The per-device key of the write lock (docs/security.md): -DHDDSERVO_DEVICE_KEY_HEX=<32 hex digits>.
include(${CMAKE_CURRENT_SOURCE_DIR}/security/device_key.cmake)

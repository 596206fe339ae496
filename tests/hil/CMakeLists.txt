# Hardware-in-the-loop tests that need real SocketCAN. This kernel (and CI's) has no CAN, so
# they run in the QEMU VM of scripts/vcan-vm (docs/vcan.md); label "vm": ctest -L vm.
set(VCAN_VM ${PROJECT_SOURCE_DIR}/scripts/vcan-vm)

# Two-process ping-pong over vcan0 with raw SocketCAN sockets: the ceiling of a lockstep HIL.
add_executable(can_pingpong can_pingpong.cpp)
# It runs in the VM's bare initramfs, so it is linked -static (no libraries to copy). A static
# program cannot use ASan/UBSan (their runtimes need the dynamic loader and are not shipped as
# static-PIE-compatible archives), and the host-debug preset adds -fsanitize=... to every target
# through directory-wide add_compile_options/add_link_options: strip them from this target only.
foreach(prop COMPILE_OPTIONS LINK_OPTIONS)
  get_target_property(opts can_pingpong ${prop})
  if(opts)
    list(FILTER opts EXCLUDE REGEX "^-f(no-)?sanitize")
    set_property(TARGET can_pingpong PROPERTY ${prop} ${opts})
  endif()
endforeach()
target_link_options(can_pingpong PRIVATE -static)
# A throughput figure: optimise even in Debug builds (the loop is syscall-bound either way).
target_compile_options(can_pingpong PRIVATE -O2)

# Fetch + cache the kernel and build the base initramfs once (cold: download + extract + one
# verification boot; warm: well under a second). The VM tests below need it.
add_test(NAME vm_kit_build COMMAND ${VCAN_VM} build)
set_tests_properties(vm_kit_build PROPERTIES LABELS "vm" TIMEOUT 900 FIXTURES_SETUP vcan_vm
  RESOURCE_LOCK hddservo_vm)

add_test(NAME vm_vcan_roundtrip COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vm_vcan_roundtrip.sh ${VCAN_VM})
add_test(NAME vm_static_pingpong
  COMMAND ${VCAN_VM} run --timeout 90 --copy $<TARGET_FILE:can_pingpong>
          ${CMAKE_CURRENT_SOURCE_DIR}/guest/pingpong.sh -- sh pingpong.sh 20000 5000)
add_test(NAME vm_failure_modes COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vm_failure_modes.sh ${VCAN_VM})
# One VM at a time (2 host cores; the ping-pong figure means something only on an idle VM).
set_tests_properties(vm_vcan_roundtrip vm_static_pingpong vm_failure_modes PROPERTIES
  LABELS "vm" TIMEOUT 120 FIXTURES_REQUIRED vcan_vm RESOURCE_LOCK hddservo_vm)

# --- The HIL itself: servo-fw and hil-plant over vcan0 in the VM ------------------------------
add_test(NAME vm_hil_lockstep_bit_identical
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hil_lockstep_hash.sh ${VCAN_VM} $<TARGET_FILE:servo-fw> $<TARGET_FILE:hil-plant>
          $<TARGET_FILE:hddsim> ${PROJECT_SOURCE_DIR}/sim/presets/hdd.toml 0.3)
set_tests_properties(vm_hil_lockstep_bit_identical PROPERTIES
  LABELS "vm;hil" TIMEOUT 400 FIXTURES_REQUIRED vcan_vm RESOURCE_LOCK hddservo_vm)
add_test(NAME vm_hil_faults_and_two_drives
  COMMAND ${VCAN_VM} run --timeout 240 --copy $<TARGET_FILE:servo-fw> $<TARGET_FILE:hil-plant> $<TARGET_FILE:hddsim>
          ${PROJECT_SOURCE_DIR}/sim/presets/hdd.toml ${CMAKE_CURRENT_SOURCE_DIR}/guest/hil_faults.sh -- sh hil_faults.sh)
set_tests_properties(vm_hil_faults_and_two_drives PROPERTIES
  LABELS "vm;hil" TIMEOUT 300 FIXTURES_REQUIRED vcan_vm RESOURCE_LOCK hddservo_vm)
add_test(NAME vm_servoctl
  COMMAND ${VCAN_VM} run --timeout 180 --copy $<TARGET_FILE:servo-fw> $<TARGET_FILE:hil-plant> $<TARGET_FILE:servoctl>
          ${PROJECT_SOURCE_DIR}/sim/presets/hdd.toml ${CMAKE_CURRENT_SOURCE_DIR}/guest/servoctl.sh -- sh servoctl.sh)
set_tests_properties(vm_servoctl PROPERTIES
  LABELS "vm;hil" TIMEOUT 240 FIXTURES_REQUIRED vcan_vm RESOURCE_LOCK hddservo_vm)
# The python-can example against servo-fw (3.5-5 min: Python starts slowly on the emulated CPU).
add_test(NAME vm_python_example
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vm_python_example.sh ${VCAN_VM} $<TARGET_FILE:servo-fw> $<TARGET_FILE:hil-plant>
          $<TARGET_FILE:servoctl> ${PROJECT_SOURCE_DIR}/sim/presets/hdd.toml ${PROJECT_SOURCE_DIR}/examples/python/set_gain.py
          ${CMAKE_CURRENT_SOURCE_DIR}/guest/python_example.sh)
set_tests_properties(vm_python_example PROPERTIES
  LABELS "vm;hil" TIMEOUT 600 FIXTURES_REQUIRED vcan_vm RESOURCE_LOCK hddservo_vm)
add_test(NAME vm_telemetry
  COMMAND ${VCAN_VM} run --timeout 240 --copy $<TARGET_FILE:servo-fw> $<TARGET_FILE:hil-plant> $<TARGET_FILE:servoctl>
          ${PROJECT_SOURCE_DIR}/sim/presets/hdd.toml ${CMAKE_CURRENT_SOURCE_DIR}/guest/telemetry.sh -- sh telemetry.sh)
set_tests_properties(vm_telemetry PROPERTIES
  LABELS "vm;hil" TIMEOUT 300 FIXTURES_REQUIRED vcan_vm RESOURCE_LOCK hddservo_vm)
add_test(NAME vm_servoctl_persist
  COMMAND ${VCAN_VM} run --timeout 180 --copy $<TARGET_FILE:servo-fw> $<TARGET_FILE:hil-plant> $<TARGET_FILE:servoctl>
          ${PROJECT_SOURCE_DIR}/sim/presets/hdd.toml ${CMAKE_CURRENT_SOURCE_DIR}/guest/persist.sh -- sh persist.sh)
set_tests_properties(vm_servoctl_persist PROPERTIES
  LABELS "vm;hil" TIMEOUT 240 FIXTURES_REQUIRED vcan_vm RESOURCE_LOCK hddservo_vm)
# The strict DBC check of a candump log (tests/support/dbc): every frame of the gain-change run.
add_executable(dbc_check ${PROJECT_SOURCE_DIR}/tests/support/dbc/dbc_check_main.cpp)
target_link_libraries(dbc_check PRIVATE hddservo_hal_socketcan)
# A gain changed over CAN mid-run (scripts/demo's third run): one generation step on one sample
# boundary, the old kp before it and the new one from it on (recomputed from the record), and the
# RMS tracking error lower after (2x pid_kp on sine200).
add_test(NAME vm_hil_gain_change
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vm_gain_change.sh ${VCAN_VM} $<TARGET_FILE:servo-fw> $<TARGET_FILE:hil-plant>
          $<TARGET_FILE:servoctl> ${PROJECT_SOURCE_DIR}/sim/presets/hdd.toml 2.5 0.02618 0.05236 8000
          $<TARGET_FILE:dbc_check> ${PROJECT_SOURCE_DIR}/firmware/protocol/hddservo.dbc)
set_tests_properties(vm_hil_gain_change PROPERTIES
  LABELS "vm;hil" TIMEOUT 480 FIXTURES_REQUIRED vcan_vm RESOURCE_LOCK hddservo_vm)
# servoctl frf over vcan (issue 12): refused on a locked drive, a moving reference and a latched
# fault; a stepped sine of 10 points 20 Hz-3 kHz and a chirp (4 periods) whose L, S, P and printed margins agree with the
# analytic loop (frf_check, host side).
add_executable(frf_check frf_check.cpp)
target_link_libraries(frf_check PRIVATE hddservo_loop)
add_test(NAME vm_servoctl_frf
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vm_frf.sh ${VCAN_VM} $<TARGET_FILE:servo-fw> $<TARGET_FILE:hil-plant>
          $<TARGET_FILE:servoctl> ${PROJECT_SOURCE_DIR}/sim/presets/hdd.toml $<TARGET_FILE:frf_check>)
set_tests_properties(vm_servoctl_frf PROPERTIES
  LABELS "vm;hil" TIMEOUT 960 FIXTURES_REQUIRED vcan_vm RESOURCE_LOCK hddservo_vm)

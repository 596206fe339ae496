# Cross-compiled test images (only added when cross-compiling: tests/CMakeLists.txt).
# Each workload is linked twice: for the QEMU board of this CPU (run by ctest under
# qemu-system-arm) and for the real part (linked against its memory map, checked, not run).
if(NOT HDDSERVO_QEMU_BOARD OR NOT HDDSERVO_CHIP)
  message(FATAL_ERROR "tests/target: configure with toolchain/cortex-m4.cmake or cortex-m0plus.cmake")
endif()
# Startup and calibration code is assembly. (Enabled here, before hal/cortex_m is added, because
# a language enabled in a subdirectory is only known to that directory and the ones below it.)
enable_language(ASM)
if(NOT TARGET hddservo_cortex_m)
  add_subdirectory(${PROJECT_SOURCE_DIR}/hal/cortex_m ${CMAKE_BINARY_DIR}/hal/cortex_m)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter)

set(repo ${PROJECT_SOURCE_DIR})
set(budgets ${repo}/toolchain/budgets)
set(board ${HDDSERVO_QEMU_BOARD})
set(chip ${HDDSERVO_CHIP})
set(HDDSERVO_GOLDEN_SAMPLES 4000 CACHE STRING "Samples per ServoLoop golden-vector run on QEMU")

# --- Q31 multiply-accumulate: vectors from the host model, bit-exact on the core ---------------
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/gen/q31_vectors.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/gen
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/gen_q31_vectors.py
          --out ${CMAKE_CURRENT_BINARY_DIR}/gen/q31_vectors.h
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gen_q31_vectors.py
  COMMENT "Generating Q31 MAC vectors (host model)")
add_custom_target(q31_vectors DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/gen/q31_vectors.h)

foreach(b ${board} ${chip})
  if(b STREQUAL board)
    set(img q31_mac)
  else()
    set(img q31_mac-${b})
  endif()
  hddservo_cortex_m_image(${img} BOARD ${b}
    SOURCES q31_mac.cpp nop_sled.S LIBS hddservo_cortex_m_semihosted)
  target_include_directories(${img} PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/gen)
  add_dependencies(${img} q31_vectors)
  add_test(NAME target.${img}.check
    COMMAND ${repo}/scripts/check-image $<TARGET_FILE:${img}> ${budgets}/default.txt)
endforeach()
add_test(NAME target.q31_mac.qemu
  COMMAND ${repo}/scripts/run-qemu --board ${board} $<TARGET_FILE:q31_mac>)
set_tests_properties(target.q31_mac.qemu PROPERTIES
  PASS_REGULAR_EXPRESSION "mismatches=0" TIMEOUT 60)
add_test(NAME target.q31_mac.icount
  COMMAND ${repo}/scripts/count-instructions --board ${board} --verify $<TARGET_FILE:q31_mac>)
set_tests_properties(target.q31_mac.icount PROPERTIES TIMEOUT 120)

# --- check-image self-test: images that must be rejected ---------------------------------------
# bad_heap_float: malloc (newlib nano + nosys), operator new (libsupc++: exceptions, RTTI), a
# double; linked for the real part, with oversized flash and RAM use.
hddservo_cortex_m_image(selftest_bad_heap_float BOARD ${chip} SOURCES selftest/bad_heap_float.cpp)
target_compile_options(selftest_bad_heap_float PRIVATE -fexceptions -frtti -Wno-error)
# hddservo_cortex_m first, so its C++ ABI stubs do not clash with libsupc++/newlib members;
# newlib's _sbrk wants the symbol 'end' (start of the heap).
target_link_libraries(selftest_bad_heap_float PRIVATE hddservo_cortex_m
  -Wl,--start-group -lsupc++ -lc_nano -lnosys -lgcc -Wl,--end-group -Wl,--defsym=end=__bss_end -Wl,--undefined=__dso_handle)
# bad_stack: recursion and an unbounded indirect call.
hddservo_cortex_m_image(selftest_bad_stack BOARD ${board} SOURCES selftest/bad_stack.cpp
  LIBS hddservo_cortex_m_semihosted)
add_test(NAME target.check_image.selftest
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/selftest/check_image_selftest.sh ${repo}/scripts/check-image
          $<TARGET_FILE:selftest_bad_heap_float> $<TARGET_FILE:selftest_bad_stack> ${budgets}/default.txt
          $<TARGET_FILE:q31_mac>)

# --- ServoLoop golden vectors: the real control step, bit-exact against the host build ----------
# servo_golden.elf reads ADC counts and writes DAC commands through semihosting files;
# servo_golden_test.sh builds the host twin (host/servo_golden_host.cpp + firmware sources) with
# the host compiler, generates the input closed-loop on the host, replays it on QEMU and
# compares the DAC files byte for byte. Also linked for the real part (size/stack check).
if(EXISTS ${repo}/firmware/app/servo_loop.hpp AND TARGET hddservo_core)
  foreach(b ${board} ${chip})
    if(b STREQUAL board)
      set(img servo_golden)
    else()
      set(img servo_golden-${b})
    endif()
    hddservo_cortex_m_image(${img} BOARD ${b}
      SOURCES servo_golden.cpp LIBS hddservo_core hddservo_cortex_m_semihosted)
    # Main stack reservation = the stack budget in toolchain/budgets/servo_golden.txt.
    target_link_options(${img} PRIVATE -Wl,--defsym=__stack_size=2048)
    # Fingerprint of the sources the image was built from: servo_golden_test.sh refuses to
    # compare against a host twin built from different (newer) firmware sources.
    add_custom_command(TARGET ${img} POST_BUILD
      COMMAND sh -c "${CMAKE_CURRENT_SOURCE_DIR}/servo_golden_test.sh --fingerprint ${repo} $<TARGET_FILE:${img}> > $<TARGET_FILE:${img}>.sources"
      VERBATIM)
    add_test(NAME target.${img}.check
      COMMAND ${repo}/scripts/check-image $<TARGET_FILE:${img}> ${budgets}/servo_golden.txt)
  endforeach()
  # Both instruction counters on the real step: 20 samples, exec trace vs SysTick under -icount.
  add_test(NAME target.servo_golden.icount
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/servo_golden_test.sh --verify-counts ${repo} ${board}
            $<TARGET_FILE:servo_golden> ${CMAKE_CURRENT_BINARY_DIR}/golden 2 sine200 20)
  set_tests_properties(target.servo_golden.icount PROPERTIES TIMEOUT 180 RESOURCE_LOCK servo_golden_host)
  # Instruction budget of the step (toolchain/budgets/step_instructions.txt), worst case of the
  # golden scenarios including the steps that take a parameter commit.
  add_test(NAME target.servo_golden.budget
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/step_budget_test.sh ${repo} ${board}
            $<TARGET_FILE:servo_golden> ${CMAKE_CURRENT_BINARY_DIR}/golden ${HDDSERVO_GOLDEN_SAMPLES})
  set_tests_properties(target.servo_golden.budget PROPERTIES TIMEOUT 300 RESOURCE_LOCK servo_golden_host)
  foreach(controller 1 2 3 4)
    foreach(scenario sine200 step5)
      add_test(NAME target.servo_golden.c${controller}.${scenario}
        COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/servo_golden_test.sh ${repo} ${board}
                $<TARGET_FILE:servo_golden> ${CMAKE_CURRENT_BINARY_DIR}/golden ${controller} ${scenario}
                ${HDDSERVO_GOLDEN_SAMPLES})
      set_tests_properties(target.servo_golden.c${controller}.${scenario} PROPERTIES
        TIMEOUT 180 RESOURCE_LOCK servo_golden_host)
    endforeach()
  endforeach()
endif()

# --- the NN weight pass: assembly vs its C++ reference on the core ------------------------------
if(EXISTS ${repo}/firmware/control/nn_weights.hpp AND TARGET hddservo_core)
  hddservo_cortex_m_image(nn_weights_check BOARD ${board}
    SOURCES nn_weights_check.cpp LIBS hddservo_core hddservo_cortex_m_semihosted)
  add_test(NAME target.nn_weights.qemu
    COMMAND ${repo}/scripts/run-qemu --board ${board} $<TARGET_FILE:nn_weights_check>)
  set_tests_properties(target.nn_weights.qemu PROPERTIES PASS_REGULAR_EXPRESSION " mismatches=0" TIMEOUT 120)
  add_test(NAME target.nn_weights.check
    COMMAND ${repo}/scripts/check-image $<TARGET_FILE:nn_weights_check> ${budgets}/default.txt)
endif()

# --- the RBF Gaussians: assembly vs its C++ reference on the core --------------------------------
if(TARGET hddservo_core)
  hddservo_cortex_m_image(rbf_axes_check BOARD ${board}
    SOURCES rbf_axes_check.cpp LIBS hddservo_core hddservo_cortex_m_semihosted)
  add_test(NAME target.rbf_axes.qemu
    COMMAND ${repo}/scripts/run-qemu --board ${board} $<TARGET_FILE:rbf_axes_check>)
  set_tests_properties(target.rbf_axes.qemu PROPERTIES PASS_REGULAR_EXPRESSION " mismatches=0" TIMEOUT 120)
  add_test(NAME target.rbf_axes.check
    COMMAND ${repo}/scripts/check-image $<TARGET_FILE:rbf_axes_check> ${budgets}/default.txt)
endif()

# --- the step's saturating helpers in their Cortex-M (assembly) forms against 64-bit C --------
if(TARGET hddservo_core)
  hddservo_cortex_m_image(step_arith_check BOARD ${board}
    SOURCES step_arith_check.cpp LIBS hddservo_core hddservo_cortex_m_semihosted)
  add_test(NAME target.step_arith.qemu
    COMMAND ${repo}/scripts/run-qemu --board ${board} $<TARGET_FILE:step_arith_check>)
  set_tests_properties(target.step_arith.qemu PROPERTIES PASS_REGULAR_EXPRESSION " mismatches=0" TIMEOUT 120)
  add_test(NAME target.step_arith.check
    COMMAND ${repo}/scripts/check-image $<TARGET_FILE:step_arith_check> ${budgets}/default.txt)
endif()

# --- the interrupt split: ServoApp::service() in thread mode, the sample step in SysTick ----------
if(TARGET hddservo_stm32_common AND TARGET hddservo_core)
  hddservo_cortex_m_image(servo_service BOARD ${board}
    SOURCES servo_service.cpp LIBS hddservo_stm32_common hddservo_hal hddservo_core hddservo_cortex_m_semihosted)
  # Main stack reservation = the stack budget in toolchain/budgets/servo_service.txt (as the images).
  target_link_options(servo_service PRIVATE -Wl,--defsym=__stack_size=3072)
  add_test(NAME target.servo_service.qemu
    COMMAND ${repo}/scripts/run-qemu --board ${board} --icount 10 --timeout 120 $<TARGET_FILE:servo_service>)
  set_tests_properties(target.servo_service.qemu PROPERTIES PASS_REGULAR_EXPRESSION " failures=0" TIMEOUT 150)
  add_test(NAME target.servo_service.check
    COMMAND ${repo}/scripts/check-image $<TARGET_FILE:servo_service> ${budgets}/servo_service.txt)
endif()

# --- run-qemu and the startup/fault path ---------------------------------------------------------
hddservo_cortex_m_image(exit_fault BOARD ${board} SOURCES exit_fault.cpp LIBS hddservo_cortex_m_semihosted)
add_test(NAME target.exit_fault.qemu
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_qemu_test.sh ${repo}/scripts/run-qemu $<TARGET_FILE:exit_fault>)
set_tests_properties(target.exit_fault.qemu PROPERTIES TIMEOUT 60)

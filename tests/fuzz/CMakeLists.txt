# The libFuzzer target on the drive's CAN input (fuzz_can_frames.cpp; docs/fuzzing.md).
#
# Two ways in:
#  - as its own project (scripts/fuzz: clang++-14, -fsanitize=fuzzer,address,undefined): the
#    fuzzer, built from the firmware sources with coverage instrumentation;
#  - as a test area of the main (gcc) build: the same target linked with replay_main.cpp, replaying
#    the seed corpus and the regression inputs under the host-debug sanitizers (ctest: fuzz.*).
cmake_minimum_required(VERSION 3.25)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(hddservo_fuzz LANGUAGES CXX)
  get_filename_component(HDDSERVO_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "the fuzz build needs clang (libFuzzer): CXX=clang++-14, or use scripts/fuzz")
  endif()
  # Everything, the firmware core included, gets coverage instrumentation and the sanitizers;
  # undefined behaviour aborts (no recovery) so the fuzzer sees it as a crash.
  add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Werror -O2 -g -fno-omit-frame-pointer
                      -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined)
  add_subdirectory(${HDDSERVO_ROOT}/firmware firmware)
  add_subdirectory(${HDDSERVO_ROOT}/hal hal EXCLUDE_FROM_ALL)  # hddservo_hal, the concepts
  add_executable(fuzz_can_frames fuzz_can_frames.cpp)
  target_include_directories(fuzz_can_frames PRIVATE ${HDDSERVO_ROOT}/host/hil/include ${HDDSERVO_ROOT}/tests/support)
  target_link_libraries(fuzz_can_frames PRIVATE hddservo_hal hddservo_hal_linux_board hddservo_hal_file_flash hddservo_core)
  target_link_options(fuzz_can_frames PRIVATE -fsanitize=fuzzer,address,undefined)
  # The host side's parsers and decoders (issue 15): candump logs, servoctl's view of the drive's
  # answers, parameter files. hostlib needs fmt, toml++ and CLI11 (system packages).
  add_subdirectory(${HDDSERVO_ROOT}/host/lib hostlib EXCLUDE_FROM_ALL)
  add_executable(fuzz_candump fuzz_candump.cpp)
  target_link_libraries(fuzz_candump PRIVATE hddservo_hal_socketcan)
  add_executable(fuzz_host_decoders fuzz_host_decoders.cpp)
  target_include_directories(fuzz_host_decoders PRIVATE ${HDDSERVO_ROOT}/host/hil/include)
  target_link_libraries(fuzz_host_decoders PRIVATE hddservo_hostlib)
  add_executable(fuzz_param_toml fuzz_param_toml.cpp)
  target_link_libraries(fuzz_param_toml PRIVATE hddservo_hostlib)
  # The CAN controllers' decoders: the STM32 FDCAN driver (header-only, on a register block in
  # host memory) and SocketCAN's error frames.
  add_executable(fuzz_can_decoders fuzz_can_decoders.cpp)
  target_include_directories(fuzz_can_decoders PRIVATE ${HDDSERVO_ROOT}/hal/stm32_common/include)
  target_link_libraries(fuzz_can_decoders PRIVATE hddservo_hal_socketcan hddservo_hal)
  foreach(t fuzz_candump fuzz_host_decoders fuzz_param_toml fuzz_can_decoders)
    target_link_options(${t} PRIVATE -fsanitize=fuzzer,address,undefined)
  endforeach()
  return()
endif()

add_executable(fuzz_can_frames_replay fuzz_can_frames.cpp replay_main.cpp)
target_include_directories(fuzz_can_frames_replay PRIVATE ${PROJECT_SOURCE_DIR}/host/hil/include)
target_link_libraries(fuzz_can_frames_replay PRIVATE hddservo_hal hddservo_hal_linux_board hddservo_hal_file_flash hddservo_core)
add_test(NAME fuzz.corpus_and_regressions_replay
         COMMAND fuzz_can_frames_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus ${CMAKE_CURRENT_SOURCE_DIR}/regressions)
set_tests_properties(fuzz.corpus_and_regressions_replay PROPERTIES LABELS "unit;fuzz")

# The host-side targets, replayed the same way (their seed corpora: corpus_<target>/).
if(TARGET hddservo_hal_socketcan)
  add_executable(fuzz_candump_replay fuzz_candump.cpp replay_main.cpp)
  target_link_libraries(fuzz_candump_replay PRIVATE hddservo_hal_socketcan)
  add_test(NAME fuzz.candump_replay COMMAND fuzz_candump_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus_candump)
  set_tests_properties(fuzz.candump_replay PROPERTIES LABELS "unit;fuzz")
  add_executable(fuzz_can_decoders_replay fuzz_can_decoders.cpp replay_main.cpp)
  target_include_directories(fuzz_can_decoders_replay PRIVATE ${PROJECT_SOURCE_DIR}/hal/stm32_common/include)
  target_link_libraries(fuzz_can_decoders_replay PRIVATE hddservo_hal_socketcan hddservo_hal)
  add_test(NAME fuzz.can_decoders_replay COMMAND fuzz_can_decoders_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus_can_decoders)
  set_tests_properties(fuzz.can_decoders_replay PROPERTIES LABELS "unit;fuzz")
endif()
if(TARGET hddservo_hostlib)
  add_executable(fuzz_host_decoders_replay fuzz_host_decoders.cpp replay_main.cpp)
  target_include_directories(fuzz_host_decoders_replay PRIVATE ${PROJECT_SOURCE_DIR}/host/hil/include)
  target_link_libraries(fuzz_host_decoders_replay PRIVATE hddservo_hostlib)
  add_executable(fuzz_param_toml_replay fuzz_param_toml.cpp replay_main.cpp)
  target_link_libraries(fuzz_param_toml_replay PRIVATE hddservo_hostlib)
  add_test(NAME fuzz.host_decoders_replay COMMAND fuzz_host_decoders_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus_host_decoders)
  add_test(NAME fuzz.param_toml_replay COMMAND fuzz_param_toml_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus_param_toml)
  set_tests_properties(fuzz.host_decoders_replay fuzz.param_toml_replay PROPERTIES LABELS "unit;fuzz")
endif()

add_executable(hil_logic_tests test_hil_nodes.cpp test_write_lock_over_can.cpp test_telemetry_nodes.cpp test_persistence_over_can.cpp
  test_dbc_strict.cpp)
target_link_libraries(hil_logic_tests PRIVATE hddservo_hil hddservo_hal_file_flash hddservo_hal_socketcan GTest::gtest_main)
target_compile_definitions(hil_logic_tests PRIVATE HDDSERVO_DBC_PATH="${PROJECT_SOURCE_DIR}/firmware/protocol/hddservo.dbc")
gtest_discover_tests(hil_logic_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS hil)

# The 10-minute soak (6,000,000 samples of simulated time, test_soak.cpp): its own executable and
# test, labelled soak (ctest -L soak; it runs in host-debug's ctest with the rest: 122 s of CPU under
# ASan + UBSan, docs/hil.md).
add_executable(hil_soak test_soak.cpp)
target_include_directories(hil_soak PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(hil_soak PRIVATE hddservo_hil hddservo_hal_file_flash GTest::gtest_main)
add_test(NAME hil.soak_10min COMMAND hil_soak)
set_tests_properties(hil.soak_10min PROPERTIES LABELS "hil;soak" TIMEOUT 1200)

file(GLOB unit_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(unit_tests ${unit_sources})
target_link_libraries(unit_tests PRIVATE hddservo_core hddservo_twin GTest::gtest_main)
target_compile_definitions(unit_tests PRIVATE HDDSERVO_DBC_PATH="${PROJECT_SOURCE_DIR}/firmware/protocol/hddservo.dbc"
                                              HDDSERVO_FIRMWARE_DIR="${PROJECT_SOURCE_DIR}/firmware")
gtest_discover_tests(unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
add_test(NAME protocol.dbc_loads_in_canmatrix
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/dbc_loads_in_canmatrix.py ${PROJECT_SOURCE_DIR}/firmware/protocol/hddservo.dbc)
set_tests_properties(protocol.dbc_loads_in_canmatrix PROPERTIES LABELS unit)

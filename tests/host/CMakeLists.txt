file(GLOB host_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(host_tests ${host_test_sources})
target_link_libraries(host_tests PRIVATE hddservo_replay servoctl_table_cache GTest::gtest_main)
target_compile_definitions(host_tests PRIVATE SERVO_REPLAY_EXE="$<TARGET_FILE:servo-replay>")
add_dependencies(host_tests servo-replay)
gtest_discover_tests(host_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS host)
add_test(NAME host.servo_report_cli
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/servo_report_cli.sh $<TARGET_FILE:hddsim> $<TARGET_FILE:servo-report>)
set_tests_properties(host.servo_report_cli PROPERTIES LABELS host TIMEOUT 120)
# Every tool's command line: exit codes, defaults in --help, validation, presets from a copied
# binary, servo-report reading servo-replay's output.
add_test(NAME host.tool_cli
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tool_cli.sh ${CMAKE_CURRENT_BINARY_DIR}/tool_cli $<TARGET_FILE:hddsim>
                 $<TARGET_FILE:servoctl> $<TARGET_FILE:servo-fw> $<TARGET_FILE:hil-plant> $<TARGET_FILE:servo-report>
                 $<TARGET_FILE:servo-replay> $<TARGET_FILE:can-bus-load> $<TARGET_FILE:servo-unlock-response>)
# ~60 tool runs under ASan: 230 s on a loaded 2-core machine.
set_tests_properties(host.tool_cli PROPERTIES LABELS host TIMEOUT 900)

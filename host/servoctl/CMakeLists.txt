find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
# The parameter-table cache on its own, for servoctl and its tests (tests/host/test_table_cache.cpp).
add_library(servoctl_table_cache STATIC table_cache.cpp)
target_include_directories(servoctl_table_cache PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(servoctl_table_cache PUBLIC hddservo_hostlib PRIVATE fmt::fmt nlohmann_json::nlohmann_json)
add_executable(servoctl main.cpp security_commands.cpp store_commands.cpp mode_commands.cpp stream.cpp capture.cpp telemetry_link.cpp frf.cpp)
target_link_libraries(servoctl PRIVATE servoctl_table_cache hddservo_hal_socketcan hddservo_unlock hddservo_core hddservo_hil hddservo_loop hddservo_hostlib CLI11::CLI11 fmt::fmt)

find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
add_executable(servoctl main.cpp security_commands.cpp store_commands.cpp mode_commands.cpp stream.cpp capture.cpp telemetry_link.cpp frf.cpp)
target_link_libraries(servoctl PRIVATE hddservo_hal_socketcan hddservo_unlock hddservo_core hddservo_hil hddservo_loop hddservo_hostlib CLI11::CLI11 fmt::fmt)

find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
add_executable(servoctl main.cpp security_commands.cpp)
target_link_libraries(servoctl PRIVATE hddservo_hal_socketcan hddservo_unlock hddservo_core CLI11::CLI11 fmt::fmt)

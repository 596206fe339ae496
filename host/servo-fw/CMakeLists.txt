find_package(CLI11 REQUIRED)
add_executable(servo-fw main.cpp)
target_link_libraries(servo-fw PRIVATE hddservo_hil hddservo_hal_socketcan hddservo_hal_file_flash hddservo_unlock CLI11::CLI11)

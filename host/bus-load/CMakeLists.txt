# can-bus-load: computed bus load of the HIL traffic on classic CAN and CAN FD (vcan has no bit
# rate to measure). The formulas are a library so tests/socketcan can check them.
find_package(CLI11 REQUIRED)
add_library(hddservo_bus_load STATIC bus_load.cpp)
target_include_directories(hddservo_bus_load PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hddservo_bus_load PRIVATE hddservo_hostlib)

add_executable(can-bus-load main.cpp)
target_link_libraries(can-bus-load PRIVATE hddservo_bus_load hddservo_hostlib CLI11::CLI11)

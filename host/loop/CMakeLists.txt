# hddservo_loop: the closed loop around ServoLoop, shared by the in-process simulation (hddsim
# closed-loop) and the HIL plant node (hil-plant), so both produce the very same trajectory.
add_library(hddservo_loop STATIC src/drive_side.cpp src/trajectory.cpp src/metrics.cpp src/margins.cpp src/bench.cpp src/loop_frf.cpp src/inject_run.cpp)
target_include_directories(hddservo_loop PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hddservo_loop PUBLIC hddservo_sim hddservo_hostlib hddservo_core)

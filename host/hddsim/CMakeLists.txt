# hddsim: the drive simulator's command-line tool (replay, frf, hysteresis, closed-loop).
if(CMAKE_CROSSCOMPILING OR NOT TARGET hddservo_sim)
  return()
endif()
find_package(CLI11 REQUIRED)

# The pieces tests use directly (CSV input, atomic output, gnuplot), and the subcommands.
add_library(hddsim_lib STATIC
 
  replay.cpp
  frf_command.cpp
  hysteresis_command.cpp
  closed_loop.cpp
  bench_case.cpp
)
target_include_directories(hddsim_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hddsim_lib PUBLIC hddservo_sim hddservo_loop CLI11::CLI11)

add_executable(hddsim main.cpp)
target_link_libraries(hddsim PRIVATE hddsim_lib)

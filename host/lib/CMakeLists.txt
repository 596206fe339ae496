# hddservo_hostlib: what every host tool shares: numbers as typed, parameter values in user
# units, parameter files, strict CSV input with line numbers in every error, atomic output
# files, gnuplot for the PNGs, and the command line's exit codes, defaults and range checks.
find_package(tomlplusplus REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
add_library(hddservo_hostlib STATIC src/param_units.cpp src/param_file.cpp src/csv.cpp src/output_file.cpp src/cli.cpp
            src/number.cpp src/gnuplot.cpp)
target_include_directories(hddservo_hostlib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hddservo_hostlib PUBLIC hddservo_core fmt::fmt CLI11::CLI11 PRIVATE tomlplusplus::tomlplusplus)

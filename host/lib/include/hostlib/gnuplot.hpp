// Plots: gnuplot on a script (pngcairo), shared by hddsim and servoctl.
#pragma once

#include <string>

namespace hddservo::hostlib {

// Runs gnuplot on a script. Throws std::runtime_error if gnuplot is missing or fails.
void run_gnuplot(const std::string& script);

// A string as a gnuplot single-quoted literal.
std::string gnuplot_quote(const std::string& text);

}  // namespace hddservo::hostlib

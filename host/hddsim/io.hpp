// hddsim's plots: gnuplot (hostlib/gnuplot.hpp). (CSV input and all-or-nothing output files:
// hostlib/csv.hpp and hostlib/output_file.hpp, shared by every host tool.)
#pragma once

#include "hostlib/gnuplot.hpp"

namespace hddsim {

using hddservo::hostlib::gnuplot_quote;
using hddservo::hostlib::run_gnuplot;

}  // namespace hddsim

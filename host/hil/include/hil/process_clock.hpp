// Clocks the HIL programs report with: CLOCK_MONOTONIC for deadlines and latencies (the
// PeriodicTimer's clock), CLOCK_REALTIME to compare with kernel receive timestamps (SO_TIMESTAMPNS
// and candump use it), and the process's CPU time for the per-sample cost.
#pragma once

#include <cstdint>
#include <ctime>
#include <sys/resource.h>

#include "hal/socketcan/periodic_timer.hpp"

namespace hddservo::hil {

inline std::int64_t monotonic_ns() { return hal::socketcan::MonotonicClock::now_ns(); }

inline std::int64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

inline double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

}  // namespace hddservo::hil

// MonotonicClock and try_realtime(); the timer itself is a template in the header.
#include "hal/socketcan/periodic_timer.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <system_error>

namespace hddservo::hal::socketcan {

std::int64_t MonotonicClock::now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void MonotonicClock::sleep_until_ns(std::int64_t deadline_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000);
  // Absolute: a signal that interrupts the sleep just sleeps again to the same deadline.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

std::string RealtimeReport::summary() const {
  std::string s = fifo ? "SCHED_FIFO priority " + std::to_string(priority) : "no SCHED_FIFO (" + fifo_error + ")";
  s += memory_locked ? ", memory locked"
                     : (mlock_error.empty() ? ", memory not locked" : ", memory not locked (" + mlock_error + ")");
  return s;
}

RealtimeReport try_realtime(int fifo_priority, bool lock_memory) {
  RealtimeReport r;
  if (fifo_priority > 0) {
    const int lo = sched_get_priority_min(SCHED_FIFO), hi = sched_get_priority_max(SCHED_FIFO);
    sched_param p{};
    p.sched_priority = std::clamp(fifo_priority, lo, hi);
    const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
    if (err == 0) {
      r.fifo = true;
      r.priority = p.sched_priority;
    } else {
      r.fifo_error = "pthread_setschedparam(SCHED_FIFO, " + std::to_string(p.sched_priority) +
                     "): " + std::error_code(err, std::generic_category()).message();
    }
  } else {
    r.fifo_error = "not requested";
  }
  if (lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      r.memory_locked = true;
    } else {
      r.mlock_error = "mlockall: " + std::error_code(errno, std::generic_category()).message();
    }
  }
  return r;
}

}  // namespace hddservo::hal::socketcan

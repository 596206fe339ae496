// PeriodicTimer: the Linux sample timer (hal::SampleTimer, kPeriod_ns = 100000 -> 10 kHz).
//
// Deadlines are absolute: deadline_k = start + k * period on CLOCK_MONOTONIC, slept to with
// clock_nanosleep(TIMER_ABSTIME), so the wake-up jitter of one period never shifts the next
// (no drift accumulates). wait_next() returns how late the wake-up was. A wake-up at or after
// the following deadline is a deadline miss: the deadlines already in the past are skipped (not
// served in a burst of catch-up wake-ups) and counted, and the grid stays anchored at start().
//
// The clock is a template parameter so the semantics can be tested with a fake clock; never
// assert wall-clock times in tests.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

#include "hal/interfaces.hpp"

namespace hddservo::hal::socketcan {

// CLOCK_MONOTONIC with clock_nanosleep(TIMER_ABSTIME) (restarted on EINTR).
struct MonotonicClock {
  static std::int64_t now_ns();
  static void sleep_until_ns(std::int64_t deadline_ns);
};

template <class Clock, std::uint32_t PeriodNs = 100000>
class BasicPeriodicTimer {
 public:
  static constexpr std::uint32_t kPeriod_ns = PeriodNs;
  static_assert(PeriodNs > 0);

  explicit BasicPeriodicTimer(Clock clock = Clock{}) : clock_(clock) {}

  // The first deadline is one period from now. Restarting resets the grid, not the counters.
  void start() {
    start_ns_ = clock_.now_ns();
    next_ns_ = start_ns_ + kPeriod_ns;
    tick_ = 0;
    running_ = true;
  }
  void stop() { running_ = false; }
  bool running() const { return running_; }

  // Sleeps until the next deadline; returns how late the wake-up was (>= 0). A stopped timer is
  // started first.
  std::chrono::nanoseconds wait_next() {
    if (!running_) start();
    const std::int64_t deadline = next_ns_;
    clock_.sleep_until_ns(deadline);
    const std::int64_t now = clock_.now_ns();
    const std::int64_t late = now > deadline ? now - deadline : 0;
    ++wakeups_;
    ++tick_;
    // Deadlines at or before `now` other than this one are lost: skip them.
    const std::int64_t skipped = late / static_cast<std::int64_t>(kPeriod_ns);
    if (skipped > 0) {
      ++misses_;
      skipped_ += static_cast<std::uint64_t>(skipped);
      tick_ += static_cast<std::uint64_t>(skipped);
    }
    next_ns_ = deadline + (skipped + 1) * static_cast<std::int64_t>(kPeriod_ns);
    if (late > max_late_ns_) max_late_ns_ = late;
    return std::chrono::nanoseconds(late);
  }

  // Index of the latest deadline at or before the last wake-up (1 after the first on-time one;
  // skipped deadlines count): tick() * period is the time since start() the current sample
  // stands for.
  std::uint64_t tick() const { return tick_; }
  std::uint64_t wakeups() const { return wakeups_; }
  std::uint64_t deadline_misses() const { return misses_; }   // wake-ups that lost >= 1 deadline
  std::uint64_t skipped_periods() const { return skipped_; }  // deadlines lost in all
  std::int64_t max_lateness_ns() const { return max_late_ns_; }
  std::int64_t start_ns() const { return start_ns_; }
  std::int64_t next_deadline_ns() const { return next_ns_; }
  Clock& clock() { return clock_; }

 private:
  Clock clock_;
  bool running_ = false;
  std::int64_t start_ns_ = 0;
  std::int64_t next_ns_ = 0;
  std::uint64_t tick_ = 0;
  std::uint64_t wakeups_ = 0;
  std::uint64_t misses_ = 0;
  std::uint64_t skipped_ = 0;
  std::int64_t max_late_ns_ = 0;
};

using PeriodicTimer = BasicPeriodicTimer<MonotonicClock>;
static_assert(hal::SampleTimer<PeriodicTimer>);
static_assert(PeriodicTimer::kPeriod_ns == 100000);

// What try_realtime() managed. Nothing here fails a program: an unprivileged run reports.
struct RealtimeReport {
  bool fifo = false;           // SCHED_FIFO set on the calling thread
  int priority = 0;            // its priority when set
  std::string fifo_error;      // why not, e.g. "pthread_setschedparam(SCHED_FIFO, 80): Operation not permitted"
  bool memory_locked = false;  // mlockall(MCL_CURRENT | MCL_FUTURE) succeeded
  std::string mlock_error;
  std::string summary() const;  // one line
};

// Asks for SCHED_FIFO at `fifo_priority` (clamped to the allowed range; <= 0 skips it) for the
// calling thread and, when `lock_memory`, mlockall. Never throws. Do not lock memory in ASan
// builds: the sanitizer's shadow mappings would all be faulted in.
RealtimeReport try_realtime(int fifo_priority = 80, bool lock_memory = true);

}  // namespace hddservo::hal::socketcan

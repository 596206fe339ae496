// PeriodicTimer semantics with a fake clock (no wall-clock assertions).
#include <gtest/gtest.h>

#include <pthread.h>
#include <sched.h>

#include <deque>

#include "hal/socketcan/periodic_timer.hpp"

namespace sc = hddservo::hal::socketcan;

namespace {

// Sleeps are instantaneous; each wake-up happens `latencies.front()` after the deadline asked for
// (0 once the script runs out). Records every deadline slept to.
struct FakeClockState {
  std::int64_t now = 1'000'000'000;
  std::deque<std::int64_t> latencies;
  std::vector<std::int64_t> deadlines;
};
struct FakeClock {
  FakeClockState* s;
  std::int64_t now_ns() const { return s->now; }
  void sleep_until_ns(std::int64_t deadline) const {
    s->deadlines.push_back(deadline);
    std::int64_t late = 0;
    if (!s->latencies.empty()) {
      late = s->latencies.front();
      s->latencies.pop_front();
    }
    if (deadline + late > s->now) s->now = deadline + late;
  }
};
using Timer = sc::BasicPeriodicTimer<FakeClock>;
constexpr std::int64_t T = 100'000;

}  // namespace

static_assert(hddservo::hal::SampleTimer<Timer>);

TEST(PeriodicTimer, AbsoluteDeadlinesDoNotDrift) {
  FakeClockState st;
  st.latencies = {30'000, 5'000, 90'000, 0, 99'999};  // late, but each before the next deadline
  Timer t(FakeClock{&st});
  t.start();
  const std::int64_t t0 = st.now;
  std::vector<std::int64_t> late;
  for (int i = 0; i < 10; ++i) late.push_back(t.wait_next().count());
  EXPECT_EQ(late, (std::vector<std::int64_t>{30'000, 5'000, 90'000, 0, 99'999, 0, 0, 0, 0, 0}));
  // The deadlines stay on the grid start + k * T whatever the lateness was.
  for (std::size_t k = 0; k < st.deadlines.size(); ++k)
    EXPECT_EQ(st.deadlines[k], t0 + static_cast<std::int64_t>(k + 1) * T) << k;
  EXPECT_EQ(t.deadline_misses(), 0u);
  EXPECT_EQ(t.skipped_periods(), 0u);
  EXPECT_EQ(t.tick(), 10u);
  EXPECT_EQ(t.max_lateness_ns(), 99'999);
}

TEST(PeriodicTimer, LateWakeUpsAreMissesAndSkipLostDeadlines) {
  FakeClockState st;
  st.latencies = {T, 0, 250'000, 0};  // exactly one period late: a miss; then 2.5 periods late
  Timer t(FakeClock{&st});
  t.start();
  const std::int64_t t0 = st.now;
  EXPECT_EQ(t.wait_next().count(), T);  // woke at t0 + 2T: deadline t0 + 2T is lost
  EXPECT_EQ(t.deadline_misses(), 1u);
  EXPECT_EQ(t.skipped_periods(), 1u);
  EXPECT_EQ(t.tick(), 2u);
  EXPECT_EQ(t.next_deadline_ns(), t0 + 3 * T);
  EXPECT_EQ(t.wait_next().count(), 0);
  EXPECT_EQ(t.tick(), 3u);
  EXPECT_EQ(t.wait_next().count(), 250'000);  // deadline t0 + 4T, woke at t0 + 6.5T
  EXPECT_EQ(t.deadline_misses(), 2u);
  EXPECT_EQ(t.skipped_periods(), 3u);           // t0 + 5T and t0 + 6T lost
  EXPECT_EQ(t.tick(), 6u);                      // the latest deadline passed
  EXPECT_EQ(t.next_deadline_ns(), t0 + 7 * T);  // still on the grid, in the future
  EXPECT_GT(t.next_deadline_ns(), st.now);
  EXPECT_EQ(t.wait_next().count(), 0);
  EXPECT_EQ(st.deadlines.back(), t0 + 7 * T);
  EXPECT_EQ(t.wakeups(), 4u);
}

TEST(PeriodicTimer, StopStartAndImplicitStart) {
  FakeClockState st;
  Timer t(FakeClock{&st});
  EXPECT_FALSE(t.running());
  t.wait_next();  // starts itself
  EXPECT_TRUE(t.running());
  EXPECT_EQ(t.tick(), 1u);
  st.now += 10 * T;  // time passes while stopped
  t.stop();
  t.start();  // a new grid from now: no misses for the pause
  EXPECT_EQ(t.wait_next().count(), 0);
  EXPECT_EQ(t.deadline_misses(), 0u);
  EXPECT_EQ(t.tick(), 1u);
}

TEST(PeriodicTimer, RealClockMovesForward) {
  // Only that it runs and returns non-negative lateness; no timing assertions.
  sc::PeriodicTimer t;
  t.start();
  for (int i = 0; i < 5; ++i) EXPECT_GE(t.wait_next().count(), 0);
  EXPECT_GE(t.tick(), 5u);
  EXPECT_GE(sc::MonotonicClock::now_ns(), t.start_ns());
}

TEST(PeriodicTimer, RealtimeReportsInsteadOfFailing) {
  // SCHED_FIFO only (no mlockall under ASan); either it worked or it says why.
  const auto r = sc::try_realtime(10, /*lock_memory=*/false);
  if (!r.fifo) {
    EXPECT_FALSE(r.fifo_error.empty());
  } else {
    EXPECT_EQ(r.priority, 10);
    sched_param p{};  // back to SCHED_OTHER for the rest of the tests
    EXPECT_EQ(pthread_setschedparam(pthread_self(), SCHED_OTHER, &p), 0);
  }
  EXPECT_FALSE(r.summary().empty());
}

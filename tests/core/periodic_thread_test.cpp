// The real-time loop's thread: it ticks at its period with due times one period apart,
// reports how it is scheduled, measures its jitter consistently, and stops promptly.
#include "arkiosk/core/periodic_thread.hpp"

#include <atomic>
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

namespace arkiosk {
namespace {

TEST(PeriodicThread, TicksAtMostOncePerPeriodWithRisingDueTimes) {
  std::atomic<std::uint64_t> ticks{0}, misaligned{0};
  std::atomic<TimeNs> first_due{0}, last_due{0};
  PeriodicOptions o;
  o.period_ns = 1'000'000;
  o.realtime = false;
  auto thread = PeriodicThread::start(o, [&](TimeNs due) {
    if (first_due.load() == 0) first_due = due;
    // Due times lie on the 1 ms grid from the first one, unless periods were skipped
    // after an overrun, which restarts the grid; so only check they never go backwards.
    if (due <= last_due.load()) ++misaligned;
    last_due = due;
    ++ticks;
  });
  ASSERT_TRUE(thread) << thread.error().message;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  (*thread)->stop();
  const JitterStats j = (*thread)->jitter();
  const double span_ms = ns_to_s(last_due.load() - first_due.load()) * 1e3;
  std::printf("%llu ticks over %.1f ms; jitter p50 %.1f us, p99 %.1f us, max %.1f us, %llu overruns; %s\n",
              (unsigned long long)ticks.load(), span_ms, j.p50_us, j.p99_us, j.max_us,
              (unsigned long long)j.overruns, (*thread)->scheduling().c_str());
  EXPECT_EQ(misaligned.load(), 0u);
  // A loaded machine may skip periods, never add them: at most one tick per period.
  EXPECT_LE(static_cast<double>(ticks.load()), span_ms + 1.5);
  EXPECT_GT(ticks.load(), 100u) << "it should run most of its 500 periods";
  EXPECT_EQ(j.periods, ticks.load() - 1);
  EXPECT_LE(j.p50_us, j.p99_us);
  EXPECT_LE(j.p99_us, j.max_us);
  EXPECT_NE((*thread)->scheduling().find("normal priority"), std::string::npos);
}

TEST(PeriodicThread, AsksForRealTimeAndSaysWhatItGot) {
  PeriodicOptions o;
  o.realtime = true;
  auto thread = PeriodicThread::start(o, [](TimeNs) {});
  ASSERT_TRUE(thread) << thread.error().message;
  const std::string s = (*thread)->scheduling();
  // Either it got SCHED_FIFO (root, or an RLIMIT_RTPRIO), or it says why not.
  EXPECT_TRUE(s.rfind("SCHED_FIFO 80", 0) == 0 || s.find("was refused") != std::string::npos) << s;
}

TEST(PeriodicThread, StopsWithinAPeriodOrTwo) {
  PeriodicOptions o;
  o.period_ns = 5'000'000;
  o.realtime = false;
  auto thread = PeriodicThread::start(o, [](TimeNs) {});
  ASSERT_TRUE(thread);
  const auto t0 = std::chrono::steady_clock::now();
  (*thread)->stop();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(200));
}

TEST(PeriodicThread, BadOptionsAreNamed) {
  PeriodicOptions o;
  o.period_ns = 1000;
  auto r = PeriodicThread::start(o, [](TimeNs) {});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("the period must be 10 us to 10 s, not 1000 ns"), std::string::npos);
  o = {};
  o.priority = 120;
  r = PeriodicThread::start(o, [](TimeNs) {});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("priority 120 is not 1 to 99"), std::string::npos);
  r = PeriodicThread::start({}, nullptr);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("no function to run"), std::string::npos);
}

}  // namespace
}  // namespace arkiosk

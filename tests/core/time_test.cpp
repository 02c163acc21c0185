#include "arkiosk/core/time.hpp"

#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "arkiosk/core/error.hpp"

namespace arkiosk {
namespace {

TEST(Time, MonotonicNanosecondsAgreeWithTheSteadyClock) {
  // std::chrono::steady_clock is CLOCK_MONOTONIC on Linux: an independent reading of it.
  const auto steady_before = std::chrono::steady_clock::now();
  const TimeNs before = monotonic_ns();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const TimeNs after = monotonic_ns();
  const auto steady_after = std::chrono::steady_clock::now();
  const auto steady_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(steady_after - steady_before).count();
  EXPECT_GE(after - before, 20'000'000);
  EXPECT_LE(after - before, steady_ns);
  EXPECT_DOUBLE_EQ(ns_to_s(1'500'000'000), 1.5);
  EXPECT_EQ(s_to_ns(0.25), 250'000'000);
}

TEST(Time, WallClockIsUnixTime) {
  // Later than 2024-01-01 and earlier than 2100: catches a clock read in the wrong unit.
  EXPECT_GT(wall_clock_ns(), 1'704'067'200LL * 1'000'000'000);
  EXPECT_LT(wall_clock_ns(), 4'102'444'800LL * 1'000'000'000);
}

TEST(Error, EveryCodeHasItsOwnName) {
  const Errc all[] = {Errc::invalid_argument, Errc::parse, Errc::io,      Errc::not_found,
                      Errc::version,          Errc::device, Errc::timeout, Errc::numeric};
  for (const Errc a : all) {
    for (const Errc b : all) {
      if (a != b) {
        EXPECT_NE(to_string(a), to_string(b));
      }
    }
  }
  const Status failed = fail(Errc::io, "disk.json: cannot write");
  ASSERT_FALSE(failed);
  EXPECT_EQ(failed.error().message, "disk.json: cannot write");
}

}  // namespace
}  // namespace arkiosk

// The triple buffer between the real-time loop and the render loop: the consumer sees
// only whole values, never an older one after a newer one, and the newest in the end.
#include "arkiosk/core/latest_value.hpp"

#include <atomic>
#include <thread>

#include <gtest/gtest.h>

namespace arkiosk {
namespace {

// A value that shows tearing: every field holds the same number.
struct Pose {
  std::uint64_t n[8];
};

TEST(LatestValue, OneThreadSeesWhatWasPublishedAndWhetherItIsNew) {
  LatestValue<int> v(7);
  int got = 0;
  EXPECT_FALSE(v.read(got));
  EXPECT_EQ(got, 7);
  v.publish(8);
  v.publish(9);
  EXPECT_TRUE(v.read(got));
  EXPECT_EQ(got, 9) << "the newest, not the oldest";
  EXPECT_FALSE(v.read(got));
  EXPECT_EQ(got, 9);
}

TEST(LatestValue, AReaderOnAnotherThreadNeverSeesATornOrOlderValue) {
  LatestValue<Pose> v(Pose{});
  constexpr std::uint64_t kLast = 200'000;
  std::thread producer([&] {
    for (std::uint64_t i = 1; i <= kLast; ++i) {
      Pose p;
      for (auto& x : p.n) x = i;
      v.publish(p);
    }
  });
  std::uint64_t last = 0, torn = 0, backwards = 0, fresh = 0;
  Pose p{};
  while (last < kLast) {
    fresh += v.read(p);
    for (auto x : p.n) torn += x != p.n[0];
    backwards += p.n[0] < last;
    last = p.n[0];
  }
  producer.join();
  std::printf("%llu fresh reads of %llu values\n", (unsigned long long)fresh, (unsigned long long)kLast);
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
  EXPECT_GT(fresh, 0u);
}

}  // namespace
}  // namespace arkiosk

// The bounded queue from the tracker's reader to the real-time loop: order kept, nothing
// lost or duplicated across threads, a full queue refuses rather than overwrites.
#include "arkiosk/core/spsc_queue.hpp"

#include <cstdint>
#include <thread>

#include <gtest/gtest.h>

namespace arkiosk {
namespace {

TEST(SpscQueue, KeepsOrderAndRefusesWhenFull) {
  SpscQueue<int> q(3);
  EXPECT_EQ(q.capacity(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(q.push(i));
  EXPECT_FALSE(q.push(99)) << "full";
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(q.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(q.pop(v)) << "empty";
  EXPECT_TRUE(q.push(5));
  ASSERT_TRUE(q.pop(v));
  EXPECT_EQ(v, 5);
}

TEST(SpscQueue, EveryItemCrossesThreadsOnceAndInOrder) {
  SpscQueue<std::uint64_t> q(64);
  constexpr std::uint64_t kItems = 200'000;
  std::thread producer([&] {
    for (std::uint64_t i = 1; i <= kItems;)
      if (q.push(i)) ++i;
  });
  std::uint64_t expected = 1, wrong = 0, v = 0;
  while (expected <= kItems) {
    if (!q.pop(v)) continue;
    wrong += v != expected;
    ++expected;
  }
  producer.join();
  EXPECT_EQ(wrong, 0u);
  EXPECT_FALSE(q.pop(v));
}

}  // namespace
}  // namespace arkiosk

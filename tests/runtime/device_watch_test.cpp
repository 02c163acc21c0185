// The appliance's view of a device that may be missing: retried at its interval and no
// more often, picked up when it comes, and named on screen while it is away.
#include "arkiosk/runtime/runtime.hpp"

#include <gtest/gtest.h>

namespace arkiosk::runtime {
namespace {

constexpr TimeNs kMs = 1'000'000;

TEST(DeviceWatch, AMissingDeviceIsTriedAtOnceThenOncePerRetryInterval) {
  DeviceWatch w("Tracker", 1000 * kMs);
  const TimeNs t0 = 5'000 * kMs;
  EXPECT_TRUE(w.due(t0));  // never tried
  int tries = 0;
  // Ten seconds of a render loop at 100 Hz asking whether to try.
  for (TimeNs t = t0; t < t0 + 10'000 * kMs; t += 10 * kMs) {
    if (w.due(t)) {
      ++tries;
      w.down(t, "no tracker attached");
    }
  }
  EXPECT_EQ(tries, 10);
  EXPECT_EQ(w.attempts(), 10u);
  EXPECT_FALSE(w.present());
  EXPECT_EQ(w.changes(), 0u);  // it was never there
}

TEST(DeviceWatch, ItIsPickedUpWhenItComesAndCountsTheChange) {
  DeviceWatch w("Camera", 500 * kMs);
  w.down(0, "no camera found");
  EXPECT_FALSE(w.due(499 * kMs));
  EXPECT_TRUE(w.due(500 * kMs));
  w.up(500 * kMs);
  EXPECT_TRUE(w.present());
  EXPECT_FALSE(w.due(10'000 * kMs));  // a present device is not reopened
  EXPECT_EQ(w.attempts(), 0u);
  EXPECT_EQ(w.changes(), 1u);
  EXPECT_EQ(w.since_ns(), 500 * kMs);
  w.down(700 * kMs, "frame timeout");
  EXPECT_EQ(w.changes(), 2u);
  EXPECT_EQ(w.since_ns(), 700 * kMs);
  EXPECT_FALSE(w.due(800 * kMs));  // just lost: wait a retry interval
  EXPECT_TRUE(w.due(1200 * kMs));
}

TEST(DeviceWatch, ATinyRetryIntervalIsRaisedSoADeadDeviceCannotSpin) {
  DeviceWatch w("Buttons", 0);
  w.down(0, "x");
  EXPECT_FALSE(w.due(9 * kMs));
  EXPECT_TRUE(w.due(10 * kMs));
}

TEST(DeviceWatch, TheScreenNamesEachMissingDeviceAndWhy) {
  DeviceWatch tracker("Tracker", kMs), camera("Camera", kMs), buttons("Buttons", kMs);
  tracker.down(0, "no tracker attached.");
  camera.up(0);
  buttons.down(0, "");
  const DeviceWatch* all[] = {&tracker, &camera, &buttons};
  const auto lines = missing_lines(all);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], "Tracker missing: no tracker attached. Retrying.");
  EXPECT_EQ(lines[1], "Buttons missing: gone. Retrying.");
  tracker.up(1);
  buttons.up(1);
  EXPECT_TRUE(missing_lines(all).empty());
}

}  // namespace
}  // namespace arkiosk::runtime

// Motion to photon (control/control.hpp): the pointer's object predicted to when its
// frame is on screen, against the analytic pose of an object carried rigidly by a
// pointer moving and turning at constant velocity; and the presentation estimate's
// median against its own window of durations.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "arkiosk/control/control.hpp"

namespace arkiosk::control {
namespace {

constexpr TimeNs kMs = 1'000'000;

// The pointer's receiver in the tracker's frame at t: 0.4 m/s along x and 60 deg/s
// about z, from a base pose.
Transform pointer_at(TimeNs t_ns) {
  const double t = 1e-9 * static_cast<double>(t_ns);
  return make_transform(rotation_from_rotvec(Vec3(0, 0, std::numbers::pi / 3 * t)) * rotation_from_rotvec(Vec3(0.3, 0, 0)),
                        Vec3(0.1 + 0.4 * t, 0.2, 1.0));
}

struct Carried : ::testing::Test {
  const Transform T_world_tracker = make_transform(rotation_from_rotvec(Vec3(0, 0.2, 1.0)), Vec3(0.5, -0.3, 0.8));
  const Transform grab = make_transform(rotation_from_rotvec(Vec3(0.1, 0.2, 0)), Vec3(0.0, 0.05, -0.6));
  tracker::PoseHistory history;
  Transform object_at(TimeNs t) const { return T_world_tracker * pointer_at(t) * grab; }
  void SetUp() override {
    for (TimeNs t = 0; t <= 100 * kMs; t += kMs) history.add({t, t + kMs, true, pointer_at(t)});
  }
  ObjectPose held_at(TimeNs t) const {
    ObjectPose p;
    p.held = true;
    p.samples = 1;
    p.sample_t_ns = t;
    p.T_world_object = PackedPose::of(object_at(t));
    return p;
  }
};

double mm(const Transform& a, const Transform& b) { return 1e3 * (a.translation() - b.translation()).norm(); }
double deg(const Transform& a, const Transform& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180.0 / std::numbers::pi;
}

TEST_F(Carried, AHeldObjectIsCarriedToTheTimeAskedWithinTheHistoryAndPastIt) {
  const ObjectPose pose = held_at(80 * kMs);
  // Inside the history (interpolated) and 20 ms past its newest sample (predicted).
  for (const TimeNs at : {90 * kMs, 100 * kMs, 120 * kMs}) {
    const Transform got = predict_object_pose(pose, history, T_world_tracker, at);
    const Transform truth = object_at(at);
    EXPECT_LT(mm(got, truth), 0.05) << at / kMs << " ms";
    EXPECT_LT(deg(got, truth), 0.01) << at / kMs << " ms";
    // Without the prediction it lags: the grabbed point moves 1.6 mm or more in 10 ms.
    EXPECT_GT(mm(pose.T_world_object.transform(), truth), 1.6);
  }
}

TEST_F(Carried, ABlockedFallingOrLetGoObjectStaysWhereTheLoopHasIt) {
  const TimeNs at = 100 * kMs;
  for (int kind = 0; kind < 4; ++kind) {
    ObjectPose pose = held_at(80 * kMs);
    if (kind == 0) pose.blocked = true;
    if (kind == 1) pose.settling = true;
    if (kind == 2) pose.held = false;
    if (kind == 3) pose.sample_t_ns = 0;  // no sample yet
    const Transform got = predict_object_pose(pose, history, T_world_tracker, at);
    EXPECT_TRUE(got.isApprox(pose.T_world_object.transform())) << kind;
  }
}

TEST_F(Carried, NoPredictionBeyondItsHorizonOrAcrossAHole) {
  const ObjectPose pose = held_at(80 * kMs);
  // 100 ms past the newest sample, beyond a 50 ms horizon: held.
  EXPECT_TRUE(predict_object_pose(pose, history, T_world_tracker, 200 * kMs, 50 * kMs)
                  .isApprox(pose.T_world_object.transform()));
  // A sample time the history does not hold.
  const ObjectPose stale = held_at(-500 * kMs);
  EXPECT_TRUE(predict_object_pose(stale, history, T_world_tracker, 90 * kMs).isApprox(stale.T_world_object.transform()));
}

TEST(PresentationEstimate, IsTheMedianOfTheLastFifteenFramesDurations) {
  PresentationEstimate e;
  EXPECT_EQ(e.at(1000), 1000);  // nothing seen yet: now
  e.presented(0, 10 * kMs);
  EXPECT_EQ(e.at(1000), 1000 + 10 * kMs);
  e.presented(0, 30 * kMs);
  e.presented(0, 12 * kMs);
  EXPECT_EQ(e.at(0), 12 * kMs);  // the median of 10, 30 and 12: one slow frame does not move it
  for (int i = 0; i < 15; ++i) e.presented(100, 100 + 20 * kMs);
  EXPECT_EQ(e.at(0), 20 * kMs);  // the older ones have left the window
  e.presented(50, 10);           // a clock that went back counts as 0
  EXPECT_EQ(e.at(0), 20 * kMs);
}

}  // namespace
}  // namespace arkiosk::control

// Fig. 6.1 end to end through the real tracker path: the emulated tracker (the real
// firmware core behind umockdev) plays the pointer carrying the lamp toward the wall;
// the real hidapi and the tracker driver's reader thread read it at 1 kHz; its listener
// hands each report to the real-time loop, which checks every sample against the wall
// scene's depth map and lets the lamp fall when the button is let go. Run under
// umockdev-wrapper.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>

#include <gtest/gtest.h>

#include "arkiosk/control/control.hpp"
#include "arkiosk/hil/motions.hpp"
#include "arkiosk/hil/tracker_emulator.hpp"
#include "arkiosk/tracker/stream.hpp"
#include "wall_fixture.hpp"

namespace arkiosk::control {
namespace {

using namespace std::chrono_literals;

constexpr double kCarryStart_s = 1.5;  // device time; the stream is connected well before (even sanitized)

TEST(ManipulationHil, EveryTrackerReportIsCheckedAndTheLampStopsAtTheWallThenFalls) {
  const Wall& w = wall();
  ASSERT_NE(w.lamp, nullptr);
  const ManipulationSetup s = setup_for(w);
  const Transform T_world_lamp = w.lamp->T_world_object;

  // The kernel's 64-report hidraw queue: a stalled reader loses reports there, as on the
  // box; the loop must get every report the driver accepted.
  hil::EmulatorOptions emulator_options;
  auto emulator = hil::TrackerEmulator::start(hil::motion_from([s, T_world_lamp](double t) {
                                                 const CarryAt c = carry_at(T_world_lamp, t - kCarryStart_s);
                                                 hil::ReceiverPoses p;
                                                 p.camera = p.object = Transform::Identity();
                                                 p.pointer = receiver_for(s, c.tip);
                                                 p.pointer_button = c.button;
                                                 return p;
                                               }),
                                               emulator_options);
  ASSERT_TRUE(emulator) << emulator.error().message;

  // The bounding box (the paper's 8 points): this test is about the tracker path
  // delivering every report to the loop, so the per-sample check must keep up with
  // 1 kHz even under ASan; the mesh-vertex set is tests/control's (control_manipulation_test).
  auto points = point_set_of(w.lamp->mesh, physics::PointSet::Kind::bounding_box);
  ASSERT_TRUE(points);
  auto m = Manipulator::create(*w.collider, *points, s, T_world_lamp);
  ASSERT_TRUE(m) << m.error().message;
  auto world = physics::DepthWorld::create(*w.collider, *points, s.collision);
  ASSERT_TRUE(world);
  auto bounds = physics::bounds_of(vertices_of(w.lamp->mesh));
  ASSERT_TRUE(bounds);
  LoopOptions options;
  options.queue_capacity = 8192;  // several seconds: a stalled (sanitized, loaded) machine drops nothing
  options.gravity.gravity_screen = w.scene.T_world_camera.linear().transpose() * Vec3(0, 0, -1);
  auto loop = RealtimeLoop::start(*m, &*world, {*bounds, centroid_of(w.lamp->mesh)}, options);
  ASSERT_TRUE(loop) << loop.error().message;
  RealtimeLoop& rt = **loop;

  tracker::StreamOptions stream_options;
  stream_options.rate_hz = 1000;
  // The held reports that reached the loop: with the 64-report queue a slow reader
  // (a sanitizer build) loses some of the carry's, so the check is against these.
  std::atomic<std::uint64_t> held_reports{0};
  tracker::TrackerStream stream(stream_options, [&rt, &held_reports](const tracker::PoseReport& r, TimeNs t, TimeNs) {
    if (r.pointer_button) held_reports.fetch_add(1, std::memory_order_relaxed);
    rt.offer(pointer_sample_of(r, t));
  });

  const auto mesh_vertices = vertices_of(w.lamp->mesh);
  double worst = -1e9;
  int held_reads = 0;
  ObjectPose pose;
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (std::chrono::steady_clock::now() < deadline) {
    if (rt.latest(pose)) {
      held_reads += pose.held;
      worst = std::max(worst, worst_beyond(w, mesh_vertices, pose.T_world_object.transform()));
    }
    const LoopStats st = rt.stats();
    if (st.releases > 0 && st.settles > 0) break;
    std::this_thread::sleep_for(2ms);
  }
  stream.stop();
  std::this_thread::sleep_for(20ms);  // the last offered samples are taken
  rt.latest(pose);
  const LoopStats st = rt.stats();
  rt.stop();
  const auto ss = stream.stats();
  double lowest = 1e9;
  for (const auto& v : mesh_vertices) lowest = std::min(lowest, (pose.T_world_object.transform() * v.cast<double>()).z());
  std::printf("tracker: %llu reports (%llu lost, %llu rejected); loop (%s): %llu samples (%llu dropped), %llu checked, "
              "%llu blocked, jitter p99 %.1f us; worst published pose %+.2f mm beyond the wall; let go: %s, lowest "
              "vertex %+.2f mm above the floor\n",
              static_cast<unsigned long long>(ss.reports), static_cast<unsigned long long>(ss.lost),
              static_cast<unsigned long long>(ss.rejected()), st.scheduling.c_str(),
              static_cast<unsigned long long>(st.samples), static_cast<unsigned long long>(st.dropped),
              static_cast<unsigned long long>(st.checked), static_cast<unsigned long long>(st.blocked),
              st.jitter.p99_us, worst * 1e3, physics::to_string(st.last_settle), lowest * 1e3);
  EXPECT_EQ(st.samples + st.dropped, ss.reports) << "every report the driver accepted reaches the loop";
  EXPECT_EQ(st.dropped, 0u);
  EXPECT_LE(ss.lost, (*emulator)->counters().overflowed) << "every report lost was one the kernel's queue dropped";
  EXPECT_EQ(st.grabs, 1u);
  // Each held sample moved the lamp and was checked, but the one that grabbed it.
  EXPECT_LE(st.checked, held_reports.load());
  EXPECT_GE(st.checked + 1, held_reports.load()) << "the carry's samples were each checked";
  EXPECT_GE(held_reports.load(), 500u) << "the carry reached the loop";
  EXPECT_GT(st.blocked, 100u) << "the wall never stopped it";
  EXPECT_GE(held_reads, 1);  // how often depends on the machine (see tests/app/manipulation_test.cpp)
  EXPECT_LE(worst, kTolerance + kDepthSlack);
  EXPECT_EQ(st.last_settle, physics::SettleStop::resting) << physics::describe(st.last_settle);
  EXPECT_NEAR(lowest, 0.0, 0.002) << "it did not come to rest on the floor (z = 0)";
}

}  // namespace
}  // namespace arkiosk::control

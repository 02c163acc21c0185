// The paper's Fig. 6.1 on the `wall` scene: the lamp, grabbed by a scripted pointer and
// carried toward the wall, stops at the wall. The depth map is the wall scene's own,
// rendered from its registered models (llvmpipe); the truth it is checked against is the
// wall's front plane, taken from the scene's wall mesh, with every vertex's depth beyond
// it measured along the camera ray through the vertex, so the check does not read the
// depth map it tests. Both the bounding-box and the mesh-vertex point sets; the swept
// check against a one-sample jump that the end pose alone would let through; the paper's
// restore-the-previous-pose constraint; and the real-time loop doing it at 1 kHz on its
// own thread, then letting the lamp fall to the floor.
#include "arkiosk/app/manipulation.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "arkiosk/app/realtime_loop.hpp"
#include "wall_fixture.hpp"

long allocations();  // tests/physics/allocation_counter.cpp

namespace arkiosk::app {
namespace {

class WallCarry : public ::testing::TestWithParam<physics::PointSet::Kind> {};

TEST_P(WallCarry, TheLampCarriedTowardTheWallStopsAtTheWallAndNeverGoesBeyondIt) {
  const Wall& w = wall();
  ASSERT_NE(w.lamp, nullptr);
  ASSERT_GT(w.face_y, 1.0);
  auto points = point_set_of(w.lamp->mesh, GetParam());
  ASSERT_TRUE(points) << points.error().message;
  const auto mesh_vertices = vertices_of(w.lamp->mesh);
  const ManipulationSetup s = setup_for(w);
  auto m = Manipulator::create(*w.collider, *points, s, w.lamp->T_world_object);
  ASSERT_TRUE(m) << m.error().message;
  const auto script = carry_script(s, w.lamp->T_world_object);

  struct Seen {
    double worst_point = -1e9, worst_vertex = -1e9;
    int held = 0, blocked = 0, grabs = 0, releases = 0;
  } seen;
  const long allocated_before = allocations();
  for (const auto& sample : script) {
    const ManipulationStep step = m->update(sample);
    seen.held += step.held;
    seen.blocked += step.blocked;
    seen.grabs += step.grabbed;
    seen.releases += step.released;
    seen.worst_point = std::max(seen.worst_point, worst_beyond(w, points->points(), m->T_world_object()));
    seen.worst_vertex = std::max(seen.worst_vertex, worst_beyond(w, mesh_vertices, m->T_world_object()));
  }
  const long allocated = allocations() - allocated_before;
  const double moved = (m->T_world_object().translation() - w.lamp->T_world_object.translation()).norm();
  const double front = worst_beyond(w, points->points(), m->T_world_object());
  std::printf("%s (%zu points): moved %.3f m, %d of %d held samples blocked; at rest the nearest point is %+.2f mm "
              "from the wall (camera depth); worst ever: point %+.2f mm, mesh vertex %+.2f mm beyond; %ld allocations\n",
              physics::to_string(points->kind()), points->size(), moved, seen.blocked, seen.held, front * 1e3,
              seen.worst_point * 1e3, seen.worst_vertex * 1e3, allocated);
  EXPECT_EQ(seen.grabs, 1);
  EXPECT_EQ(seen.releases, 1);
  EXPECT_GT(seen.blocked, 100) << "the wall never stopped it";
  EXPECT_GT(moved, 0.3) << "it did not get to the wall";
  // It stopped at the wall: its nearest point within the tolerance beyond, and at most
  // 3 mm in front (the contact is bisected, not the previous pose kept).
  EXPECT_LE(front, kTolerance + kDepthSlack);
  EXPECT_GE(front, -0.003);
  // Never beyond the wall by more than the tolerance: its test points, and for the
  // bounding box every mesh vertex inside it too.
  EXPECT_LE(seen.worst_point, kTolerance + kDepthSlack);
  EXPECT_LE(seen.worst_vertex, kTolerance + kDepthSlack);
  EXPECT_EQ(allocated, 0) << "manipulation allocated in the real-time path";
}

INSTANTIATE_TEST_SUITE_P(PointSets, WallCarry,
                         ::testing::Values(physics::PointSet::Kind::bounding_box, physics::PointSet::Kind::vertices),
                         [](const ::testing::TestParamInfo<physics::PointSet::Kind>& p) {
                           return p.param == physics::PointSet::Kind::bounding_box ? "BoundingBox" : "MeshVertices";
                         });

// A jump in one sample from in front of the wall to behind it and out of the camera's
// view: the end pose alone is free (every point out of view), so only the swept check
// stops it at the wall.
TEST(WallCarry, TheSweptCheckStopsAOneSampleJumpThatWouldTunnelThroughTheWall) {
  const Wall& w = wall();
  auto points = point_set_of(w.lamp->mesh, physics::PointSet::Kind::vertices);
  ASSERT_TRUE(points);
  for (const bool restore : {false, true}) {
    SCOPED_TRACE(restore ? "restore the previous pose (the paper)" : "stop at the contact");
    ManipulationSetup s = setup_for(w);
    s.restore_previous = restore;
    auto m = Manipulator::create(*w.collider, *points, s, w.lamp->T_world_object);
    ASSERT_TRUE(m);
    const Vec3 grab = w.lamp->T_world_object * Vec3(0, 0, 0.8);
    m->update(sample_at(s, 0, grab, false));
    ASSERT_TRUE(m->update(sample_at(s, 1'000'000, grab, true)).grabbed);
    const Vec3 lifted = grab + Vec3(0, 0, 0.05);
    m->update(sample_at(s, 2'000'000, lifted, true));
    const Transform before = m->T_world_object();
    const Vec3 behind(3.6, w.face_y + 0.8, lifted.z());
    const Transform target = make_transform(Mat3(before.linear()), before.translation() + (behind - lifted));
    const auto alone = w.collider->test(*points, w.scene.T_world_camera.inverse() * target, s.collision);
    ASSERT_FALSE(alone.collides) << "the end pose collides by itself: this jump would not tunnel";
    EXPECT_EQ(alone.outside, points->size());
    const ManipulationStep step = m->update(sample_at(s, 3'000'000, behind, true));
    const double worst = worst_beyond(w, vertices_of(w.lamp->mesh), m->T_world_object());
    std::printf("jump of %.2f m in one sample: blocked %d after %u swept poses, got %.3f of the way; "
                "worst vertex %+.2f mm beyond the wall\n",
                (behind - lifted).norm(), step.blocked, step.swept, step.fraction, worst * 1e3);
    EXPECT_TRUE(step.blocked);
    EXPECT_GT(step.swept, 10u);
    EXPECT_LE(worst, kTolerance + kDepthSlack);
    if (restore) {
      EXPECT_TRUE(m->T_world_object().isApprox(before, 1e-12));
    } else {
      EXPECT_GT(step.fraction, 0.2);  // it moved on to the contact
      EXPECT_GE(worst, -0.003);
    }
  }
}

TEST(Manipulation, APressAwayFromTheObjectGrabsNothingAndBadSetupsAreRefused) {
  const Wall& w = wall();
  auto points = point_set_of(w.lamp->mesh, physics::PointSet::Kind::bounding_box);
  ASSERT_TRUE(points);
  const ManipulationSetup s = setup_for(w);
  auto m = Manipulator::create(*w.collider, *points, s, w.lamp->T_world_object);
  ASSERT_TRUE(m);
  const Vec3 far = w.lamp->T_world_object * Vec3(0.6, 0, 0.8);  // 42 cm off the lamp's box
  m->update(sample_at(s, 0, far, false));
  EXPECT_FALSE(m->update(sample_at(s, 1, far, true)).grabbed);
  EXPECT_FALSE(m->update(sample_at(s, 2, far + Vec3(0, 0.2, 0), true)).held);
  EXPECT_TRUE(m->T_world_object().isApprox(w.lamp->T_world_object));
  // A sample without a fix moves nothing, even while held.
  const Vec3 grab = w.lamp->T_world_object * Vec3(0, 0, 0.8);
  m->update(sample_at(s, 3, grab, false));
  EXPECT_TRUE(m->update(sample_at(s, 4, grab, true)).grabbed);
  PointerSample lost = sample_at(s, 5, grab + Vec3(0.2, 0, 0), true);
  lost.valid = false;
  EXPECT_TRUE(m->update(lost).held);
  EXPECT_TRUE(m->T_world_object().isApprox(w.lamp->T_world_object));

  ManipulationSetup bad = s;
  bad.collision.vote_fraction = 1.5;
  EXPECT_FALSE(Manipulator::create(*w.collider, *points, bad, w.lamp->T_world_object));
  bad = s;
  bad.grab_radius_m = -1;
  EXPECT_FALSE(Manipulator::create(*w.collider, *points, bad, w.lamp->T_world_object));
  bad = s;
  bad.tip_in_receiver.x() = NAN;
  EXPECT_FALSE(Manipulator::create(*w.collider, *points, bad, w.lamp->T_world_object));
}

// The same carry through the real-time loop: a producer thread offers the samples at
// 1 kHz as the tracker's listener would, the loop checks each on its own thread, and
// this thread reads the published poses as the render loop would. Let go, the lamp
// falls under gravity (world down, given in screen space) onto the floor.
TEST(RealtimeLoop, CarriesTheLampToTheWallAt1kHzThenLetsItFallToTheFloor) {
  const Wall& w = wall();
  auto points = point_set_of(w.lamp->mesh, physics::PointSet::Kind::vertices);
  ASSERT_TRUE(points);
  const ManipulationSetup s = setup_for(w);
  auto m = Manipulator::create(*w.collider, *points, s, w.lamp->T_world_object);
  ASSERT_TRUE(m);
  auto world = physics::DepthWorld::create(*w.collider, *points, s.collision);  // what the carry allowed
  ASSERT_TRUE(world);
  auto bounds = physics::bounds_of(vertices_of(w.lamp->mesh));
  ASSERT_TRUE(bounds);
  LoopOptions options;
  options.gravity.gravity_screen = w.scene.T_world_camera.linear().transpose() * Vec3(0, 0, -1);
  auto loop = RealtimeLoop::start(*m, &*world, {*bounds, centroid_of(w.lamp->mesh)}, w.scene.intrinsics, options);
  ASSERT_TRUE(loop) << loop.error().message;

  const auto script = carry_script(s, w.lamp->T_world_object);
  std::atomic<bool> done{false};
  std::thread producer([&] {
    auto next = std::chrono::steady_clock::now();
    for (const auto& sample : script) {
      (*loop)->offer(sample);
      next += std::chrono::milliseconds(1);
      std::this_thread::sleep_until(next);
    }
    done = true;
  });
  const auto mesh_vertices = vertices_of(w.lamp->mesh);
  double worst = -1e9;
  int reads = 0, held_reads = 0;
  ObjectPose pose;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    if ((*loop)->latest(pose)) {
      ++reads;
      held_reads += pose.held;
      worst = std::max(worst, worst_beyond(w, mesh_vertices, pose.T_world_object.transform()));
    }
    if (done && (*loop)->stats().settles > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  producer.join();
  (*loop)->latest(pose);
  const LoopStats st = (*loop)->stats();
  (*loop)->stop();
  double lowest = 1e9;
  for (const auto& v : mesh_vertices) lowest = std::min(lowest, (pose.T_world_object.transform() * v.cast<double>()).z());
  std::printf("real-time loop (%s): %llu ticks, %llu samples (%llu dropped), %llu checked, %llu blocked; jitter p50 "
              "%.1f us, p99 %.1f us, max %.1f us, %llu overruns; %d poses read (%d held), worst %+.2f mm beyond the "
              "wall; let go: %s after %llu steps, lowest vertex %+.2f mm above the floor\n",
              st.scheduling.c_str(), static_cast<unsigned long long>(st.ticks),
              static_cast<unsigned long long>(st.samples), static_cast<unsigned long long>(st.dropped),
              static_cast<unsigned long long>(st.checked), static_cast<unsigned long long>(st.blocked),
              st.jitter.p50_us, st.jitter.p99_us, st.jitter.max_us, static_cast<unsigned long long>(st.jitter.overruns),
              reads, held_reads, worst * 1e3, physics::to_string(st.last_settle),
              static_cast<unsigned long long>(st.settle_steps), lowest * 1e3);
  EXPECT_EQ(st.samples + st.dropped, script.size());
  EXPECT_EQ(st.dropped, 0u);
  EXPECT_EQ(st.grabs, 1u);
  EXPECT_EQ(st.releases, 1u);
  EXPECT_GT(st.blocked, 100u);
  EXPECT_GT(st.jitter.periods, 1000u);
  EXPECT_GT(held_reads, 10);
  EXPECT_LE(worst, kTolerance + kDepthSlack);
  EXPECT_EQ(st.last_settle, physics::SettleStop::resting) << physics::describe(st.last_settle);
  EXPECT_EQ(pose.settled, physics::SettleStop::resting);
  EXPECT_FALSE(pose.held);
  EXPECT_NEAR(lowest, 0.0, 0.002) << "it did not come to rest on the floor (z = 0)";
}

TEST(RealtimeLoop, TakesThePointerReceiverOfATrackerReportAndRefusesBadOptions) {
  tracker::PoseReport report;
  report.pointer_button = true;
  auto& pointer = report.receivers[static_cast<std::size_t>(tracker::Receiver::pointer)];
  pointer.valid = true;
  pointer.T_tracker_receiver = make_transform(rotation_from_rotvec(Vec3(0.1, -0.2, 0.3)), Vec3(0.4, 0.5, -0.6));
  report.receivers[static_cast<std::size_t>(tracker::Receiver::camera)].T_tracker_receiver =
      make_transform(Mat3::Identity(), Vec3(9, 9, 9));
  PointerSample s = pointer_sample_of(report, 42);
  EXPECT_EQ(s.t_ns, 42);
  EXPECT_TRUE(s.valid && s.button);
  EXPECT_TRUE(s.T_tracker_rcv.transform().isApprox(pointer.T_tracker_receiver, 1e-12));
  pointer.out_of_range = true;  // outside the working volume: not to be trusted
  EXPECT_FALSE(pointer_sample_of(report, 43).valid);

  const Wall& w = wall();
  auto points = point_set_of(w.lamp->mesh, physics::PointSet::Kind::bounding_box);
  ASSERT_TRUE(points);
  auto m = Manipulator::create(*w.collider, *points, setup_for(w), w.lamp->T_world_object);
  ASSERT_TRUE(m);
  const physics::Body body = physics::Body::of(points->bounds());
  auto no_world = RealtimeLoop::start(*m, nullptr, body, w.scene.intrinsics);
  ASSERT_FALSE(no_world);
  EXPECT_NE(no_world.error().message.find("needs a world"), std::string::npos);
  LoopOptions options;
  options.settle_on_release = false;
  options.queue_capacity = 0;
  EXPECT_FALSE(RealtimeLoop::start(*m, nullptr, body, w.scene.intrinsics, options));
}

}  // namespace
}  // namespace arkiosk::app

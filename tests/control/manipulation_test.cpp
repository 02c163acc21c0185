// The paper's Fig. 6.1 on the `wall` scene: the lamp, grabbed by a scripted pointer and
// carried toward the wall, stops at the wall. The depth map is the wall scene's own,
// rendered from its registered models (llvmpipe); the truth it is checked against is the
// wall's front plane, taken from the scene's wall mesh, with every vertex's depth beyond
// it measured along the camera ray through the vertex, so the check does not read the
// depth map it tests. Both the bounding-box and the mesh-vertex point sets; the swept
// check against a one-sample jump that the end pose alone would let through; the paper's
// restore-the-previous-pose constraint; and the real-time loop doing it at 1 kHz on its
// own thread, then letting the lamp fall to the floor.
#include "arkiosk/control/control.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "wall_fixture.hpp"

long allocations();  // tests/physics/allocation_counter.cpp

namespace arkiosk::control {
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
  const ManipulationStep step = m->update(lost);
  EXPECT_TRUE(step.held);
  EXPECT_FALSE(step.checked);
  EXPECT_TRUE(m->T_world_object().isApprox(w.lamp->T_world_object));
  // A press that comes on a sample without a fix grabs on the next one with a fix.
  m->update(sample_at(s, 6, grab, false));
  lost = sample_at(s, 7, grab, true);
  lost.valid = false;
  EXPECT_FALSE(m->update(lost).grabbed);
  EXPECT_TRUE(m->update(sample_at(s, 8, grab, true)).grabbed);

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

// A script through the real-time loop: a producer thread offers the samples at 1 kHz as
// the tracker's listener would, the loop checks each on its own thread, and this thread
// reads the published poses as the render loop would, until `finished` says so. Heap
// allocations are counted from just before the first sample to the end: none of the
// three threads may make any (the loop's tick, offer, latest).
struct LoopRun {
  LoopStats stats;
  ObjectPose last;
  double worst = -1e9;  // the published pose deepest beyond the wall
  int reads = 0, held_reads = 0;
  long allocations = 0;
  double lowest_m = 0;  // the last pose's lowest mesh vertex, world z
};

// With `pause_after`, the producer stops after that many samples until `resume(pose)`
// holds for a published pose, so a test of what happens between two samples does not
// depend on how the machine schedules the threads.
template <class Finished, class Resume>
LoopRun run_through_loop(const Wall& w, const std::vector<PointerSample>& script, Finished finished,
                         std::size_t pause_after, Resume resume) {
  LoopRun run;
  auto points = point_set_of(w.lamp->mesh, physics::PointSet::Kind::vertices);
  const ManipulationSetup s = setup_for(w);
  auto m = Manipulator::create(*w.collider, *points, s, w.lamp->T_world_object);
  auto world = physics::DepthWorld::create(*w.collider, *points, s.collision);  // what the carry allowed
  auto bounds = physics::bounds_of(vertices_of(w.lamp->mesh));
  if (!points || !m || !world || !bounds) {
    ADD_FAILURE() << "the lamp's set-up failed";
    return run;
  }
  LoopOptions options;
  options.gravity.gravity_screen = w.scene.T_world_camera.linear().transpose() * Vec3(0, 0, -1);
  options.queue_capacity = 8192;  // the whole script: a stalled (sanitized, loaded) machine drops nothing
  auto loop = RealtimeLoop::start(*m, &*world, {*bounds, centroid_of(w.lamp->mesh)}, options);
  if (!loop) {
    ADD_FAILURE() << loop.error().message;
    return run;
  }
  const auto mesh_vertices = vertices_of(w.lamp->mesh);
  std::atomic<bool> go{false}, done{false}, paused{false}, resumed{false};
  std::thread producer([&] {
    while (!go) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    auto next = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < script.size(); ++i) {
      if (i == pause_after) {
        paused = true;
        while (!resumed && !done) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        next = std::chrono::steady_clock::now();
      }
      (*loop)->offer(script[i]);
      next += std::chrono::milliseconds(1);
      std::this_thread::sleep_until(next);
    }
    done = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the loop thread's start-up (and its warning) is over
  const long before = allocations();
  go = true;
  ObjectPose pose;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    if ((*loop)->latest(pose)) {
      ++run.reads;
      run.held_reads += pose.held;
      run.worst = std::max(run.worst, worst_beyond(w, mesh_vertices, pose.T_world_object.transform()));
      if (paused && !resumed && pose.samples == pause_after && resume(pose)) resumed = true;
    }
    if (done && pose.samples == script.size() && finished(pose)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  run.allocations = allocations() - before;
  producer.join();
  (*loop)->latest(pose);
  run.last = pose;
  run.stats = (*loop)->stats();
  (*loop)->stop();
  run.lowest_m = 1e9;
  for (const auto& v : mesh_vertices)
    run.lowest_m = std::min(run.lowest_m, (pose.T_world_object.transform() * v.cast<double>()).z());
  const LoopStats& st = run.stats;
  std::printf("real-time loop (%s): %llu ticks, %llu samples (%llu dropped), %llu checked, %llu blocked, %llu grabs; "
              "jitter p50 %.1f us, p99 %.1f us, max %.1f us, %llu overruns; %d poses read (%d held), worst %+.2f mm "
              "beyond the wall; last fall: %s after %llu steps, lowest vertex %+.2f mm above the floor; %ld "
              "allocations\n",
              st.scheduling.c_str(), static_cast<unsigned long long>(st.ticks),
              static_cast<unsigned long long>(st.samples), static_cast<unsigned long long>(st.dropped),
              static_cast<unsigned long long>(st.checked), static_cast<unsigned long long>(st.blocked),
              static_cast<unsigned long long>(st.grabs), st.jitter.p50_us, st.jitter.p99_us, st.jitter.max_us,
              static_cast<unsigned long long>(st.jitter.overruns), run.reads, run.held_reads, run.worst * 1e3,
              physics::to_string(st.last_settle), static_cast<unsigned long long>(st.settle_steps),
              run.lowest_m * 1e3, run.allocations);
  return run;
}

// The carry of Fig. 6.1; let go, the lamp falls under gravity (the world's down, given
// in screen space) onto the floor.
TEST(RealtimeLoop, CarriesTheLampToTheWallAt1kHzThenLetsItFallToTheFloor) {
  const Wall& w = wall();
  const auto script = carry_script(setup_for(w), w.lamp->T_world_object);
  const LoopRun run = run_through_loop(
      w, script, [](const ObjectPose& p) { return p.settled != physics::SettleStop::running; }, script.size(),
      [](const ObjectPose&) { return true; });
  const LoopStats& st = run.stats;
  EXPECT_EQ(st.samples + st.dropped, script.size());
  EXPECT_EQ(st.dropped, 0u);
  EXPECT_EQ(st.grabs, 1u);
  EXPECT_EQ(st.releases, 1u);
  EXPECT_GE(st.checked, 2000u);
  EXPECT_GT(st.blocked, 100u);
  EXPECT_GT(st.jitter.periods, 0u) << "the loop measures its own period jitter";
  EXPECT_LE(st.jitter.periods, st.ticks);
  // The render side saw it held. How often depends on the machine: under ASan a blocked
  // sample of 2193 points costs milliseconds, the loop falls behind and takes the queue
  // in a few long ticks (one took 15 s in CI), publishing once per tick.
  EXPECT_GE(run.held_reads, 1);
  EXPECT_LE(run.worst, kTolerance + kDepthSlack);
  EXPECT_EQ(st.last_settle, physics::SettleStop::resting) << physics::describe(st.last_settle);
  EXPECT_EQ(st.settle_failures, 0u);
  EXPECT_EQ(run.last.settled, physics::SettleStop::resting);
  EXPECT_FALSE(run.last.held);
  EXPECT_NEAR(run.lowest_m, 0.0, 0.002) << "it did not come to rest on the floor (z = 0)";
  EXPECT_EQ(run.allocations, 0) << "the real-time path allocated";
}

// Lifted 40 cm and let go, the lamp falls; once it has fallen 5 cm the button is pressed
// again, and it is caught in mid-air and held there: the fall ends unfinished.
TEST(RealtimeLoop, AGrabDuringTheFallCatchesTheObject) {
  const Wall& w = wall();
  const ManipulationSetup s = setup_for(w);
  const Vec3 grab = w.lamp->T_world_object * Vec3(0, 0, 0.8);
  std::vector<PointerSample> script;
  const TimeNs ms = 1'000'000;
  for (int i = 0; i < 5; ++i) script.push_back(sample_at(s, i * ms, grab, false));
  for (int i = 0; i <= 100; ++i) script.push_back(sample_at(s, (5 + i) * ms, grab + Vec3(0, 0, 0.4 * i / 100.0), true));
  const Vec3 high = grab + Vec3(0, 0, 0.4);
  for (int i = 0; i < 10; ++i) script.push_back(sample_at(s, (106 + i) * ms, high, false));  // let go: it falls
  const std::size_t let_go = script.size();
  for (int i = 0; i < 100; ++i) script.push_back(sample_at(s, (116 + i) * ms, high, true));  // caught
  const double lifted_z = (w.lamp->T_world_object.translation() + Vec3(0, 0, 0.4)).z();
  const LoopRun run = run_through_loop(
      w, script, [](const ObjectPose& p) { return p.held && !p.settling; }, let_go,
      [lifted_z](const ObjectPose& p) { return p.settling && p.T_world_object.translation_m[2] < lifted_z - 0.05; });
  EXPECT_EQ(run.stats.grabs, 2u);
  EXPECT_EQ(run.stats.releases, 1u);
  EXPECT_EQ(run.stats.settles, 0u) << "the fall ended by itself instead of being caught";
  EXPECT_GT(run.stats.settle_steps, 0u) << "it never fell";
  EXPECT_TRUE(run.last.held);
  EXPECT_FALSE(run.last.settling);
  EXPECT_GT(run.lowest_m, 0.1) << "caught in mid-air, not on the floor";
  EXPECT_LT(run.lowest_m, 0.4 - 0.05 + 0.001) << "it fell at least 5 cm before the catch";
  EXPECT_EQ(run.allocations, 0);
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
  auto no_world = RealtimeLoop::start(*m, nullptr, body);
  ASSERT_FALSE(no_world);
  EXPECT_NE(no_world.error().message.find("needs a world"), std::string::npos);
  LoopOptions options;
  options.settle_on_release = false;
  options.queue_capacity = 0;
  EXPECT_FALSE(RealtimeLoop::start(*m, nullptr, body, options));
  // What a release would meet is checked at the start: a body with no size, or no gravity.
  auto world = physics::DepthWorld::create(*w.collider, *points, {});
  ASSERT_TRUE(world);
  physics::Body flat = body;
  flat.bounds.max = flat.bounds.min;
  auto bad_body = RealtimeLoop::start(*m, &*world, flat);
  ASSERT_FALSE(bad_body);
  EXPECT_NE(bad_body.error().message.find("body"), std::string::npos) << bad_body.error().message;
  LoopOptions no_gravity;
  no_gravity.gravity.gravity_screen = Vec3::Zero();
  EXPECT_FALSE(RealtimeLoop::start(*m, &*world, body, no_gravity));
}

}  // namespace
}  // namespace arkiosk::control

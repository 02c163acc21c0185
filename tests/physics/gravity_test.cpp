// Gravity settling (paper, 6.2) against analytic worlds at 1280x720: a table-like slab
// (a finite box; its top the plane y = 0.40 in the camera frame, gravity straight down
// the screen) and a wall facing the camera. Boxes dropped with tilts end resting on
// three contacts, their lowest points within 2 mm of the plane and a face within 2
// degrees of level; dropped beside the slab or out of view they stop with the reason.
#include "arkiosk/physics/gravity.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include <gtest/gtest.h>

#include "analytic_scene.hpp"

// Heap allocations so far (allocation_counter.cpp replaces operator new).
long allocations();

namespace arkiosk::physics {
namespace {

using test::deg;
using test::pose;

const ImageSize kSize{1280, 720};
constexpr double kTop = 0.40;  // the table top: y = 0.40 m below the camera's axis

// The principal point high on the sensor: the camera looks down on the table.
Intrinsics intrinsics() {
  Intrinsics k;
  k.fx = k.fy = 1000.0;
  k.cx = 639.5;
  k.cy = 120.0;
  return k;
}

// x in [-0.35, 0.35], y (down) in [0.40, 0.50], z in [0.9, 1.9].
test::Solid table() { return {pose(Vec3::Zero(), Vec3(0, 0.45, 1.4)), Vec3(0.35, 0.05, 0.5)}; }

const DepthCollider& table_collider() {
  static const DepthCollider c = *DepthCollider::create(intrinsics(), test::render(intrinsics(), kSize, {}, {table()}));
  return c;
}

const Vec3 kBoxSize(0.16, 0.08, 0.12);

struct Outcome {
  SettleResult r;
  double lowest_gap_mm;    // the lowest corner's height above the table top (negative: below)
  double worst_contact_mm; // the contact farthest from the plane
  double level_deg;        // the face nearest to level, its tilt
};

Outcome measure(const SettleResult& r, const Bounds& b, const Vec3& g) {
  Outcome o{r, 0, 0, 0};
  double lowest = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < 8; ++i) lowest = std::max(lowest, (r.T_camera_object * b.corner(i).cast<double>()).y());
  o.lowest_gap_mm = (kTop - lowest) * 1e3;
  for (int i = 0; i < r.contact_count; ++i)
    o.worst_contact_mm = std::max(o.worst_contact_mm, std::abs(r.contacts_camera[i].y() - kTop) * 1e3);
  double best = 0.0;
  for (int a = 0; a < 3; ++a) best = std::max(best, std::abs(r.T_camera_object.linear().col(a).dot(g)));
  o.level_deg = std::acos(std::min(1.0, best)) * 180.0 / M_PI;
  return o;
}

struct Drop {
  const char* name;
  Vec3 rotvec;
  Vec3 at;
};

class PhysicsTableDrop : public ::testing::TestWithParam<PointSet::Kind> {};

TEST_P(PhysicsTableDrop, TiltedBoxesComeToRestOnThreeContactsLevelOnTheTop) {
  const auto mesh = test::box_vertices(kBoxSize, 16);
  const PointSet set = GetParam() == PointSet::Kind::bounding_box ? *PointSet::bounding_box(mesh)
                                                                  : *PointSet::hierarchy(mesh);
  auto world = DepthWorld::create(table_collider(), set, {});
  ASSERT_TRUE(world) << world.error().message;
  const Body body = Body::of(set.bounds());
  const Vec3 g(0, 1, 0);
  const Drop drops[] = {
      {"10 deg about x, 25 about z", Vec3(deg(10), 0, 0), Vec3(0.05, 0.22, 1.35)},
      {"25 deg about x, 10 about z", Vec3(deg(25), 0, 0), Vec3(-0.08, 0.18, 1.30)},
      {"-25 about x, -10 about z", Vec3(deg(-25), 0, 0), Vec3(0.10, 0.20, 1.45)},
      {"level, turned 30 about y", Vec3(0, deg(30), 0), Vec3(0.0, 0.25, 1.40)},
      {"12 about z only", Vec3(0, 0, deg(12)), Vec3(-0.05, 0.24, 1.25)},
  };
  const double z_turns[] = {deg(25), deg(10), deg(-10), 0.0, 0.0};
  for (std::size_t i = 0; i < std::size(drops); ++i) {
    const Drop& d = drops[i];
    SCOPED_TRACE(d.name);
    const Transform start = make_transform(
        Mat3(rotation_from_rotvec(d.rotvec) * rotation_from_rotvec(Vec3(0, 0, z_turns[i]))), d.at);
    auto r = settle(*world, body, start, intrinsics());
    ASSERT_TRUE(r) << r.error().message;
    const Outcome o = measure(*r, set.bounds(), g);
    std::printf("%-12s %-28s %-8s contacts %d, steps %lld, queries %lld, releases %d, %.3f ms; lowest corner "
                "%+.2f mm above the top, contacts within %.2f mm, face %.2f deg off level\n",
                to_string(set.kind()), d.name, to_string(r->stop), r->contact_count,
                static_cast<long long>(r->steps), static_cast<long long>(r->queries), r->releases, r->seconds * 1e3,
                o.lowest_gap_mm, o.worst_contact_mm, o.level_deg);
    EXPECT_EQ(r->stop, SettleStop::resting) << describe(r->stop);
    EXPECT_EQ(r->contact_count, 3);
    EXPECT_TRUE(r->stable);
    EXPECT_LE(std::abs(o.lowest_gap_mm), 2.0);
    EXPECT_LE(o.worst_contact_mm, 2.0);
    EXPECT_LE(o.level_deg, 2.0);
    // It rests where it fell: on the top, not through it.
    EXPECT_FALSE(table_collider().test(set, r->T_camera_object, {}).collides);
  }
}

INSTANTIATE_TEST_SUITE_P(PointSets, PhysicsTableDrop,
                         ::testing::Values(PointSet::Kind::bounding_box, PointSet::Kind::hierarchy),
                         [](const ::testing::TestParamInfo<PointSet::Kind>& p) {
                           return p.param == PointSet::Kind::bounding_box ? "BoundingBox" : "Hierarchy";
                         });

TEST(PhysicsGravity, TheSettlerGoesThroughFallPivotAndHingeOneStepAtATime) {
  const auto mesh = test::box_vertices(kBoxSize, 4);
  const PointSet set = *PointSet::bounding_box(mesh);
  auto world = DepthWorld::create(table_collider(), set, {});
  ASSERT_TRUE(world);
  const Transform start = make_transform(Mat3(rotation_from_rotvec(Vec3(deg(10), 0, 0)) *
                                              rotation_from_rotvec(Vec3(0, 0, deg(25)))),
                                         Vec3(0.05, 0.22, 1.35));
  auto s = Settler::create(*world, Body::of(set.bounds()), start, intrinsics());
  ASSERT_TRUE(s) << s.error().message;
  bool seen[3] = {false, false, false};
  double lowest_before = 0;
  int fall_steps = 0;
  while (s->step()) {
    seen[static_cast<int>(s->phase())] = true;
    if (s->phase() == SettlePhase::fall) {
      ++fall_steps;
      // In the fall no corner moves more than one pixel per step.
      double y = -1;
      for (int i = 0; i < 8; ++i) y = std::max(y, (s->result().T_camera_object * set.bounds().corner(i).cast<double>()).y());
      if (fall_steps > 1) {
        EXPECT_LE((y - lowest_before) * 1000.0 / 1.3, 1.05);
      }
      lowest_before = y;
    }
  }
  EXPECT_TRUE(seen[0] && seen[1] && seen[2]);
  EXPECT_EQ(s->result().stop, SettleStop::resting);
  EXPECT_GT(fall_steps, 50);  // about 6 cm at 1 px steps (~1.3 mm each)
}

TEST(PhysicsGravity, TestsSweepsAndSettlingStepsAllocateNothing) {
  const auto mesh = test::box_vertices(kBoxSize, 16);
  const PointSet set = *PointSet::hierarchy(mesh);
  auto world = DepthWorld::create(table_collider(), set, {});
  ASSERT_TRUE(world);
  const Transform start = make_transform(Mat3(rotation_from_rotvec(Vec3(deg(10), 0, 0)) *
                                              rotation_from_rotvec(Vec3(0, 0, deg(25)))),
                                         Vec3(0.05, 0.22, 1.35));
  auto s = Settler::create(*world, Body::of(set.bounds()), start, intrinsics());
  ASSERT_TRUE(s);
  std::uint32_t buffer[64];
  const long before = allocations();
  const CollisionResult r = table_collider().test(set, start, {}, buffer);
  const SweepResult sw = sweep(table_collider(), set, start, pose(Vec3::Zero(), Vec3(0.05, 0.5, 1.35)), {});
  const ConstrainedMotion c =
      constrain_motion(table_collider(), set, start, pose(Vec3::Zero(), Vec3(0.05, 0.5, 1.35)), {});
  int steps = 0;
  while (s->step()) ++steps;
  const long during = allocations() - before;
  EXPECT_EQ(during, 0);
  const long check = allocations();  // the counter does count
  EXPECT_TRUE(PointSet::bounding_box(set.bounds()));
  EXPECT_GT(allocations(), check);
  EXPECT_FALSE(r.collides);
  EXPECT_TRUE(sw.collides);
  EXPECT_TRUE(c.blocked);
  EXPECT_EQ(s->result().stop, SettleStop::resting);
  EXPECT_GT(steps, 100);
}

TEST(PhysicsGravity, ScreenGravityGoesIntoCameraAndObjectFrames) {
  GravityOptions o;
  EXPECT_TRUE(gravity_in_camera(o).isApprox(Vec3(0, 1, 0)));
  o.gravity_screen = Vec3(0, 3, 0);
  EXPECT_TRUE(gravity_in_camera(o).isApprox(Vec3(0, 1, 0)));
  // A display turned 90 degrees against the camera: "down the screen" is the camera's -x.
  o.R_camera_screen = rotation_from_rotvec(Vec3(0, 0, deg(90)));
  EXPECT_TRUE(gravity_in_camera(o).isApprox(Vec3(-1, 0, 0), 1e-12));
  const Transform T = pose(Vec3(0, 0, deg(90)), Vec3(1, 2, 3));
  EXPECT_TRUE(gravity_in_object(Vec3(0, 1, 0), T).isApprox(Vec3(1, 0, 0), 1e-12));
  o = {};
  o.gravity_screen = Vec3::Zero();
  EXPECT_FALSE(check_options(o));
  o = {};
  o.step_px = 0;
  auto s = check_options(o);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("step_px"), std::string::npos);
}

TEST(PhysicsGravity, ArbitraryGravityPushesABoxFlatAgainstAWall) {
  // Gravity into the screen, a wall facing the camera at Z = 2: the box ends flat on it.
  const Intrinsics k = intrinsics();
  auto collider = DepthCollider::create(k, test::render(k, kSize, {test::Plane{Vec3(0, 0, 1), 2.0}}, {}));
  ASSERT_TRUE(collider);
  const auto mesh = test::box_vertices(kBoxSize, 16);
  const PointSet set = *PointSet::hierarchy(mesh);
  auto world = DepthWorld::create(*collider, set, {});
  ASSERT_TRUE(world);
  GravityOptions o;
  o.gravity_screen = Vec3(0, 0, 1);
  const Transform start = pose(Vec3(deg(12), deg(-20), deg(5)), Vec3(0.1, 0.3, 1.5));
  auto r = settle(*world, Body::of(set.bounds()), start, k, o);
  ASSERT_TRUE(r) << r.error().message;
  double far = 0, worst = 0;
  for (int i = 0; i < 8; ++i) far = std::max(far, (r->T_camera_object * set.bounds().corner(i).cast<double>()).z());
  for (int i = 0; i < r->contact_count; ++i) worst = std::max(worst, std::abs(r->contacts_camera[i].z() - 2.0));
  double best = 0;
  for (int a = 0; a < 3; ++a) best = std::max(best, std::abs(r->T_camera_object.linear().col(a).z()));
  const double flat = std::acos(std::min(1.0, best)) * 180 / M_PI;
  std::printf("into the screen onto a wall: %s, %d contacts, farthest corner %.2f mm from the wall, face %.2f deg off, "
              "%lld steps, %.3f ms\n",
              to_string(r->stop), r->contact_count, (2.0 - far) * 1e3, flat, static_cast<long long>(r->steps),
              r->seconds * 1e3);
  EXPECT_EQ(r->stop, SettleStop::resting);
  EXPECT_EQ(r->contact_count, 3);
  EXPECT_LE(std::abs(2.0 - far), 0.002);
  EXPECT_LE(worst, 0.002);
  EXPECT_LE(flat, 2.0);
}

TEST(PhysicsGravity, DroppedBesideTheTableOverNothingThereIsNoSupport) {
  const auto mesh = test::box_vertices(Vec3(0.06, 0.06, 0.06), 8);
  for (const PointSet& set : {*PointSet::bounding_box(mesh), *PointSet::hierarchy(mesh)}) {
    auto world = DepthWorld::create(table_collider(), set, {});
    ASSERT_TRUE(world);
    // Right of the table, and clear of it on the image (x/z > 0.35/0.9 everywhere).
    const Transform start = pose(Vec3(0, 0, 0), Vec3(0.55, 0.10, 1.2));
    auto r = settle(*world, Body::of(set.bounds()), start, intrinsics());
    ASSERT_TRUE(r);
    EXPECT_EQ(r->stop, SettleStop::no_support) << describe(r->stop);
    EXPECT_EQ(r->contact_count, 0);
    // It stops once its top passes the lowest data (the slab's underside, y = 0.50).
    const double top = (r->T_camera_object * set.bounds().corner(0).cast<double>()).y();
    EXPECT_GT(top, 0.50);
    EXPECT_LT(top, 0.50 + 0.003);
    std::printf("%-12s beside the table: %s (%s) after %lld steps, %.3f ms\n", to_string(set.kind()),
                to_string(r->stop), describe(r->stop), static_cast<long long>(r->steps), r->seconds * 1e3);
  }
}

TEST(PhysicsGravity, DroppedNearTheCameraItFallsOutOfView) {
  const auto mesh = test::box_vertices(Vec3(0.06, 0.06, 0.06), 8);
  const PointSet set = *PointSet::hierarchy(mesh);
  auto world = DepthWorld::create(table_collider(), set, {});
  ASSERT_TRUE(world);
  // 60 cm away, right of the table on the image: it leaves the bottom of the image
  // (y/z > 0.6) before it could pass the table's underside.
  const Transform start = pose(Vec3(0, 0, 0), Vec3(0.36, 0.10, 0.6));
  auto r = settle(*world, Body::of(set.bounds()), start, intrinsics());
  ASSERT_TRUE(r);
  EXPECT_EQ(r->stop, SettleStop::out_of_view) << describe(r->stop);
  const Vec3 top = r->T_camera_object * set.bounds().corner(0).cast<double>();
  EXPECT_GT(intrinsics().cy + intrinsics().fy * top.y() / top.z(), 719.0);
  std::printf("near the camera: %s (%s) after %lld steps\n", to_string(r->stop), describe(r->stop),
              static_cast<long long>(r->steps));
}

TEST(PhysicsGravity, OtherEndsAreNamed) {
  const auto mesh = test::box_vertices(kBoxSize, 4);
  const PointSet set = *PointSet::bounding_box(mesh);
  auto world = DepthWorld::create(table_collider(), set, {});
  ASSERT_TRUE(world);
  const Body body = Body::of(set.bounds());
  // Inside the slab from the start.
  auto inside = settle(*world, body, pose(Vec3::Zero(), Vec3(0, 0.44, 1.4)), intrinsics());
  ASSERT_TRUE(inside);
  EXPECT_EQ(inside->stop, SettleStop::starts_in_collision);
  // A step limit.
  GravityOptions o;
  o.max_steps = 5;
  auto limited = settle(*world, body, pose(Vec3::Zero(), Vec3(0, 0.2, 1.4)), intrinsics(), o);
  ASSERT_TRUE(limited);
  EXPECT_EQ(limited->stop, SettleStop::step_limit);
  EXPECT_EQ(limited->steps, 5);
  // A map without any data: nothing can hold it.
  auto empty = DepthCollider::create(intrinsics(), DepthMap{kSize, std::vector<float>(1280 * 720, 0.0f)});
  ASSERT_TRUE(empty);
  auto void_world = DepthWorld::create(*empty, set, {});
  auto none = settle(*void_world, body, pose(Vec3::Zero(), Vec3(0, 0.2, 1.4)), intrinsics());
  ASSERT_TRUE(none);
  EXPECT_EQ(none->stop, SettleStop::no_support);
  // Behind the camera: out of view at once.
  auto behind = settle(*world, body, pose(Vec3::Zero(), Vec3(0, 0.2, -1.0)), intrinsics());
  ASSERT_TRUE(behind);
  EXPECT_EQ(behind->stop, SettleStop::out_of_view);
  // Bad intrinsics are refused.
  Intrinsics bad = intrinsics();
  bad.fy = -1;
  EXPECT_FALSE(settle(*world, body, pose(Vec3::Zero(), Vec3(0, 0.2, 1.4)), bad));
}

}  // namespace
}  // namespace arkiosk::physics

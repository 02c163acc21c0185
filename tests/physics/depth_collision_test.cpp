// Depth-based collision (paper, 6.1) against analytic real worlds: an oblique wall, a
// thin board and holes without data, their depth maps computed here by ray
// intersection at 1280x720. Every expectation comes from the geometry: a point is behind
// the wall when its Z exceeds the wall's Z on its own ray, give or take the spread of the
// wall's depth over the pixel it lands on (the map holds the depth at pixel centres).
#include "arkiosk/physics/depth_collision.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "analytic_scene.hpp"

namespace arkiosk::physics {
namespace {

using test::deg;
using test::Plane;
using test::pose;

const ImageSize kSize{1280, 720};

Intrinsics intrinsics() {
  Intrinsics k;
  k.fx = k.fy = 1000.0;
  k.cx = 639.5;
  k.cy = 359.5;
  return k;
}

// A wall turned 30 degrees about the camera's y axis, through (0, 0, 2).
Plane wall() {
  const Vec3 n(std::sin(deg(30)), 0.0, std::cos(deg(30)));
  return {n, n.dot(Vec3(0, 0, 2))};
}

const Vec3 kBoxSize(0.20, 0.12, 0.16);

std::vector<Vec3f> box_mesh() { return test::box_vertices(kBoxSize, 12); }

// The pose `base` moved along the wall's normal until its points' largest signed
// distance to the wall is `beyond` (negative: a gap in front of it).
Transform against_wall(const Transform& base, const PointSet& set, double beyond) {
  double far = -std::numeric_limits<double>::infinity();
  for (const Vec3f& p : set.points()) far = std::max(far, wall().signed_distance(base * p.cast<double>()));
  Transform T = base;
  T.translation() += (beyond - far) * wall().n;
  return T;
}

// For each point: Z minus the wall's Z on its own ray, and the pixel spread there.
struct Truth {
  int surely_behind = 0;  // behind whichever pixel it lands on
  int maybe_behind = 0;   // behind for some depth within the pixel's spread
  double deepest = -std::numeric_limits<double>::infinity();
};
Truth truth(const Intrinsics& k, const PointSet& set, const Transform& T, double tolerance) {
  Truth t;
  for (const Vec3f& q : set.points()) {
    const Vec3 p = T * q.cast<double>();
    const double excess = p.z() - wall().z_along(p / p.z());
    const double spread = test::pixel_depth_spread(k, wall(), p);
    if (excess > tolerance + spread) ++t.surely_behind;
    if (excess > tolerance - spread) ++t.maybe_behind;
    t.deepest = std::max(t.deepest, excess);
  }
  return t;
}

class PhysicsWallCollision : public ::testing::Test {
 protected:
  void SetUp() override {
    auto c = DepthCollider::create(intrinsics(), test::render(intrinsics(), kSize, {wall()}, {}));
    ASSERT_TRUE(c) << c.error().message;
    collider_.emplace(std::move(*c));
    const auto mesh = box_mesh();
    bbox_.emplace(*PointSet::bounding_box(mesh));
    vertices_.emplace(*PointSet::vertices(mesh));
    tree_.emplace(*PointSet::hierarchy(mesh));
  }
  std::optional<DepthCollider> collider_;
  std::optional<PointSet> bbox_, vertices_, tree_;
  const Transform base_ = pose(Vec3(0.3, -0.5, 0.2), Vec3(0.05, -0.02, 1.5));
};

TEST_F(PhysicsWallCollision, ABoxMovedIntoTheWallCollidesAndJustInFrontIsFree) {
  DepthCollisionOptions o;
  o.tolerance_m = 0.005;
  for (const PointSet* set : {&*bbox_, &*vertices_, &*tree_}) {
    SCOPED_TRACE(to_string(set->kind()));
    const Transform into = against_wall(base_, *set, 0.03);
    const CollisionResult in = collider_->test(*set, into, o);
    const Truth t = truth(intrinsics(), *set, into, o.tolerance_m);
    EXPECT_TRUE(in.collides);
    EXPECT_EQ(in.tested, set->size());
    EXPECT_GE(static_cast<int>(in.behind), t.surely_behind);
    EXPECT_LE(static_cast<int>(in.behind), t.maybe_behind);
    EXPECT_GT(t.surely_behind, 0);
    if (set->kind() != PointSet::Kind::hierarchy) {
      EXPECT_NEAR(in.deepest_m, t.deepest, 0.001);
    }
    std::printf("%-12s 3 cm into the wall: %u of %u points behind (analytic %d..%d), deepest %.4f m (analytic %.4f)\n",
                to_string(set->kind()), in.behind, in.tested, t.surely_behind, t.maybe_behind, in.deepest_m, t.deepest);

    const Transform front = against_wall(base_, *set, -0.003);  // 3 mm in front
    const CollisionResult out = collider_->test(*set, front, o);
    EXPECT_FALSE(out.collides);
    EXPECT_EQ(out.behind, 0u);
    EXPECT_EQ(out.tested, set->size());
    // Without a tolerance, 3 mm through is a collision; with 1 cm of it, it is not.
    const Transform through = against_wall(base_, *set, 0.003);
    DepthCollisionOptions exact;
    EXPECT_TRUE(collider_->test(*set, through, exact).collides);
    DepthCollisionOptions loose;
    loose.tolerance_m = 0.01;
    EXPECT_FALSE(collider_->test(*set, through, loose).collides);
  }
}

TEST_F(PhysicsWallCollision, PixelsWithoutDataNeverCollide) {
  // Cut a hole into the wall's map under the box (half of it 0, half NaN) and push the
  // box 10 cm through the wall.
  const Transform deep = against_wall(base_, *vertices_, 0.10);
  DepthMap m = test::render(intrinsics(), kSize, {wall()}, {});
  int u0 = kSize.width, u1 = 0, v0 = kSize.height, v1 = 0;
  for (const Vec3f& q : vertices_->points()) {
    const Vec3 p = deep * q.cast<double>();
    const int u = static_cast<int>(std::lround(639.5 + 1000 * p.x() / p.z()));
    const int v = static_cast<int>(std::lround(359.5 + 1000 * p.y() / p.z()));
    u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
  }
  const int split = (u0 + u1) / 2;
  for (int v = v0 - 2; v <= v1 + 2; ++v)
    for (int u = u0 - 2; u <= u1 + 2; ++u)
      m.z_m[static_cast<std::size_t>(v) * kSize.width + u] = u < split ? 0.0f : std::numeric_limits<float>::quiet_NaN();
  ASSERT_TRUE(collider_->update(m));
  for (const PointSet* set : {&*bbox_, &*vertices_, &*tree_}) {
    SCOPED_TRACE(to_string(set->kind()));
    const CollisionResult r = collider_->test(*set, deep, {});
    EXPECT_FALSE(r.collides);
    EXPECT_EQ(r.tested, 0u);
    EXPECT_EQ(r.behind, 0u);
    EXPECT_EQ(r.no_data, set->size());
  }
  // Half over the hole: only the points over the wall's data are tested, and those
  // are behind it.
  Transform shifted = deep;
  shifted.translation().x() += 0.5 * (u1 - u0) / 1000.0 * deep.translation().z() + 0.02;
  const CollisionResult r = collider_->test(*vertices_, shifted, {});
  EXPECT_GT(r.no_data, 0u);
  EXPECT_GT(r.tested, 0u);
  EXPECT_EQ(r.no_data + r.tested + r.outside, vertices_->size());
  EXPECT_TRUE(r.collides);
  const CollisionResult rt = collider_->test(*tree_, shifted, {});
  EXPECT_EQ(rt.no_data, r.no_data);
  EXPECT_EQ(rt.behind, r.behind);
  std::printf("half over the hole: %u of %u vertices without data, %u tested, %u behind\n", r.no_data,
              static_cast<unsigned>(vertices_->size()), r.tested, r.behind);
}

TEST_F(PhysicsWallCollision, TheVoteDecides) {
  // The box straddling the wall: a share of its vertices lies behind it.
  DepthCollisionOptions o;
  const Transform straddle = against_wall(base_, *vertices_, 0.06);
  const Truth t = truth(intrinsics(), *vertices_, straddle, 0.0);
  const double n = static_cast<double>(vertices_->size());
  const double low = t.surely_behind / n, high = t.maybe_behind / n;
  ASSERT_GT(low, 0.2);
  ASSERT_LT(high, 0.8);
  for (const PointSet* set : {&*vertices_, &*tree_}) {
    const CollisionResult any = collider_->test(*set, straddle, o);
    EXPECT_TRUE(any.collides);
    EXPECT_GE(any.behind_fraction(), low);
    EXPECT_LE(any.behind_fraction(), high);
    o.vote_fraction = low - 0.1;
    EXPECT_TRUE(collider_->test(*set, straddle, o).collides);
    o.vote_fraction = high + 0.1;
    EXPECT_FALSE(collider_->test(*set, straddle, o).collides);
    o.vote_fraction = 0.0;
  }
  // A single vertex just through the wall collides with vote 0 (the paper), not with 0.2
  // (DepthLab).
  const Transform grazing = against_wall(base_, *bbox_, 0.004);
  const CollisionResult one = collider_->test(*bbox_, grazing, o);
  EXPECT_EQ(one.behind, 1u);
  EXPECT_TRUE(one.collides);
  o.vote_fraction = 0.2;
  EXPECT_FALSE(collider_->test(*bbox_, grazing, o).collides);
  std::printf("straddling: %.3f of the vertices behind (analytic %.3f..%.3f)\n",
              collider_->test(*vertices_, straddle, {}).behind_fraction(), low, high);
}

TEST_F(PhysicsWallCollision, TheHierarchyCountsWhatEveryVertexCountsAndSkipsTheFarOnes) {
  // A map with a hole, random poses in front of, across and behind the wall, some off
  // the image.
  DepthMap m = test::render(intrinsics(), kSize, {wall()}, {});
  for (int v = 300; v < 420; ++v)
    for (int u = 500; u < 700; ++u) m.z_m[static_cast<std::size_t>(v) * kSize.width + u] = 0.0f;
  ASSERT_TRUE(collider_->update(m));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), x(-1.2, 1.2), y(-0.6, 0.6), z(0.5, 2.6);
  DepthCollisionOptions o;
  o.tolerance_m = 0.002;
  std::uint64_t evaluated = 0, all = 0;
  int collided = 0;
  for (int i = 0; i < 400; ++i) {
    const Transform T = pose(Vec3(angle(rng), angle(rng), angle(rng)) * 0.5, Vec3(x(rng), y(rng), z(rng)));
    const CollisionResult a = collider_->test(*vertices_, T, o);
    const CollisionResult b = collider_->test(*tree_, T, o);
    ASSERT_EQ(a.collides, b.collides) << i;
    ASSERT_EQ(a.tested, b.tested) << i;
    ASSERT_EQ(a.behind, b.behind) << i;
    ASSERT_EQ(a.no_data, b.no_data) << i;
    ASSERT_EQ(a.outside, b.outside) << i;
    evaluated += b.evaluated;
    all += a.evaluated;
    collided += a.collides;
    // Without exact counts (what gravity uses, vote 0) the outcome is the same.
    DepthCollisionOptions quick = o;
    quick.exact_counts = false;
    const CollisionResult q = collider_->test(*tree_, T, quick);
    ASSERT_EQ(q.collides, a.collides) << i;
    ASSERT_EQ(q.behind, a.behind) << i;
    ASSERT_EQ(q.outside, a.outside) << i;
    ASSERT_EQ(q.tested + q.no_data, a.tested + a.no_data) << i;
    ASSERT_LE(q.evaluated, b.evaluated) << i;
    // With a near margin the deepest point is exact whenever it comes that close.
    DepthCollisionOptions near = o;
    near.near_margin_m = 0.05;
    const CollisionResult n = collider_->test(*tree_, T, near);
    if (a.deepest_m > o.tolerance_m - near.near_margin_m) {
      ASSERT_EQ(n.deepest_m, a.deepest_m) << i;
    }
  }
  EXPECT_LT(evaluated, all / 2);
  std::printf("hierarchy: same counts in 400 poses (%d colliding); %.1f %% of the vertices projected one by one\n",
              collided, 100.0 * static_cast<double>(evaluated) / static_cast<double>(all));
}

TEST_F(PhysicsWallCollision, PointsOutOfViewFollowThePolicy) {
  // In front of the wall, its left half off the image.
  Transform T = against_wall(base_, *vertices_, -0.05);
  T.translation().x() = -0.64 * T.translation().z();
  DepthCollisionOptions o;
  const CollisionResult free = collider_->test(*vertices_, T, o);
  EXPECT_GT(free.outside, 0u);
  EXPECT_LT(free.outside, vertices_->size());
  EXPECT_FALSE(free.collides);
  o.out_of_view = OutOfView::collides;
  const CollisionResult kept = collider_->test(*vertices_, T, o);
  EXPECT_TRUE(kept.collides);
  EXPECT_EQ(kept.behind, free.outside);
  EXPECT_EQ(collider_->test(*tree_, T, o).behind, kept.behind);
  // Behind the camera: outside too.
  const Transform behind = pose(Vec3::Zero(), Vec3(0, 0, -1));
  EXPECT_EQ(collider_->test(*tree_, behind, {}).outside, tree_->size());
}

TEST(PhysicsDepthCollision, ALensWithDistortionProjectsThroughTheFullModel) {
  Intrinsics k = intrinsics();
  k.distortion.k1 = -0.12;
  k.distortion.k2 = 0.03;
  auto camera = CameraModel::create(k, kSize);
  ASSERT_TRUE(camera);
  DepthMap m{kSize, std::vector<float>(static_cast<std::size_t>(kSize.width) * kSize.height)};
  for (int v = 0; v < kSize.height; ++v)
    for (int u = 0; u < kSize.width; ++u) {
      auto ray = camera->pixel_to_ray(Vec2(u, v));
      m.z_m[static_cast<std::size_t>(v) * kSize.width + u] = ray ? static_cast<float>(wall().z_along(*ray)) : 0.0f;
    }
  auto collider = DepthCollider::create(k, m);
  ASSERT_TRUE(collider) << collider.error().message;
  const auto mesh = box_mesh();
  const PointSet set = *PointSet::hierarchy(mesh);
  // Off the optical axis, where the distortion moves points by many pixels.
  const Transform base = pose(Vec3(0.1, 0.4, 0.0), Vec3(-0.45, -0.25, 1.2));
  const Transform front = against_wall(base, set, -0.01), into = against_wall(base, set, 0.01);
  EXPECT_FALSE(collider->test(set, front, {}).collides);
  const CollisionResult r = collider->test(set, into, {});
  EXPECT_TRUE(r.collides);
  EXPECT_EQ(r.evaluated, set.size());
}

TEST(PhysicsDepthCollision, BadInputsAreRefusedByName) {
  DepthMap m{kSize, std::vector<float>(10)};
  auto c = DepthCollider::create(intrinsics(), m);
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("1280x720"), std::string::npos) << c.error().message;
  Intrinsics bad = intrinsics();
  bad.fx = 0;
  EXPECT_FALSE(DepthCollider::create(bad, test::render(intrinsics(), {8, 8}, {wall()}, {})));
  DepthCollisionOptions o;
  o.tolerance_m = -0.1;
  EXPECT_FALSE(check_options(o));
  o = {};
  o.vote_fraction = 1.0;
  auto s = check_options(o);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("vote"), std::string::npos);
  EXPECT_FALSE(PointSet::vertices({}));
  const std::vector<Vec3f> nan{Vec3f(0, 0, 0), Vec3f(0, NAN, 0)};
  auto p = PointSet::hierarchy(nan);
  ASSERT_FALSE(p);
  EXPECT_NE(p.error().message.find("vertex 1"), std::string::npos);
  EXPECT_FALSE(PointSet::hierarchy(box_mesh(), 0));
  SweepOptions so;
  so.step_px = 0;
  EXPECT_FALSE(check_options(so));
}

TEST(PhysicsPointSets, DecimationKeepsTheExtremesAndTheHierarchyCoversEveryVertexOnce) {
  const auto mesh = box_mesh();
  const PointSet few = *PointSet::vertices(mesh, 64);
  EXPECT_EQ(few.size(), 64u);
  // Farthest-point sampling from the box's farthest vertex reaches all 8 corners.
  int corners = 0;
  for (const Vec3f& p : few.points())
    corners += (p.cwiseAbs() - (0.5 * kBoxSize).cast<float>()).cwiseAbs().maxCoeff() < 1e-6f;
  EXPECT_EQ(corners, 8);
  const PointSet tree = *PointSet::hierarchy(mesh, 16);
  std::vector<int> seen(mesh.size(), 0);
  for (const BoxNode& n : tree.nodes()) {
    for (std::uint32_t i = n.begin; i < n.end; ++i) {
      ASSERT_TRUE((tree.points()[i].array() >= n.min.array()).all() && (tree.points()[i].array() <= n.max.array()).all());
      if (n.leaf()) ++seen[static_cast<std::size_t>(tree.source_index()[i])];
    }
    if (n.leaf()) {
      EXPECT_LE(n.count(), 16u);
    }
  }
  for (int s : seen) ASSERT_EQ(s, 1);
  EXPECT_LT(tree.depth(), 60);
  EXPECT_EQ(PointSet::bounding_box(mesh)->size(), 8u);
}

// ---- motion ----------------------------------------------------------------------

// A 2 cm board seen end-on: x in [-0.01, 0.01], z in [0.8, 2.0], tall.
test::Solid board() { return {pose(Vec3::Zero(), Vec3(0, 0, 1.4)), Vec3(0.01, 0.5, 0.6)}; }

TEST(PhysicsSweptCollision, AFastMotionThroughAThinBoardIsCaughtWhereTheEndPoseTestMissesIt) {
  const Intrinsics k = intrinsics();
  auto collider = DepthCollider::create(k, test::render(k, kSize, {}, {board()}));
  ASSERT_TRUE(collider);
  const auto mesh = test::box_vertices(Vec3(0.06, 0.06, 0.06), 6);
  const PointSet bbox = *PointSet::bounding_box(mesh);
  const PointSet tree = *PointSet::hierarchy(mesh);
  // One tracker sample carries the cube from left of the board to right of it, turning.
  const Transform from = pose(Vec3(0, 0, 0), Vec3(-0.25, 0.0, 1.3));
  const Transform to = pose(Vec3(0, 0, deg(30)), Vec3(0.25, 0.02, 1.3));
  for (const PointSet* set : {&bbox, &tree}) {
    SCOPED_TRACE(to_string(set->kind()));
    EXPECT_FALSE(collider->test(*set, from, {}).collides);
    EXPECT_FALSE(collider->test(*set, to, {}).collides);  // the paper's end-pose test misses it
    const SweepResult s = sweep(*collider, *set, from, to, {});
    ASSERT_TRUE(s.collides);
    // Where it really enters: the first fraction at which a corner lies behind the
    // board on its own ray.
    double entry = 1.0;
    for (double f = 0.0; f <= 1.0; f += 1e-5) {
      const Transform T = interpolate(from, to, f);
      bool hit = false;
      for (int i = 0; i < 8 && !hit; ++i) {
        const Vec3 p = T * bbox.bounds().corner(i).cast<double>();
        const double zb = board().z_along(p / p.z());
        hit = zb > 0.0 && p.z() > zb;
      }
      if (hit) {
        entry = f;
        break;
      }
    }
    const double px = 1.0 / pixel_rate(k, bbox.bounds(), from, to, entry);  // one pixel, as a fraction
    EXPECT_GE(s.fraction, entry - 0.5 * px);
    EXPECT_LE(s.fraction, entry + 1.5 * px);
    std::printf("%-12s sweep: %u samples, first collision at %.4f (analytic entry %.4f, 1 px = %.4f)\n",
                to_string(set->kind()), s.samples, s.fraction, entry, px);
    // The constraint stops the cube at the board instead of letting it through.
    const ConstrainedMotion c = constrain_motion(*collider, *set, from, to, {});
    EXPECT_TRUE(c.blocked);
    EXPECT_LE(c.fraction, s.fraction);
    EXPECT_GE(c.fraction, entry - 1.5 * px);
    EXPECT_FALSE(collider->test(*set, c.T_camera_object, {}).collides);
    const ConstrainedMotion restore = constrain_motion(*collider, *set, from, to, {}, {}, {}, true);
    EXPECT_TRUE(restore.T_camera_object.isApprox(from));
  }
}

TEST(PhysicsBisection, StopsWithinTheToleranceAndOnePixelOfTheContact) {
  const Intrinsics k = intrinsics();
  auto collider = DepthCollider::create(k, test::render(k, kSize, {wall()}, {}));
  ASSERT_TRUE(collider);
  const auto mesh = box_mesh();
  for (double tolerance : {0.0, 0.01}) {
    for (const PointSet& set : {*PointSet::bounding_box(mesh), *PointSet::hierarchy(mesh)}) {
      SCOPED_TRACE(to_string(set.kind()));
      DepthCollisionOptions o;
      o.tolerance_m = tolerance;
      const Transform base = pose(Vec3(0.2, 0.3, -0.1), Vec3(0.1, 0.05, 1.4));
      const Transform from = against_wall(base, set, -0.05);
      const Transform to = against_wall(base * pose(Vec3(0, deg(15), 0), Vec3::Zero()), set, 0.05);
      auto c = bisect_to_contact(*collider, set, from, to, o);
      ASSERT_TRUE(c) << c.error().message;
      EXPECT_FALSE(collider->test(set, c->T_camera_object, o).collides);
      EXPECT_TRUE(collider->test(set, interpolate(from, to, c->colliding_fraction), o).collides);
      // The leading point: its Z beyond the wall's on its own ray, against the tolerance.
      double lead = -1.0, spread = 0.0;
      for (const Vec3f& q : set.points()) {
        const Vec3 p = c->T_camera_object * q.cast<double>();
        const double e = p.z() - wall().z_along(p / p.z());
        if (e > lead) lead = e, spread = test::pixel_depth_spread(k, wall(), p);
      }
      EXPECT_LE(lead, tolerance + spread + 1e-6);
      EXPECT_GE(lead, tolerance - 2.0 * spread - 1e-4);  // a whole pixel's depth and the resolution
      std::printf("%-12s tolerance %.3f: stopped %d iterations in at %.5f m beyond the wall on the ray "
                  "(1 px of wall depth = %.5f m)\n",
                  to_string(set.kind()), tolerance, c->iterations, lead, 2.0 * spread);
    }
  }
  // Ends the wrong way round are refused.
  const PointSet bbox = *PointSet::bounding_box(mesh);
  const Transform base = pose(Vec3::Zero(), Vec3(0, 0, 1.4));
  EXPECT_FALSE(bisect_to_contact(*collider, bbox, against_wall(base, bbox, 0.05), against_wall(base, bbox, 0.1), {}));
  EXPECT_FALSE(bisect_to_contact(*collider, bbox, against_wall(base, bbox, -0.1), against_wall(base, bbox, -0.05), {}));
}

// The world changed under a held object (a new depth map puts the wall through it): a
// motion deeper in stays put, and a motion out to a free pose is allowed, so the user
// can pull the object free.
TEST(PhysicsConstraint, AnObjectTheWorldMovedIntoMayLeaveButNotGoDeeper) {
  const Intrinsics k = intrinsics();
  auto collider = DepthCollider::create(k, test::render(k, kSize, {wall()}, {}));
  ASSERT_TRUE(collider);
  const PointSet set = *PointSet::bounding_box(box_mesh());
  const Transform base = pose(Vec3::Zero(), Vec3(0, 0, 1.4));
  const Transform inside = against_wall(base, set, 0.02);
  ASSERT_TRUE(collider->test(set, inside, {}).collides);
  const ConstrainedMotion deeper = constrain_motion(*collider, set, inside, against_wall(base, set, 0.05), {});
  EXPECT_TRUE(deeper.blocked);
  EXPECT_TRUE(deeper.T_camera_object.isApprox(inside));
  const Transform out = against_wall(base, set, -0.05);
  ASSERT_FALSE(collider->test(set, out, {}).collides);
  const ConstrainedMotion leave = constrain_motion(*collider, set, inside, out, {});
  EXPECT_FALSE(leave.blocked);
  EXPECT_TRUE(leave.T_camera_object.isApprox(out));
}

}  // namespace
}  // namespace arkiosk::physics

// Depth-based collision and gravity settling on analytic 1280x720 depth maps
// (tests/physics/analytic_scene.hpp), one thread, so rates are per core:
//   vertex_tests/bounding_box   the paper's 8 corners against an oblique wall, the box
//                               straddling it (every corner projected and compared)
//   vertex_tests/vertices       10 088 mesh vertices of the same box, each one tested
//   vertex_tests/hierarchy      the same vertices through the box hierarchy: the
//                               rate counts every vertex settled, tested one by one or
//                               by its box
//   settle/hierarchy_10k        a 10k-vertex box dropped 6 cm with a 10 + 25 degree tilt
//                               onto a table-like slab until it rests on 3 contacts
//   settle/bounding_box         the same drop with the 8 corners
//   collider_update             a new 1280x720 depth map: copy, pyramid, data bounds
// items_per_second is vertex tests per second. Goals (issue 7): >= 50 million vertex
// tests per second per core with the bounding-box and vertex sets; a 10k-vertex settle
// under 5 ms.
#include <benchmark/benchmark.h>

#include <cstdio>

#include "analytic_scene.hpp"
#include "arkiosk/physics/depth_collision.hpp"
#include "arkiosk/physics/gravity.hpp"

namespace arkiosk::physics {
namespace {

using test::deg;
using test::pose;

const ImageSize kSize{1280, 720};

Intrinsics wall_camera() {
  Intrinsics k;
  k.fx = k.fy = 1000.0;
  k.cx = 639.5;
  k.cy = 359.5;
  return k;
}

Intrinsics table_camera() {
  Intrinsics k = wall_camera();
  k.cy = 120.0;
  return k;
}

test::Plane wall() {
  const Vec3 n(std::sin(deg(30)), 0.0, std::cos(deg(30)));
  return {n, n.dot(Vec3(0, 0, 2))};
}

test::Solid table() { return {pose(Vec3::Zero(), Vec3(0, 0.45, 1.4)), Vec3(0.35, 0.05, 0.5)}; }

const std::vector<Vec3f>& mesh() {
  static const std::vector<Vec3f> m = test::box_vertices(Vec3(0.16, 0.08, 0.12), 41);  // 10 088 vertices
  return m;
}

const DepthCollider& wall_collider() {
  static const DepthCollider c = *DepthCollider::create(wall_camera(), test::render(wall_camera(), kSize, {wall()}, {}));
  return c;
}

const DepthCollider& table_collider() {
  static const DepthCollider c =
      *DepthCollider::create(table_camera(), test::render(table_camera(), kSize, {}, {table()}));
  return c;
}

// The box straddling the wall: its centre on the wall's plane.
Transform straddling() {
  Transform T = pose(Vec3(0.3, -0.5, 0.2), Vec3::Zero());
  T.translation() = wall().n * wall().offset;
  return T;
}

void run_tests(benchmark::State& state, const PointSet& set) {
  const DepthCollider& c = wall_collider();
  const Transform T = straddling();
  DepthCollisionOptions o;
  o.tolerance_m = 0.002;
  std::uint32_t behind = 0;
  for (auto _ : state) {
    const CollisionResult r = c.test(set, T, o);
    behind = r.behind;
    benchmark::DoNotOptimize(behind);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(set.size()));
  state.counters["points"] = static_cast<double>(set.size());
  state.counters["behind"] = behind;
  state.counters["evaluated"] = c.test(set, T, o).evaluated;
}

void BoundingBox(benchmark::State& state) {
  static const PointSet s = *PointSet::bounding_box(mesh());
  run_tests(state, s);
}
void Vertices(benchmark::State& state) {
  static const PointSet s = *PointSet::vertices(mesh());
  run_tests(state, s);
}
void Hierarchy(benchmark::State& state) {
  static const PointSet s = *PointSet::hierarchy(mesh());
  run_tests(state, s);
}

const Transform kDrop = make_transform(
    Mat3(rotation_from_rotvec(Vec3(deg(10), 0, 0)) * rotation_from_rotvec(Vec3(0, 0, deg(25)))),
    Vec3(0.05, 0.22, 1.35));

void run_settle(benchmark::State& state, const PointSet& set) {
  DepthWorld world = *DepthWorld::create(table_collider(), set, {});
  const Body body = Body::of(set.bounds());
  SettleResult last;
  for (auto _ : state) {
    last = *settle(world, body, kDrop, table_camera());
    benchmark::DoNotOptimize(last.T_camera_object);
  }
  state.counters["points"] = static_cast<double>(set.size());
  state.counters["resting"] = last.stop == SettleStop::resting ? 1 : 0;
  state.counters["contacts"] = last.contact_count;
  state.counters["steps"] = static_cast<double>(last.steps);
  state.counters["queries"] = static_cast<double>(last.queries);
}

void SettleHierarchy(benchmark::State& state) {
  static const PointSet s = *PointSet::hierarchy(mesh());
  run_settle(state, s);
}
void SettleBoundingBox(benchmark::State& state) {
  static const PointSet s = *PointSet::bounding_box(mesh());
  run_settle(state, s);
}

void ColliderUpdate(benchmark::State& state) {
  static const DepthMap m = test::render(table_camera(), kSize, {}, {table()});
  DepthCollider c = *DepthCollider::create(table_camera(), m);
  for (auto _ : state) {
    auto ok = c.update(m);
    benchmark::DoNotOptimize(ok);
  }
}

BENCHMARK(BoundingBox)->Name("vertex_tests/bounding_box");
BENCHMARK(Vertices)->Name("vertex_tests/vertices");
BENCHMARK(Hierarchy)->Name("vertex_tests/hierarchy");
BENCHMARK(SettleHierarchy)->Name("settle/hierarchy_10k");
BENCHMARK(SettleBoundingBox)->Name("settle/bounding_box");
BENCHMARK(ColliderUpdate)->Name("collider_update");

}  // namespace
}  // namespace arkiosk::physics

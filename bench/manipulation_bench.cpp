// One pointer sample of manipulation (host/app/manipulation.hpp) on the paper's `wall`
// scene (Fig. 6.1), its depth map rendered from the registered models at 1280x720: the
// lamp held by the pointer and moved 1 mm (a carry at 1 m/s sampled at 1 kHz).
//   <set>_free/arkiosk      a free motion: the swept check from the previous pose
//   <set>_free/baseline     the paper's check: one test of the new pose alone
//   <set>_blocked/arkiosk   pressed 1 mm into the wall: the sweep finds the contact and
//                           bisects the motion to it
//   <set>_blocked/baseline  one test of the wanted pose alone
// for <set> = bbox (8 corners), vertices (2193) and hierarchy. The real-time loop's
// budget is its 1 ms period; the ratio says what the swept check and the bisection cost
// over the paper's single test.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>

#include "arkiosk/control/control.hpp"

namespace arkiosk::control {
namespace {

struct Wall {
  render::Scene scene;
  std::unique_ptr<physics::DepthCollider> collider;
  const render::SceneObject* lamp = nullptr;
};

const Wall& wall() {
  static const Wall w = [] {
    Wall out;
    auto scene = render::load_named_scene(ARKIOSK_BENCH_SCENES "/wall.json");
    if (!scene) {
      std::fprintf(stderr, "%s\n", scene.error().message.c_str());
      std::exit(1);
    }
    out.scene = std::move(*scene);
    auto depth = scene_depth_map(out.scene, std::nullopt);
    if (!depth) {
      std::fprintf(stderr, "%s\n", depth.error().message.c_str());
      std::exit(1);
    }
    out.collider = std::make_unique<physics::DepthCollider>(*physics::DepthCollider::create(out.scene.intrinsics, *depth));
    out.lamp = *find_virtual(out.scene, "lamp");
    return out;
  }();
  return w;
}

// The pointer's receiver is the tip itself (no offset) and the tracker sits at the
// world's origin, so a sample is the tip's pose in the world.
PointerSample at(const Vec3& tip, bool button = true) {
  return pointer_sample(0, true, button, make_transform(Mat3::Identity(), tip));
}

struct Held {
  std::unique_ptr<physics::PointSet> points;
  std::optional<Manipulator> m;  // holds a reference to *points
  Vec3 tip;
};

// The lamp grabbed by its pole and lifted 5 cm; with `at_wall`, pushed to the wall.
Held held(physics::PointSet::Kind kind, bool at_wall) {
  const Wall& w = wall();
  ManipulationSetup s;
  s.T_world_camera = w.scene.T_world_camera;
  s.collision.tolerance_m = 0.002;
  Held h;
  h.points = std::make_unique<physics::PointSet>(*point_set_of(w.lamp->mesh, kind));
  h.m.emplace(*Manipulator::create(*w.collider, *h.points, s, w.lamp->T_world_object));
  h.tip = w.lamp->T_world_object * Vec3(0, 0, 0.8);
  h.m->update(at(h.tip, false));
  h.m->update(at(h.tip));
  h.tip += Vec3(0, 0, 0.05);
  h.m->update(at(h.tip));
  if (at_wall) {
    h.tip += Vec3(0, 1.0, 0);  // far into the wall: it stops at the contact
    h.m->update(at(h.tip));
  }
  return h;
}

void Free(benchmark::State& state, physics::PointSet::Kind kind, bool baseline) {
  Held h = held(kind, false);
  const Vec3 a = h.tip, b = h.tip + Vec3(0, 0.001, 0);
  const Transform T_camera_world = wall().scene.T_world_camera.inverse();
  bool flip = false;
  for (auto _ : state) {
    flip = !flip;
    if (baseline) {
      const Transform T = T_camera_world * (Eigen::Translation3d(flip ? Vec3(b - a) : Vec3::Zero()) * h.m->T_world_object());
      benchmark::DoNotOptimize(h.m->collider().test(*h.points, T, h.m->setup().collision));
    } else {
      benchmark::DoNotOptimize(h.m->update(at(flip ? b : a)));
    }
  }
  if (!baseline && h.m->T_world_object().translation().isApprox(wall().lamp->T_world_object.translation()))
    state.SkipWithError("the lamp did not move");
}

void Blocked(benchmark::State& state, physics::PointSet::Kind kind, bool baseline) {
  Held h = held(kind, true);
  const Transform rest = h.m->T_world_object();
  const Transform T_camera_world = wall().scene.T_world_camera.inverse();
  const Transform wanted = T_camera_world * (Eigen::Translation3d(Vec3(0, 0.001, 0)) * rest);
  for (auto _ : state) {
    if (baseline) {
      benchmark::DoNotOptimize(h.m->collider().test(*h.points, wanted, h.m->setup().collision));
    } else {
      const ManipulationStep step = h.m->update(at(h.tip));
      benchmark::DoNotOptimize(step);
      if (!step.blocked) state.SkipWithError("the wall did not block it");
    }
  }
}

using K = physics::PointSet::Kind;
BENCHMARK_CAPTURE(Free, bbox, K::bounding_box, false)->Name("bbox_free/arkiosk");
BENCHMARK_CAPTURE(Free, bbox, K::bounding_box, true)->Name("bbox_free/baseline");
BENCHMARK_CAPTURE(Blocked, bbox, K::bounding_box, false)->Name("bbox_blocked/arkiosk");
BENCHMARK_CAPTURE(Blocked, bbox, K::bounding_box, true)->Name("bbox_blocked/baseline");
BENCHMARK_CAPTURE(Free, vertices, K::vertices, false)->Name("vertices_free/arkiosk");
BENCHMARK_CAPTURE(Free, vertices, K::vertices, true)->Name("vertices_free/baseline");
BENCHMARK_CAPTURE(Blocked, vertices, K::vertices, false)->Name("vertices_blocked/arkiosk");
BENCHMARK_CAPTURE(Blocked, vertices, K::vertices, true)->Name("vertices_blocked/baseline");
BENCHMARK_CAPTURE(Free, hierarchy, K::hierarchy, false)->Name("hierarchy_free/arkiosk");
BENCHMARK_CAPTURE(Free, hierarchy, K::hierarchy, true)->Name("hierarchy_free/baseline");
BENCHMARK_CAPTURE(Blocked, hierarchy, K::hierarchy, false)->Name("hierarchy_blocked/arkiosk");
BENCHMARK_CAPTURE(Blocked, hierarchy, K::hierarchy, true)->Name("hierarchy_blocked/baseline");

}  // namespace
}  // namespace arkiosk::control

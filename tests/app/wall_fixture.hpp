#pragma once
// The paper's Fig. 6.1 scene for the manipulation tests (tests/app, tests/hil): the
// `wall` scene with its depth map rendered from the registered models (llvmpipe), the
// truth it is checked against (the wall's front plane from the scene's wall mesh, and a
// point's depth beyond it along the camera ray through it, so the checks never read the
// depth map under test), and the scripted pointer that carries the lamp to the wall.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "arkiosk/app/manipulation.hpp"
#include "arkiosk/app/scene_physics.hpp"

namespace arkiosk::app {

constexpr double kTolerance = 0.002;     // the collision tolerance, metres of camera Z
constexpr double kDepthSlack = 0.0005;   // the rendered depth map's own error (24-bit depth, a pixel's slope)

struct Wall {
  render::Scene scene;
  DepthMap depth;
  std::unique_ptr<physics::DepthCollider> collider;
  double face_y = 0.0;                  // the wall's front plane, world y
  double x_min = 0, x_max = 0, z_min = 0, z_max = 0;  // its extent on that plane
  const render::SceneObject* lamp = nullptr;
};

// The scene cannot be had: every test here needs it, so stop with the reason.
[[noreturn]] inline void die(const std::string& why) {
  std::fprintf(stderr, "the wall scene: %s\n", why.c_str());
  std::abort();
}

inline const Wall& wall() {
  static const Wall w = [] {
    Wall out;
    auto scene = render::load_named_scene(ARKIOSK_TEST_SCENES "/wall.json");
    if (!scene) die(scene.error().message);
    out.scene = std::move(*scene);
    auto depth = scene_depth_map(out.scene, std::nullopt);
    if (!depth) die(depth.error().message);
    out.depth = std::move(*depth);
    auto collider = physics::DepthCollider::create(out.scene.intrinsics, out.depth);
    if (!collider) die(collider.error().message);
    out.collider = std::make_unique<physics::DepthCollider>(std::move(*collider));
    for (const auto& o : out.scene.real) {
      if (o.name != "wall") continue;
      out.face_y = 1e9;
      out.x_min = out.z_min = 1e9;
      out.x_max = out.z_max = -1e9;
      for (const auto& p : o.mesh.positions) {
        const Vec3 v = o.T_world_object * p.cast<double>();
        out.face_y = std::min(out.face_y, v.y());
        out.x_min = std::min(out.x_min, v.x());
        out.x_max = std::max(out.x_max, v.x());
        out.z_min = std::min(out.z_min, v.z());
        out.z_max = std::max(out.z_max, v.z());
      }
    }
    auto lamp = find_virtual(out.scene, "lamp");
    if (!lamp) die(lamp.error().message);
    out.lamp = *lamp;
    return out;
  }();
  return w;
}

// How far a world point lies beyond the wall's front face, as camera depth: positive
// when the camera ray through it crosses the face first (Z_point - Z_face on that ray),
// negative (in front) otherwise.
inline double beyond_wall(const Wall& w, const Vec3& p_world) {
  const Vec3 c = w.scene.T_world_camera.translation();
  const double z = (w.scene.T_world_camera.inverse() * p_world).z();
  if (!(p_world.y() > c.y())) return -1.0;
  const double s = (w.face_y - c.y()) / (p_world.y() - c.y());  // the face's crossing along the ray
  const Vec3 hit = c + s * (p_world - c);
  if (hit.x() < w.x_min || hit.x() > w.x_max || hit.z() < w.z_min || hit.z() > w.z_max) return -1.0;
  return z * (1.0 - s);
}

// The lamp's mesh vertex (or test point) deepest beyond the wall.
inline double worst_beyond(const Wall& w, std::span<const physics::Vec3f> points, const Transform& T_world_object) {
  double worst = -1e9;
  for (const auto& p : points) worst = std::max(worst, beyond_wall(w, T_world_object * p.cast<double>()));
  return worst;
}

// The scripted pointer: the tip's path in the world, held by a receiver turned 30 degrees
// about x, its calibrated tip 12 cm along the receiver's z.
inline const Vec3 kTip(0.0, 0.0, 0.12);

inline ManipulationSetup setup_for(const Wall& w) {
  ManipulationSetup s;
  s.tip_in_receiver = kTip;
  s.T_world_tracker = w.scene.rig ? w.scene.rig->T_world_tracker : Transform::Identity();
  s.T_world_camera = w.scene.T_world_camera;
  s.collision.tolerance_m = kTolerance;
  return s;
}

// The receiver's pose that puts the tip at tip_world (tracker frame).
inline Transform receiver_for(const ManipulationSetup& s, const Vec3& tip_world) {
  const Mat3 R = rotation_from_rotvec(Vec3(30.0 * M_PI / 180.0, 0, 0));
  return s.T_world_tracker.inverse() * make_transform(R, tip_world - R * s.tip_in_receiver);
}

// The carry as a function of time from its start: grab the lamp by its pole, lift it
// 5 cm in 0.2 s, carry it 1 m toward (and, if nothing stopped it, through) the wall in
// 2 s, then let go.
struct CarryAt {
  Vec3 tip;
  bool button;
};
inline CarryAt carry_at(const Transform& T_world_lamp, double t_s) {
  const Vec3 grab = T_world_lamp * Vec3(0, 0, 0.8);
  if (t_s < 0.005) return {grab, false};
  if (t_s < 0.010) return {grab, true};
  if (t_s < 0.210) return {grab + Vec3(0, 0, 0.05 * (t_s - 0.010) / 0.2), true};
  const Vec3 lifted = grab + Vec3(0, 0, 0.05);
  if (t_s < 2.2105) return {lifted + Vec3(0, std::min(1.0, (t_s - 0.210) / 2.0), 0), true};
  return {lifted + Vec3(0, 1.0, 0), false};
}

inline PointerSample sample_at(const ManipulationSetup& s, TimeNs t, const Vec3& tip_world, bool button) {
  return pointer_sample(t, true, button, receiver_for(s, tip_world));
}

// The carry sampled once a millisecond.
inline std::vector<PointerSample> carry_script(const ManipulationSetup& s, const Transform& T_world_lamp) {
  std::vector<PointerSample> out;
  for (int i = 0; i < 2212; ++i) {
    const CarryAt c = carry_at(T_world_lamp, i * 1e-3);
    out.push_back(sample_at(s, TimeNs(i) * 1'000'000, c.tip, c.button));
  }
  return out;
}

}  // namespace arkiosk::app

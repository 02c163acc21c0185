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

#include "arkiosk/control/control.hpp"

namespace arkiosk::control {

constexpr double kTolerance = 0.002;     // the collision tolerance, metres of camera Z
constexpr double kDepthSlack = 0.0005;   // the rendered depth map's own error (24-bit depth, a pixel's slope)

struct Wall {
  render::Scene scene;
  DepthMap depth;
  std::unique_ptr<physics::DepthCollider> collider;
  double face_y = 0.0;                  // the wall's front plane, world y
  double x_min = 0, x_max = 0, z_min = 0, z_max = 0;  // its extent on that plane
  const render::SceneObject* lamp = nullptr;
  // The camera's centre and its depth axis in the world, as plain numbers worked out
  // once (see worst_beyond).
  double centre[3] = {0, 0, 0};
  double z_axis[3] = {0, 0, 1};  // Z_camera(p) = z_axis . (p - centre)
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
    for (int i = 0; i < 3; ++i) {
      out.centre[i] = out.scene.T_world_camera.translation()[i];
      out.z_axis[i] = out.scene.T_world_camera.linear()(i, 2);
    }
    return out;
  }();
  return w;
}

// How far a world point lies beyond the wall's front face, as camera depth: positive
// when the camera ray through it crosses the face first (Z_point - Z_face on that ray),
// negative (in front) otherwise.
//
// Plain arithmetic, not Eigen expressions: the tests check every mesh vertex of every
// pose (2193 vertices, 2212 poses in the carry), and an unoptimised sanitizer build pays
// a function call per Eigen coefficient. There, inverting the camera's pose per vertex
// was 96 % of the test's time (175 s under ASan, against 0.8 s for the code under test).
inline double beyond_wall(const Wall& w, double x, double y, double z) {
  const double* c = w.centre;
  if (!(y > c[1])) return -1.0;
  const double depth = w.z_axis[0] * (x - c[0]) + w.z_axis[1] * (y - c[1]) + w.z_axis[2] * (z - c[2]);
  const double s = (w.face_y - c[1]) / (y - c[1]);  // the face's crossing along the ray
  const double hit_x = c[0] + s * (x - c[0]), hit_z = c[2] + s * (z - c[2]);
  if (hit_x < w.x_min || hit_x > w.x_max || hit_z < w.z_min || hit_z > w.z_max) return -1.0;
  return depth * (1.0 - s);
}
inline double beyond_wall(const Wall& w, const Vec3& p_world) {
  return beyond_wall(w, p_world.x(), p_world.y(), p_world.z());
}

// The lamp's mesh vertex (or test point) deepest beyond the wall.
inline double worst_beyond(const Wall& w, std::span<const physics::Vec3f> points, const Transform& T_world_object) {
  double R[3][3], t[3];
  for (int i = 0; i < 3; ++i) {
    t[i] = T_world_object.translation()[i];
    for (int j = 0; j < 3; ++j) R[i][j] = T_world_object.linear()(i, j);
  }
  double worst = -1e9;
  for (const auto& p : points) {
    const float* v = p.data();
    double q[3];
    for (int i = 0; i < 3; ++i) q[i] = R[i][0] * v[0] + R[i][1] * v[1] + R[i][2] * v[2] + t[i];
    worst = std::max(worst, beyond_wall(w, q[0], q[1], q[2]));
  }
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

}  // namespace arkiosk::control

#include "arkiosk/control/control.hpp"

#include <cmath>

namespace arkiosk::control {

PackedPose PackedPose::of(const Transform& T) {
  const Quat q(T.linear());
  PackedPose p;
  p.quaternion_wxyz[0] = q.w();
  p.quaternion_wxyz[1] = q.x();
  p.quaternion_wxyz[2] = q.y();
  p.quaternion_wxyz[3] = q.z();
  for (int i = 0; i < 3; ++i) p.translation_m[i] = T.translation()[i];
  return p;
}

Transform PackedPose::transform() const {
  const Quat q(quaternion_wxyz[0], quaternion_wxyz[1], quaternion_wxyz[2], quaternion_wxyz[3]);
  return make_transform(q.normalized(), Vec3(translation_m[0], translation_m[1], translation_m[2]));
}

PointerSample pointer_sample(TimeNs t_ns, bool valid, bool button, const Transform& T) {
  return {t_ns, valid, button, PackedPose::of(T)};
}

Result<Manipulator> Manipulator::create(const physics::DepthCollider& collider, const physics::PointSet& points,
                                        const ManipulationSetup& setup, const Transform& T_world_object) {
  if (auto ok = physics::check_options(setup.collision); !ok) return tl::unexpected(ok.error());
  if (auto ok = physics::check_options(setup.sweep); !ok) return tl::unexpected(ok.error());
  if (!setup.tip_in_receiver.allFinite()) return fail(Errc::invalid_argument, "manipulation: the tip offset is not finite");
  for (const Transform* t : {&setup.T_world_tracker, &setup.T_world_camera, &T_world_object}) {
    if (!t->matrix().allFinite() || !is_rotation(t->linear(), 1e-6))
      return fail(Errc::invalid_argument, "manipulation: a pose is not finite or not a rotation");
  }
  if (!(setup.grab_radius_m >= 0.0) || !std::isfinite(setup.grab_radius_m))
    return fail(Errc::invalid_argument, "manipulation: the grab radius must be finite and >= 0");
  if (points.size() == 0) return fail(Errc::invalid_argument, "manipulation: the object has no test points");
  return Manipulator(collider, points, setup, T_world_object);
}

Manipulator::Manipulator(const physics::DepthCollider& c, const physics::PointSet& p, const ManipulationSetup& s,
                         const Transform& T)
    : collider_(&c), points_(&p), setup_(s), T_camera_world_(s.T_world_camera.inverse()), T_world_object_(T) {}

void Manipulator::place(const Transform& T_world_object) {
  T_world_object_ = T_world_object;
  held_ = false;
}

ManipulationStep Manipulator::update(const PointerSample& sample) {
  ManipulationStep out;
  if (!sample.button && held_) {
    held_ = false;
    out.released = true;
  }
  if (!sample.valid) {  // no fix: the object stays where it is, held or not; a press waits for a fix
    if (!sample.button) button_ = false;
    out.held = held_;
    return out;
  }
  const bool pressed = sample.button && !button_;
  button_ = sample.button;
  const Transform T_world_tip =
      setup_.T_world_tracker * sample.T_tracker_rcv.transform() * Eigen::Translation3d(setup_.tip_in_receiver);
  tip_world_ = T_world_tip.translation();
  has_tip_ = true;
  if (pressed) {
    const physics::Bounds& b = points_->bounds();
    const Vec3 p = T_world_object_.inverse() * tip_world_;
    const Vec3 outside = (b.min.cast<double>() - p).cwiseMax(p - b.max.cast<double>()).cwiseMax(0.0);
    if (outside.norm() <= setup_.grab_radius_m) {
      held_ = true;
      out.grabbed = true;
      T_tip_object_ = T_world_tip.inverse() * T_world_object_;
    }
  }
  out.held = held_;
  if (!held_ || out.grabbed) return out;
  const Transform wanted = T_camera_world_ * T_world_tip * T_tip_object_;
  const Transform previous = T_camera_world_ * T_world_object_;
  const auto m = physics::constrain_motion(*collider_, *points_, previous, wanted, setup_.collision, setup_.sweep,
                                           setup_.contact, setup_.restore_previous);
  T_world_object_ = setup_.T_world_camera * m.T_camera_object;
  out.checked = true;
  out.blocked = m.blocked;
  out.fraction = m.fraction;
  out.swept = m.sweep.samples;
  return out;
}

}  // namespace arkiosk::control

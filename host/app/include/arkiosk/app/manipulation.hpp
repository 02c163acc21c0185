#pragma once
// Manipulation (paper, section 6.1): while the pointer's button is held, a virtual
// object follows the pointer's tip with the offset it had when grabbed, and every
// tracker sample is checked against the real world's depth map. A motion that would
// collide is refused: the object stops at the contact (bisected), or, with
// restore_previous, stays where it was (the paper). The swept check keeps a fast motion
// from tunnelling through a thin real object.
//
// The tip is the pointer calibration's offset (calib/pivot.hpp, Eq. 2) carried by the
// pointer receiver's pose: T_world_tip = T_world_tracker * T_tracker_rcv_pointer *
// Translation(tip_in_receiver), oriented as the receiver. A press (the button going down
// on a sample with a fix; held from the first sample counts) grabs the object when the
// tip lies within grab_radius_m of its bounding box. A sample without a fix moves nothing.
//
// Pure and single-threaded; once created, update() allocates nothing, so the real-time
// loop calls it for every sample.
#include <cstdint>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/time.hpp"
#include "arkiosk/core/transform.hpp"
#include "arkiosk/physics/depth_collision.hpp"
#include "arkiosk/physics/point_set.hpp"

namespace arkiosk::app {

// A rigid transform as plain numbers: trivially copyable (Eigen's types are not), so it
// crosses the real-time loop's lock-free channels.
struct PackedPose {
  double quaternion_wxyz[4] = {1, 0, 0, 0};
  double translation_m[3] = {0, 0, 0};
  static PackedPose of(const Transform& T);
  Transform transform() const;
};

// One pointer sample as the tracker gave it.
struct PointerSample {
  TimeNs t_ns = 0;
  bool valid = false;   // the tracker has a fix on the pointer receiver
  bool button = false;  // the pointer's button
  PackedPose T_tracker_rcv;  // the pointer receiver
};
PointerSample pointer_sample(TimeNs t_ns, bool valid, bool button, const Transform& T_tracker_rcv_pointer);

struct ManipulationSetup {
  Vec3 tip_in_receiver = Vec3::Zero();                  // the pointer calibration
  Transform T_world_tracker = Transform::Identity();    // the tracker's registration
  Transform T_world_camera = Transform::Identity();     // where the depth map was seen from
  double grab_radius_m = 0.05;
  physics::DepthCollisionOptions collision;
  physics::SweepOptions sweep;
  physics::ContactOptions contact;
  bool restore_previous = false;  // the paper's constraint instead of stopping at the contact
};

struct ManipulationStep {
  bool held = false;       // the object follows the tip
  bool grabbed = false;    // this sample grabbed it
  bool released = false;   // this sample let it go
  bool checked = false;    // the motion was collision-checked (held, with a fix, not the grab itself)
  bool blocked = false;    // the motion was refused (partly or wholly)
  double fraction = 1.0;   // how far along the wanted motion it got
  std::uint32_t swept = 0; // poses the swept check tested
};

class Manipulator {
 public:
  // The collider and the point set must outlive it. Fails on bad collision or sweep
  // options, a non-finite setup, or a negative grab radius.
  static Result<Manipulator> create(const physics::DepthCollider& collider, const physics::PointSet& points,
                                    const ManipulationSetup& setup, const Transform& T_world_object);

  ManipulationStep update(const PointerSample& sample);

  // Puts the object somewhere (gravity settling moves it too); lets go of it.
  void place(const Transform& T_world_object);

  const Transform& T_world_object() const { return T_world_object_; }
  Transform T_camera_object() const { return T_camera_world_ * T_world_object_; }
  bool held() const { return held_; }
  bool has_tip() const { return has_tip_; }
  const Vec3& tip_world() const { return tip_world_; }  // the last valid sample's tip
  const ManipulationSetup& setup() const { return setup_; }
  const physics::DepthCollider& collider() const { return *collider_; }
  const physics::PointSet& points() const { return *points_; }

 private:
  Manipulator(const physics::DepthCollider& c, const physics::PointSet& p, const ManipulationSetup& s,
              const Transform& T);
  const physics::DepthCollider* collider_;
  const physics::PointSet* points_;
  ManipulationSetup setup_;
  Transform T_camera_world_;
  Transform T_world_object_;
  Transform T_tip_object_ = Transform::Identity();  // the grab offset
  Vec3 tip_world_ = Vec3::Zero();
  bool held_ = false, button_ = false, has_tip_ = false;
};

}  // namespace arkiosk::app

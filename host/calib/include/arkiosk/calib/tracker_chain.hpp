#pragma once
// The tracker chain: how a tracker sample becomes a camera pose in the world.
//
//   T_world_camera(t) = T_world_tracker * T_tracker_receiver(t) * T_receiver_camera
//
// T_world_tracker comes from the pointer touching >= 3 world landmarks (Eq. 3 with the
// tip positions in the tracker's frame as the "model"); T_receiver_camera (the camera's
// mount) from camera calibrations taken while the camera's receiver is tracked.
#include <cstddef>
#include <span>

#include "arkiosk/calib/point_registration.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/core/transform.hpp"

namespace arkiosk::calib {

// The pointer's tip in the tracker's frame for one pointer pose.
Vec3 tip_in_tracker(const Transform& T_tracker_pointer, const Vec3& tip_in_receiver);

// T_world_tracker from the pointer's poses at each touch (T_tracker_pointer, one per
// landmark, in the landmarks' order) and the landmarks' known world positions. The
// registration's T_world_model is T_world_tracker.
Result<PointRegistration> register_tracker_to_world(std::span<const Transform> T_tracker_pointer,
                                                    const Vec3& tip_in_receiver,
                                                    std::span<const Vec3> world_landmarks,
                                                    const PointRegistrationOptions& options = {});

struct CameraMount {
  Transform T_receiver_camera = Transform::Identity();
  std::size_t views = 0;
  double rotation_spread_deg = 0;  // the largest disagreement of one view with the mean
  double translation_spread_m = 0;
};

// One view per pair: the camera's calibrated pose T_camera_world and, at that moment, its
// receiver's pose T_tracker_receiver. With several views the mount is their mean and
// the spread says how well they agree.
Result<CameraMount> calibrate_camera_mount(std::span<const Transform> T_camera_world,
                                           std::span<const Transform> T_tracker_receiver,
                                           const Transform& T_world_tracker);

Transform camera_in_world(const Transform& T_world_tracker, const Transform& T_tracker_receiver,
                          const Transform& T_receiver_camera);

// The rotation average of a set of rotations (the principal eigenvector of sum q q^T,
// which handles q ~ -q) and the largest angle of any of them from it, in degrees.
struct RotationMean {
  Quat mean = Quat::Identity();
  double spread_deg = 0;
};
RotationMean mean_rotation(std::span<const Quat> rotations);

}  // namespace arkiosk::calib

#include "arkiosk/calib/tracker_chain.hpp"

#include <numbers>
#include <vector>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

namespace arkiosk::calib {

Vec3 tip_in_tracker(const Transform& T_tracker_pointer, const Vec3& tip_in_receiver) {
  return T_tracker_pointer * tip_in_receiver;
}

Result<PointRegistration> register_tracker_to_world(std::span<const Transform> T_tracker_pointer,
                                                    const Vec3& tip_in_receiver,
                                                    std::span<const Vec3> world_landmarks,
                                                    const PointRegistrationOptions& options) {
  if (!tip_in_receiver.allFinite()) {
    return fail(Errc::invalid_argument, "the pointer's tip offset is not finite: calibrate the pointer first");
  }
  std::vector<Vec3> tips;
  for (const Transform& T : T_tracker_pointer) tips.push_back(tip_in_tracker(T, tip_in_receiver));
  return register_points(tips, world_landmarks, {}, options);
}

RotationMean mean_rotation(std::span<const Quat> rotations) {
  RotationMean out;
  if (rotations.empty()) return out;
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  for (const Quat& q : rotations) m += q.coeffs() * q.coeffs().transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(m);
  const Eigen::Vector4d c = eig.eigenvectors().col(3);  // coeffs order x, y, z, w
  out.mean = Quat(c.w(), c.x(), c.y(), c.z()).normalized();
  for (const Quat& q : rotations)
    out.spread_deg = std::max(out.spread_deg, angle_between(out.mean, q) * 180.0 / std::numbers::pi);
  return out;
}

Result<CameraMount> calibrate_camera_mount(std::span<const Transform> T_camera_world,
                                           std::span<const Transform> T_tracker_receiver,
                                           const Transform& T_world_tracker) {
  if (T_camera_world.size() != T_tracker_receiver.size()) {
    return fail(Errc::invalid_argument,
                fmt::format("mismatched views: {} camera poses but {} receiver poses",
                            T_camera_world.size(), T_tracker_receiver.size()));
  }
  if (T_camera_world.empty()) {
    return fail(Errc::invalid_argument, "the camera mount needs at least one tracked calibration view");
  }
  std::vector<Transform> mounts;
  std::vector<Quat> rotations;
  Vec3 mean_t = Vec3::Zero();
  for (std::size_t i = 0; i < T_camera_world.size(); ++i) {
    const Transform m = T_tracker_receiver[i].inverse() * T_world_tracker.inverse() *
                        T_camera_world[i].inverse();
    if (!m.matrix().allFinite()) {
      return fail(Errc::invalid_argument, fmt::format("view {} holds a non-finite pose", i + 1));
    }
    mounts.push_back(m);
    rotations.emplace_back(m.linear());
    mean_t += m.translation();
  }
  mean_t /= static_cast<double>(mounts.size());
  const RotationMean r = mean_rotation(rotations);
  CameraMount out;
  out.T_receiver_camera = make_transform(r.mean, mean_t);
  out.views = mounts.size();
  out.rotation_spread_deg = r.spread_deg;
  for (const Transform& m : mounts)
    out.translation_spread_m = std::max(out.translation_spread_m, (m.translation() - mean_t).norm());
  return out;
}

Transform camera_in_world(const Transform& T_world_tracker, const Transform& T_tracker_receiver,
                          const Transform& T_receiver_camera) {
  return T_world_tracker * T_tracker_receiver * T_receiver_camera;
}

}  // namespace arkiosk::calib

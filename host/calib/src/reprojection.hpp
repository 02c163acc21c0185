#pragma once
// The one nonlinear least-squares problem behind camera calibration (both paths) and
// image registration: pixels predicted by Eq. 1 (with distortion) from points in a
// target's or model's frame, one pose per view. Rotations live on Eigen's quaternion
// manifold, so R stays orthonormal whatever the step.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/core/transform.hpp"

namespace arkiosk::calib::detail {

struct Observation {
  std::size_t view = 0;
  Vec3 point = Vec3::Zero();  // in the view's target (or model) frame, metres
  Vec2 pixel = Vec2::Zero();  // (u, v) = (column, row)
};

struct RefineOptions {
  bool fix_intrinsics = false;  // only the poses move (image registration)
  bool fix_aspect = false;      // fy = fx * aspect, aspect taken from the initial estimate
  int distortion_terms = 5;     // 0 none, 2 (k1 k2), 3 (k1 k2 k3) or 5 (k1 k2 p1 p2 k3)
  bool covariance = true;       // standard deviations of the intrinsics
  int max_iterations = 200;
};

struct Refined {
  Intrinsics intrinsics;
  Intrinsics stddev;  // NaN where not estimated or not determined
  bool stddev_known = false;
  std::vector<Transform> T_camera_view;
  std::vector<double> residual_px;  // per observation, |predicted - picked|
  bool converged = false;
  int iterations = 0;
  std::string solver_report;  // Ceres' one-line summary
};

Result<Refined> refine_reprojection(const Intrinsics& initial, std::vector<Transform> initial_poses,
                                    std::span<const Observation> observations,
                                    const RefineOptions& options);

// The pixel Eq. 1 predicts (with distortion), or NaN behind the camera.
Vec2 predict_pixel(const Intrinsics& k, const Transform& T_camera_view, const Vec3& point);

}  // namespace arkiosk::calib::detail

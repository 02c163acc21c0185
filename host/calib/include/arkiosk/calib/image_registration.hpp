#pragma once
// Image-landmark registration (the paper's Fig. 4.1): a calibrated camera, fixed
// intrinsics, and >= 4 landmarks of a model clicked in the image give T_camera_model.
// OpenCV's PnP gives the start (SQPnP for a 3-D set, IPPE for a planar one), Ceres
// refines the reprojection error. A planar set has two poses that fit (a flip about the
// plane); both come back with their errors, best first.
#include <span>
#include <string>
#include <vector>

#include "arkiosk/calib/camera_calibration.hpp"
#include "arkiosk/calib/point_registration.hpp"
#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/error.hpp"

namespace arkiosk::calib {

struct ImageRegistrationOptions {
  bool refine = true;
  double max_rms_px = 2.0;      // a larger RMS of the best pose fails: "error too high"
  double planar_ratio = 0.01;   // thickness / extent below this: treated as planar
  double ambiguity_ratio = 1.5; // second-best RMS within this factor of the best: ambiguous
};

struct PoseCandidate {
  Transform T_camera_model = Transform::Identity();
  double rms_px = 0, max_px = 0;
};

struct ImageRegistration {
  std::vector<PoseCandidate> candidates;  // best first; two for a planar set
  bool planar = false;
  bool ambiguous = false;  // planar, and the two candidates fit about as well
  RegistrationVerdict verdict = RegistrationVerdict::ok;
  std::string message;
};

// Points are in the model's frame, pixels (u, v) in the camera's image. Fails on fewer
// than 4 landmarks, non-finite or repeated ones, or a collinear set.
Result<ImageRegistration> register_image(std::span<const PointPixel> landmarks,
                                         const CameraModel& camera,
                                         const ImageRegistrationOptions& options = {});

}  // namespace arkiosk::calib

#pragma once
// Depth from an unrectified stereo pair of a calibrated rig, on the left camera's own
// pixel grid: the compositor draws with the left camera's intrinsics and pose, so its
// depth map must be in that frame and on those pixels.
//
// Per rig, once: cv::stereoRectify turns both cameras to a common orientation (rotations
// R1, R2, a shared focal length, rows aligned), and the remap tables for both images,
// the valid-pixel masks and, for each original left pixel, the rectified pixel its ray
// falls on are precomputed. Per frame: remap both images, semi-global matching in the
// rectified frame, and for each original left pixel the disparity at the nearest
// rectified pixel (nearest, so no depth is blended across an edge) gives the rectified
// Z along that pixel's ray; rotating the point back by R1^T gives the left camera's Z.
#include <memory>
#include <utility>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/depth.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/core/transform.hpp"
#include "arkiosk/world/stereo_depth.hpp"

namespace arkiosk::world {

// Both cameras have the same image size. The right camera sits to the right of the left
// one (+x of the left camera, the baseline mostly along x), looking roughly the same way.
struct StereoRig {
  Intrinsics left, right;  // each with its own distortion
  ImageSize size;
  Transform T_right_left = Transform::Identity();  // p_right = T_right_left * p_left
};

struct RectifyOptions {
  // cv::stereoRectify's free scaling: 0 crops the rectified views to pixels both cameras
  // have (a larger focal length, but original left pixels near the border fall outside
  // and get no depth); 1 keeps every original pixel, with empty borders. 1 by default:
  // the depth map is wanted on the whole left image, and the borders are masked out.
  double alpha = 1.0;
};

class StereoRectifier {
 public:
  // Fails naming what is wrong with the rig: intrinsics, a size, a non-rigid or
  // non-finite transform, a baseline under 1 mm or not along the left camera's +x, or
  // cameras turned more than 30 degrees apart.
  static Result<StereoRectifier> create(const StereoRig& rig, const RectifyOptions& options = {});
  ~StereoRectifier();
  StereoRectifier(StereoRectifier&&) noexcept;
  StereoRectifier& operator=(StereoRectifier&&) noexcept;

  const StereoRig& rig() const;
  // The rectified cameras: their shared focal length (pixels) and the baseline (metres).
  double focal_px() const;
  double baseline_m() const;
  // The rectified left camera's orientation: p_rectified = R1 * p_left.
  const Mat3& R1() const;

  // Both images warped into the rectified frame (bilinear), row-aligned.
  Result<std::pair<GreyImage, GreyImage>> rectify(const GreyImage& left, const GreyImage& right) const;

  // A rectified-frame disparity (from rectify()'d images) to the depth map of the
  // original left camera: camera Z in metres on its pixel grid, 0 where there is no data.
  // Disparities whose pixel or match lies outside either camera's view are dropped.
  Result<DepthMap> depth_from_disparity(const Disparity& rectified) const;

  // The whole path: rectify, match, and resample onto the left camera's pixels. Fails
  // when an image does not match the rig's size.
  Result<DepthMap> depth(const GreyImage& left, const GreyImage& right, const StereoOptions& options) const;

  struct State;  // in the source file

 private:
  explicit StereoRectifier(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace arkiosk::world

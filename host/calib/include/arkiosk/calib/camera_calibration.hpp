#pragma once
// Camera calibration, the paper's Eq. 1, by two paths that end in the same Ceres
// refinement (rotations on a quaternion manifold, standard deviations from
// ceres::Covariance scaled by the residual variance):
//   - single view: >= 6 known non-coplanar 3-D points and their picked pixels (the
//     paper's calibration grid). A normalised DLT gives the initial estimate.
//   - planar target in several views (chessboard or ChArUco, detected with OpenCV):
//     OpenCV's initial estimate (initCameraMatrix2D, then solvePnP per view), then a
//     joint refinement of the intrinsics and every view's pose.
// Quality comes back with the result: overall and per-view RMS, the largest residual,
// and warnings (outlier view, poor coverage of the image, too few views).
#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/core/transform.hpp"
#include "arkiosk/core/video_frame.hpp"

namespace arkiosk::calib {

// One known point and the pixel where it was seen. The point is in the view's own frame:
// the world for the single-view path, the target for the planar path, the model for
// image registration. Pixel (u, v) = (column, row).
struct PointPixel {
  Vec3 point = Vec3::Zero();
  Vec2 pixel = Vec2::Zero();
};

struct CalibrationView {
  std::string name;  // the image's file name, or "view N"
  std::vector<PointPixel> points;
};

struct CameraCalibrationOptions {
  bool fix_aspect = false;      // fy = fx (OpenCV's CALIB_FIX_ASPECT_RATIO from an identity guess)
  int distortion_terms = 5;     // 0, 2 (k1 k2), 3 (k1 k2 k3) or 5 (k1 k2 p1 p2 k3)
  double max_rms_px = 1.0;      // a larger overall RMS fails the calibration
  std::size_t recommended_views = 10;  // fewer (planar) is a warning
  double outlier_factor = 3.0;  // a view whose RMS exceeds factor x the median is an outlier
  double min_coverage = 0.5;    // fraction of the image's 8x6 cells holding a point
};

struct ViewQuality {
  std::string name;
  std::size_t points = 0;
  double rms_px = 0, max_px = 0;
  bool outlier = false;
  Transform T_camera_view = Transform::Identity();  // the view's frame in the camera's
};

enum class CalibrationVerdict { ok, error_too_high };
std::string_view to_string(CalibrationVerdict v);

struct CameraCalibration {
  Intrinsics intrinsics;
  Intrinsics stddev;  // one standard deviation per parameter; NaN where not estimated
  ImageSize size;
  double rms_px = 0;  // over every point of every view
  double max_px = 0;  // the largest single residual ...
  std::size_t max_view = 0, max_point = 0;  // ... and where it is
  std::vector<ViewQuality> views;
  double coverage = 0;  // fraction of the image's 8x6 cells with at least one point
  std::vector<std::string> warnings;
  CalibrationVerdict verdict = CalibrationVerdict::ok;
  std::string message;        // the verdict for people, with the figures
  std::string solver_report;  // Ceres' summary
};

// The paper's path. Fails (invalid_argument) on fewer than 6 points, non-finite values,
// repeated points, or a coplanar or collinear set, with a message that says which.
Result<CameraCalibration> calibrate_single_view(std::span<const PointPixel> points, ImageSize size,
                                                const CameraCalibrationOptions& options = {});

// The planar path: every view's points lie on the target's z = 0 plane.
Result<CameraCalibration> calibrate_planar(std::span<const CalibrationView> views, ImageSize size,
                                           const CameraCalibrationOptions& options = {});

// A calibration target and its detection in an image file.
struct TargetSpec {
  enum class Kind { chessboard, charuco } kind = Kind::chessboard;
  int columns = 9, rows = 6;  // chessboard: inner corners; ChArUco: squares
  double square_m = 0.025;
  double marker_m = 0.0;       // ChArUco only: the marker's side
  std::string dictionary = "DICT_4X4_50";  // ChArUco only: an OpenCV predefined dictionary
};

// Parses "9x6" into columns and rows.
Result<std::pair<int, int>> parse_board_size(std::string_view text);

struct Detection {
  CalibrationView view;  // corners with sub-pixel refinement, in the target's frame
  ImageSize size;
  bool found = false;    // false: the image was read but holds no (complete) target
};

// Fails on an unreadable image (io/not_found) or a bad spec (invalid_argument); a
// readable image without the target is a Detection with found == false.
Result<Detection> detect_target(const std::filesystem::path& image, const TargetSpec& spec);

// The same on a live camera frame in memory (the menu's camera flow): RGB24 is converted
// to grey, YUV frames give their Y plane as it is. `name` becomes the view's name. Fails
// (invalid_argument) on a dmabuf frame or a layout check_video_frame() refuses.
Result<Detection> detect_target(const VideoFrame& frame, const TargetSpec& spec, std::string name);

}  // namespace arkiosk::calib

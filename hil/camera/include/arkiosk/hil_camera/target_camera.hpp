#pragma once
// The emulated camera for the camera-calibration flow: a pinhole camera of known
// intrinsics looking at a printed chessboard held at a pose the test chooses. Each pixel
// is the board's colour where the pixel's rays (3x3 per pixel, so edges are anti-aliased
// as a real sensor's are) meet the board's plane, worked out analytically: no OpenCV
// and no GL, so the calibration under test meets an image it did not make itself.
//
// The board has (columns + 1) x (rows + 1) squares, its inner corners at
// (c * square_m, r * square_m, 0) in the target's frame, and a white margin one square
// wide (detectors need the quiet zone). Without a pose the camera sees only the room's
// grey wall.
#include <memory>
#include <mutex>
#include <optional>

#include "arkiosk/camera/frame_source.hpp"
#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/transform.hpp"

namespace arkiosk::hil {

struct TargetCameraOptions {
  Intrinsics intrinsics;       // no lens distortion: the truth is the pinhole itself
  ImageSize size;
  int columns = 9, rows = 6;   // inner corners
  double square_m = 0.025;
  double rate_hz = 30.0;       // frames are paced as a camera's (0: as fast as asked)
};

class TargetCamera final : public camera::FrameSource {
 public:
  // Fails (invalid_argument) on bad intrinsics or size, any distortion, a board of fewer
  // than 2x2 corners, or a square that is not a positive length.
  static Result<std::unique_ptr<TargetCamera>> create(const TargetCameraOptions& options);

  // Where the board is for the next frames (any thread); nullopt takes it out of view.
  void set_pose(std::optional<Transform> T_camera_target);

  Result<camera::CapturedFrame> next(TimeNs timeout_ns) override;
  ImageSize size() const override { return options_.size; }
  std::string describe() const override;
  camera::SourceStatus status() const override;

 private:
  explicit TargetCamera(const TargetCameraOptions& options) : options_(options) {}
  std::shared_ptr<std::vector<std::uint8_t>> draw(const std::optional<Transform>& T_camera_target) const;

  TargetCameraOptions options_;
  TimeNs start_ns_ = 0;
  std::uint64_t sequence_ = 0;
  mutable std::mutex mutex_;  // guards pose_ and status_
  std::optional<Transform> pose_;
  camera::SourceStatus status_;
};

}  // namespace arkiosk::hil

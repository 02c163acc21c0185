#pragma once
// The camera model of the paper's Eq. 1, with Brown-Conrady distortion as an extension.
//
// Camera frame: x right, y down, z forward (the optical axis); right-handed.
// Pixels: u = column, v = row (row down), the centre of pixel (col, row) at (col, row).
//
//   u = cx + fx * x/z        v = cy + fy * y/z         (undistorted)
//
// The paper writes Eq. 1 as (r - r0)/fu = x'/z' and (c - c0)/fv = y'/z', with r the
// row. Its first camera axis runs down the rows, so r0 = cy, fu = fy, c0 = cx, fv = fx,
// and its x', y' are our y, x. Intrinsics::from_paper() and the paper_*() accessors
// convert; docs/camera-model.md derives it.
#include <optional>
#include <string_view>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/transform.hpp"

namespace arkiosk {

// OpenCV's order and meaning: radial k1, k2, k3; tangential p1, p2.
struct Distortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  bool is_zero() const { return k1 == 0 && k2 == 0 && p1 == 0 && p2 == 0 && k3 == 0; }
};

// The distortion model on normalised coordinates (x/z, y/z), for any scalar type: double
// here, Ceres' Jet in calibration's cost functions. c holds k1, k2, p1, p2, k3.
template <class T>
void apply_distortion(const T* c, const T& x, const T& y, T& xd, T& yd) {
  const T r2 = x * x + y * y;
  const T radial = T(1.0) + r2 * (c[0] + r2 * (c[1] + r2 * c[4]));
  xd = x * radial + T(2.0) * c[2] * x * y + c[3] * (r2 + T(2.0) * x * x);
  yd = y * radial + c[2] * (r2 + T(2.0) * y * y) + T(2.0) * c[3] * x * y;
}

struct Intrinsics {
  double fx = 0, fy = 0;  // focal lengths in pixels (aspect-ratio adjusted)
  double cx = 0, cy = 0;  // principal point: column, row
  Distortion distortion;

  static Intrinsics from_paper(double r0, double c0, double fu, double fv);
  double paper_r0() const { return cy; }
  double paper_c0() const { return cx; }
  double paper_fu() const { return fy; }
  double paper_fv() const { return fx; }
};

struct ImageSize {
  int width = 0;
  int height = 0;
};

// Fails unless the size is positive and the focal lengths positive and finite (and the
// principal point finite). `what` names the caller in the message ("camera", ...).
Status check_intrinsics(const Intrinsics& intrinsics, ImageSize size, std::string_view what);

class CameraModel {
 public:
  // Fails unless the size is positive and the focal lengths are positive and finite.
  static Result<CameraModel> create(const Intrinsics& intrinsics, ImageSize size);

  const Intrinsics& intrinsics() const { return k_; }
  ImageSize size() const { return size_; }

  // Camera-frame point to pixel (u, v). Empty when the point is not in front (z <= 0)
  // or lies beyond the fold of the distortion model, where it has no real image.
  std::optional<Vec2> project(const Vec3& p_camera) const;

  // Pixel (u, v) and camera-space Z (the paper's depth) to the camera-frame point.
  Result<Vec3> unproject(const Vec2& pixel, double z) const;

  // Pixel to the unit-z ray direction (x/z, y/z, 1), undoing distortion.
  Result<Vec3> pixel_to_ray(const Vec2& pixel) const;

  // Normalised image coordinates (x/z, y/z) through the distortion model and back.
  Vec2 distort(const Vec2& normalized) const;
  Result<Vec2> undistort(const Vec2& distorted) const;

  bool contains(const Vec2& pixel) const;

 private:
  CameraModel(const Intrinsics& k, ImageSize size) : k_(k), size_(size) {}
  Intrinsics k_;
  ImageSize size_;
};

}  // namespace arkiosk

#include "arkiosk/core/camera.hpp"

#include <cmath>
#include <string>

#include <Eigen/LU>

namespace arkiosk {

Intrinsics Intrinsics::from_paper(double r0, double c0, double fu, double fv) {
  Intrinsics k;
  k.cy = r0;
  k.cx = c0;
  k.fy = fu;
  k.fx = fv;
  return k;
}

Status check_intrinsics(const Intrinsics& k, ImageSize size, std::string_view what) {
  const std::string name(what);
  if (size.width <= 0 || size.height <= 0) {
    return fail(Errc::invalid_argument, name + " image size " + std::to_string(size.width) + "x" +
                                            std::to_string(size.height) + " must be positive");
  }
  const bool finite = std::isfinite(k.fx) && std::isfinite(k.fy) && std::isfinite(k.cx) &&
                      std::isfinite(k.cy);
  if (!finite || !(k.fx > 0) || !(k.fy > 0)) {
    return fail(Errc::invalid_argument,
                name + " focal lengths fx=" + std::to_string(k.fx) + " fy=" + std::to_string(k.fy) +
                    " must be positive and finite (and cx, cy finite)");
  }
  return {};
}

Result<CameraModel> CameraModel::create(const Intrinsics& k, ImageSize size) {
  if (auto ok = check_intrinsics(k, size, "camera"); !ok) return tl::unexpected(ok.error());
  return CameraModel(k, size);
}

Vec2 CameraModel::distort(const Vec2& n) const {
  const Distortion& d = k_.distortion;
  const double c[5] = {d.k1, d.k2, d.p1, d.p2, d.k3};
  Vec2 out;
  apply_distortion(c, n.x(), n.y(), out.x(), out.y());
  return out;
}

namespace {
// The radial factor and the Jacobian of distort() at normalised point p.
struct DistortionSlope {
  double radial;
  Eigen::Matrix2d jacobian;
};

DistortionSlope distortion_slope(const Distortion& d, const Vec2& p) {
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  const double g = 2.0 * d.k1 + r2 * (4.0 * d.k2 + 6.0 * d.k3 * r2);  // d(radial)/dx = g x
  const double cross = g * x * y + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
  Eigen::Matrix2d j;
  j << radial + g * x * x + 2.0 * d.p1 * y + 6.0 * d.p2 * x, cross,
      cross, radial + g * y * y + 6.0 * d.p1 * y + 2.0 * d.p2 * x;
  return {radial, j};
}
}  // namespace

Result<Vec2> CameraModel::undistort(const Vec2& target) const {
  const Distortion& d = k_.distortion;
  if (d.is_zero()) return target;
  // Newton's method on distort(p) = target, from p = target.
  Vec2 p = target;
  for (int iteration = 0; iteration < 50; ++iteration) {
    const Vec2 residual = distort(p) - target;
    const DistortionSlope slope = distortion_slope(d, p);
    if (residual.norm() < 1e-14) break;
    if (std::abs(slope.jacobian.determinant()) < 1e-12) break;
    p -= slope.jacobian.inverse() * residual;
    if (!p.allFinite()) break;
  }
  // A solution only counts where the model is one-to-one: beyond the fold of a strong
  // barrel distortion a second, mirrored "solution" exists that no lens produces.
  const DistortionSlope slope = distortion_slope(d, p);
  if (p.allFinite() && (distort(p) - target).norm() < 1e-10 && slope.radial > 0 &&
      slope.jacobian.determinant() > 0) {
    return p;
  }
  return fail(Errc::numeric, "cannot undistort normalised point (" + std::to_string(target.x()) +
                                 ", " + std::to_string(target.y()) +
                                 "): it lies outside the region where the distortion model is "
                                 "invertible");
}

std::optional<Vec2> CameraModel::project(const Vec3& p) const {
  if (!(p.z() > 0.0)) return std::nullopt;
  const Vec2 normalized(p.x() / p.z(), p.y() / p.z());
  if (!k_.distortion.is_zero()) {
    // Beyond the fold of the distortion model a point would land mirrored, inside the
    // image, where no real lens puts it.
    const DistortionSlope slope = distortion_slope(k_.distortion, normalized);
    if (!(slope.radial > 0.0) || !(slope.jacobian.determinant() > 0.0)) return std::nullopt;
  }
  const Vec2 n = distort(normalized);
  return Vec2(k_.cx + k_.fx * n.x(), k_.cy + k_.fy * n.y());
}

Result<Vec3> CameraModel::pixel_to_ray(const Vec2& pixel) const {
  const Vec2 distorted((pixel.x() - k_.cx) / k_.fx, (pixel.y() - k_.cy) / k_.fy);
  auto n = undistort(distorted);
  if (!n) return tl::unexpected(n.error());
  return Vec3(n->x(), n->y(), 1.0);
}

Result<Vec3> CameraModel::unproject(const Vec2& pixel, double z) const {
  if (!(z > 0.0) || !std::isfinite(z)) {
    return fail(Errc::invalid_argument,
                "depth Z=" + std::to_string(z) + " must be positive and finite to unproject");
  }
  auto ray = pixel_to_ray(pixel);
  if (!ray) return ray;
  return Vec3(*ray * z);
}

bool CameraModel::contains(const Vec2& pixel) const {
  // Pixel centres are on integers, so the image spans [-0.5, size - 0.5).
  return pixel.x() >= -0.5 && pixel.y() >= -0.5 && pixel.x() < size_.width - 0.5 &&
         pixel.y() < size_.height - 0.5;
}

}  // namespace arkiosk

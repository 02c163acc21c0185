#include "point_sets.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>

namespace arkiosk::calib::detail {

Status check_finite(std::span<const Vec3> points, std::string_view what) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      return fail(Errc::invalid_argument, std::string(what) + " point " + std::to_string(i + 1) +
                                              " is not finite (NaN or infinity)");
    }
  }
  return {};
}

Status check_finite(std::span<const Vec2> points, std::string_view what) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      return fail(Errc::invalid_argument, std::string(what) + " pixel " + std::to_string(i + 1) +
                                              " is not finite (NaN or infinity)");
    }
  }
  return {};
}

std::optional<std::pair<std::size_t, std::size_t>> find_duplicate(std::span<const Vec3> points,
                                                                  double tolerance) {
  for (std::size_t i = 0; i < points.size(); ++i)
    for (std::size_t j = i + 1; j < points.size(); ++j)
      if ((points[i] - points[j]).norm() <= tolerance) return std::pair{i, j};
  return std::nullopt;
}

PrincipalFrame principal_frame(std::span<const Vec3> points) {
  PrincipalFrame f;
  if (points.empty()) return f;
  for (const Vec3& p : points) f.centroid += p;
  f.centroid /= static_cast<double>(points.size());
  Mat3 scatter = Mat3::Zero();
  for (const Vec3& p : points) scatter += (p - f.centroid) * (p - f.centroid).transpose();
  scatter /= static_cast<double>(points.size());
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(scatter);  // ascending eigenvalues
  for (int k = 0; k < 3; ++k) {
    f.axes.col(k) = eig.eigenvectors().col(2 - k);
    f.extents(k) = std::sqrt(std::max(0.0, eig.eigenvalues()(2 - k)));
  }
  return f;
}

Vec3 principal_extents(std::span<const Vec3> points) { return principal_frame(points).extents; }

}  // namespace arkiosk::calib::detail

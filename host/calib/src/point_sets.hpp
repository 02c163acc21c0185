#pragma once
// Checks on sets of points that every solver here makes before it trusts them: finite
// values, no repeated point, and enough spread (not collinear, or not coplanar).
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <utility>

#include "arkiosk/core/error.hpp"
#include "arkiosk/core/transform.hpp"

namespace arkiosk::calib::detail {

// Fails naming the first non-finite point ("<what> point 3 is not finite").
Status check_finite(std::span<const Vec3> points, std::string_view what);
Status check_finite(std::span<const Vec2> points, std::string_view what);

// The first pair of points closer than `tolerance`, 0-based.
std::optional<std::pair<std::size_t, std::size_t>> find_duplicate(std::span<const Vec3> points,
                                                                  double tolerance);

// RMS distances of the points from their centroid along the principal axes, largest
// first: (a, b, c) with c ~ 0 for a plane and b ~ c ~ 0 for a line.
Vec3 principal_extents(std::span<const Vec3> points);

// The principal axes (columns, matching principal_extents' order) and the centroid.
struct PrincipalFrame {
  Vec3 centroid = Vec3::Zero();
  Mat3 axes = Mat3::Identity();
  Vec3 extents = Vec3::Zero();
};
PrincipalFrame principal_frame(std::span<const Vec3> points);

}  // namespace arkiosk::calib::detail

#pragma once
// The distance from a point to the contacts settling holds (object frame): to the point,
// to the line through two, or to the nearest of the three edges' lines. Both worlds use
// it for the clearance rule (collision_world.hpp).
#include <algorithm>
#include <limits>
#include <span>

#include "arkiosk/core/transform.hpp"

namespace arkiosk::physics::detail {

inline double distance_to_held(const Vec3& p, std::span<const Vec3> held) {
  if (held.empty()) return 0.0;
  if (held.size() == 1) return (p - held[0]).norm();
  const std::size_t edges = held.size() == 2 ? 1 : held.size();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < edges; ++i) {
    const Vec3& a = held[i];
    const Vec3 e = held[(i + 1) % held.size()] - a;
    const double n = e.norm();
    best = std::min(best, n > 0.0 ? e.cross(p - a).norm() / n : (p - a).norm());
  }
  return best;
}

}  // namespace arkiosk::physics::detail

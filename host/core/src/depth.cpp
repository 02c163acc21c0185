#include "arkiosk/core/depth.hpp"

#include <cmath>
#include <limits>
#include <string>

namespace arkiosk {
namespace {
double unorm_max(int bits) { return std::ldexp(1.0, bits) - 1.0; }
}  // namespace

double window_depth_to_z(double d, ClipRange clip) {
  const double n = clip.near_m, f = clip.far_m;
  return f * n / (f - d * (f - n));
}

double z_to_window_depth(double z, ClipRange clip) {
  const double n = clip.near_m, f = clip.far_m;
  return f * (z - n) / (z * (f - n));
}

std::uint32_t z_to_depth_buffer(double z, int bits, ClipRange clip) {
  double d = z_to_window_depth(z, clip);
  d = std::fmin(1.0, std::fmax(0.0, d));
  return static_cast<std::uint32_t>(std::lround(d * unorm_max(bits)));
}

double depth_buffer_to_z(std::uint32_t value, int bits, ClipRange clip) {
  return window_depth_to_z(static_cast<double>(value) / unorm_max(bits), clip);
}

Status window_depths_to_depth_map(std::span<const float> window_depths, ClipRange clip,
                                  std::span<float> depth_map) {
  if (window_depths.size() != depth_map.size()) {
    return fail(Errc::invalid_argument,
                "depth buffer has " + std::to_string(window_depths.size()) +
                    " values but the depth map has room for " + std::to_string(depth_map.size()));
  }
  for (std::size_t i = 0; i < window_depths.size(); ++i) {
    const float d = window_depths[i];
    depth_map[i] = (d >= 1.0f || !std::isfinite(d))
                       ? 0.0f
                       : static_cast<float>(window_depth_to_z(d, clip));
  }
  return {};
}

Result<double> ray_distance_to_z(const CameraModel& camera, const Vec2& pixel, double distance) {
  auto ray = camera.pixel_to_ray(pixel);
  if (!ray) return tl::unexpected(ray.error());
  // The ray (x/z, y/z, 1) has length 1/cos(angle to the axis); Z = distance * cos.
  return distance / ray->norm();
}

}  // namespace arkiosk

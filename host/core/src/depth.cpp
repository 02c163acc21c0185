#include "arkiosk/core/depth.hpp"

#include <cmath>
#include <limits>
#include <string>

namespace arkiosk {
namespace {
double unorm_max(DepthBits bits) { return std::ldexp(1.0, static_cast<int>(bits)) - 1.0; }
}  // namespace

double window_depth_to_z(double d, ClipRange clip) {
  const double n = clip.near_m, f = clip.far_m;
  return f * n / (f - d * (f - n));
}

double z_to_window_depth(double z, ClipRange clip) {
  const double n = clip.near_m, f = clip.far_m;
  return f * (z - n) / (z * (f - n));
}

Result<DepthBits> depth_bits(int bits) {
  if (bits == 16 || bits == 24 || bits == 32) return static_cast<DepthBits>(bits);
  return fail(Errc::invalid_argument,
              "depth buffer of " + std::to_string(bits) + " bits; allowed: 16, 24 or 32");
}

std::uint32_t z_to_depth_buffer(double z, DepthBits bits, ClipRange clip) {
  double d = z > 0.0 ? z_to_window_depth(z, clip) : 0.0;
  d = std::fmin(1.0, std::fmax(0.0, d));  // NaN becomes 0 too
  return static_cast<std::uint32_t>(std::lround(d * unorm_max(bits)));
}

double depth_buffer_to_z(std::uint32_t value, DepthBits bits, ClipRange clip) {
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

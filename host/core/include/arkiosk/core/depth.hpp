#pragma once
// Conversions between depth-buffer values and camera-space Z (the paper's
// "hardware specific Z values are transformed into camera coordinates").
//
// Window depth d in [0, 1] is what glDepthRangef(0, 1) writes for a perspective
// projection with near n and far f:   d = (f (z - n)) / (z (f - n)),
// and back:                             z = f n / (f - d (f - n)).
// A depth map holds camera-space Z in metres; 0 (or NaN) means "no data".
#include <cstdint>
#include <span>
#include <vector>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/gl_projection.hpp"

namespace arkiosk {

// A camera-space depth map: the renderer occludes with it, collision tests read it.
struct DepthMap {
  ImageSize size;
  std::vector<float> z_m;  // camera-space Z in metres, row 0 at the top; 0 or NaN: no data
};

double window_depth_to_z(double window_depth, ClipRange clip);
double z_to_window_depth(double z, ClipRange clip);

// Fixed-point depth buffers: GL_DEPTH_COMPONENT16 / 24 / 32 as unsigned normalized.
enum class DepthBits : int { b16 = 16, b24 = 24, b32 = 32 };
Result<DepthBits> depth_bits(int bits);  // fails unless 16, 24 or 32

// Z outside [near, far] clamps to the ends of the buffer, as the hardware's depth
// clamp does.
std::uint32_t z_to_depth_buffer(double z, DepthBits bits, ClipRange clip);
double depth_buffer_to_z(std::uint32_t value, DepthBits bits, ClipRange clip);

// A whole read-back depth buffer (float window depths) to a depth map in metres.
// Pixels still at the clear value 1.0 (nothing drawn) become 0: no data.
Status window_depths_to_depth_map(std::span<const float> window_depths, ClipRange clip,
                                  std::span<float> depth_map);

// A sensor that measures distance along the ray gives r; the paper's depth is Z.
Result<double> ray_distance_to_z(const CameraModel& camera, const Vec2& pixel, double distance);

}  // namespace arkiosk

#pragma once
// The OpenGL projection that reproduces the pinhole part of Eq. 1 exactly.
//
// gl_projection() maps camera-frame points (x right, y down, z forward) straight to
// clip space; there is no separate "flip to GL eye space" step. After the perspective
// divide and the viewport transform (glViewport(0, 0, width, height), glDepthRangef(0, 1))
// a point lands at window coordinates
//     x_w = u + 0.5,   y_w = height - (v + 0.5)        (GL's origin is bottom-left)
// with (u, v) the pixel Eq. 1 gives; window depth is z_to_window_depth() of depth.hpp.
// The half pixel is there because OpenCV and Eq. 1 put pixel centres on integers while
// GL puts them on half-integers. Lens distortion is not a linear map: the renderer
// undistorts the video instead.
#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/transform.hpp"

namespace arkiosk {

struct ClipRange {
  double near_m = 0.05;
  double far_m = 20.0;
};

// Fails unless 0 < near < far and the image size is positive.
Result<Mat4> gl_projection(const Intrinsics& intrinsics, ImageSize size, ClipRange clip);

// Window coordinates (GL, origin bottom-left) to and from pixels (row down).
Vec2 window_to_pixel(const Vec2& window, ImageSize size);
Vec2 pixel_to_window(const Vec2& pixel, ImageSize size);

// Applies a 4x4 clip-space matrix, the divide and the viewport: (x_w, y_w, window depth).
// Empty when the point is behind the eye (clip w <= 0).
std::optional<Vec3> clip_to_window(const Mat4& projection, const Vec3& p_camera, ImageSize size);

}  // namespace arkiosk

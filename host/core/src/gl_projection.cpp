#include "arkiosk/core/gl_projection.hpp"

#include <cmath>
#include <string>

namespace arkiosk {

Result<Mat4> gl_projection(const Intrinsics& k, ImageSize size, ClipRange clip) {
  if (auto ok = check_intrinsics(k, size, "projection"); !ok) return tl::unexpected(ok.error());
  if (!(clip.near_m > 0.0) || !(clip.far_m > clip.near_m) || !std::isfinite(clip.far_m)) {
    return fail(Errc::invalid_argument, "clip range near=" + std::to_string(clip.near_m) +
                                            " m, far=" + std::to_string(clip.far_m) +
                                            " m must satisfy 0 < near < far < infinity");
  }
  const double w = size.width, h = size.height, n = clip.near_m, f = clip.far_m;
  // Rows chosen so that x_ndc = 2 (u + 0.5) / w - 1 and y_ndc = 1 - 2 (v + 0.5) / h,
  // with clip w = z (camera z is forward). docs/camera-model.md derives each entry.
  Mat4 p = Mat4::Zero();
  p(0, 0) = 2.0 * k.fx / w;
  p(0, 2) = 2.0 * (k.cx + 0.5) / w - 1.0;
  p(1, 1) = -2.0 * k.fy / h;
  p(1, 2) = 1.0 - 2.0 * (k.cy + 0.5) / h;
  p(2, 2) = (f + n) / (f - n);
  p(2, 3) = -2.0 * f * n / (f - n);
  p(3, 2) = 1.0;
  return p;
}

Vec2 window_to_pixel(const Vec2& window, ImageSize size) {
  return {window.x() - 0.5, static_cast<double>(size.height) - window.y() - 0.5};
}

Vec2 pixel_to_window(const Vec2& pixel, ImageSize size) {
  return {pixel.x() + 0.5, static_cast<double>(size.height) - pixel.y() - 0.5};
}

std::optional<Vec3> clip_to_window(const Mat4& projection, const Vec3& p_camera,
                                   ImageSize size) {
  const Vec4 c = projection * p_camera.homogeneous();
  if (!(c.w() > 0.0)) return std::nullopt;
  const Vec3 ndc = c.head<3>() / c.w();
  return Vec3((ndc.x() + 1.0) * 0.5 * size.width, (ndc.y() + 1.0) * 0.5 * size.height,
              (ndc.z() + 1.0) * 0.5);
}

}  // namespace arkiosk

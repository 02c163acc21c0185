// The GL projection built from Eq. 1's intrinsics lands every point on the pixel that
// Eq. 1 gives, with rows running down, for many cameras and image sizes.
#include "arkiosk/core/gl_projection.hpp"

#include <random>

#include <gtest/gtest.h>


namespace arkiosk {
namespace {

struct Case {
  Intrinsics k;
  ImageSize size;
  ClipRange clip;
};

std::vector<Case> cases() {
  std::vector<Case> out;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const ImageSize sizes[] = {{640, 480}, {1920, 1080}, {1280, 800}, {320, 240}, {97, 313}};
  for (const ImageSize size : sizes) {
    for (int i = 0; i < 8; ++i) {
      Intrinsics k;
      k.fx = size.width * (0.5 + 1.5 * u(rng));
      k.fy = k.fx * (0.8 + 0.4 * u(rng));  // non-square pixels too
      k.cx = size.width * (0.3 + 0.4 * u(rng));
      k.cy = size.height * (0.3 + 0.4 * u(rng));
      out.push_back({k, size, {0.01 + 0.2 * u(rng), 5.0 + 50.0 * u(rng)}});
    }
  }
  return out;
}

TEST(GlProjection, EveryPointLandsOnTheEquationOnePixel) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst = 0.0;
  for (const Case& c : cases()) {
    const Mat4 projection = *gl_projection(c.k, c.size, c.clip);
    for (int i = 0; i < 2000; ++i) {
      // Points anywhere in a volume wider than the frustum, at any depth in range.
      const double z = c.clip.near_m + u(rng) * (c.clip.far_m - c.clip.near_m);
      const Vec3 p((u(rng) - 0.5) * 3.0 * z, (u(rng) - 0.5) * 3.0 * z, z);
      // Eq. 1 written out here, not through the library.
      const Vec2 eq1(c.k.cx + c.k.fx * p.x() / p.z(), c.k.cy + c.k.fy * p.y() / p.z());
      // The GL pipeline as its specification defines it: the divide, then the viewport
      // transform of glViewport(0, 0, W, H); window y counts up from the bottom edge and
      // GL pixel centres sit on half-integers.
      const Vec4 clip = projection * Vec4(p.x(), p.y(), p.z(), 1.0);
      const double x_w = (clip.x() / clip.w() + 1.0) * 0.5 * c.size.width;
      const double y_w = (clip.y() / clip.w() + 1.0) * 0.5 * c.size.height;
      const Vec2 gl_pixel(x_w - 0.5, c.size.height - y_w - 0.5);
      worst = std::max(worst, (gl_pixel - eq1).norm());
      // glDepthRangef(0, 1): window depth d = (z_ndc + 1) / 2 is the closed form
      // f (z - n) / (z (f - n)) that depth.hpp inverts.
      const double n = c.clip.near_m, f = c.clip.far_m;
      ASSERT_NEAR((clip.z() / clip.w() + 1.0) * 0.5, f * (z - n) / (z * (f - n)), 1e-12);
    }
  }
  EXPECT_LT(worst, 1e-6) << "largest difference between Eq. 1 and the GL pipeline, px";
}

TEST(GlProjection, RowZeroIsTheTopOfTheWindow) {
  Intrinsics k;
  k.fx = k.fy = 500;
  k.cx = 319.5;
  k.cy = 239.5;
  const ImageSize size{640, 480};
  const Mat4 projection = *gl_projection(k, size, {0.1, 10});
  // The centre of pixel (0, 0) is the top-left pixel: GL window (0.5, 479.5).
  const CameraModel camera = *CameraModel::create(k, size);
  const Vec3 top_left = *camera.unproject(Vec2(0, 0), 2.0);
  const Vec3 window = *clip_to_window(projection, top_left, size);
  EXPECT_NEAR(window.x(), 0.5, 1e-9);
  EXPECT_NEAR(window.y(), 479.5, 1e-9);
  // Camera +y (down) lowers window y; camera +x (right) raises window x.
  const Vec3 centre = *clip_to_window(projection, Vec3(0, 0, 2), size);
  EXPECT_LT(clip_to_window(projection, Vec3(0, 0.2, 2), size)->y(), centre.y());
  EXPECT_GT(clip_to_window(projection, Vec3(0.2, 0, 2), size)->x(), centre.x());
}

TEST(GlProjection, NearAndFarMapToTheEndsOfTheDepthRange) {
  Intrinsics k;
  k.fx = k.fy = 600;
  k.cx = 320;
  k.cy = 240;
  const ClipRange clip{0.25, 12.0};
  const Mat4 projection = *gl_projection(k, {640, 480}, clip);
  EXPECT_NEAR(clip_to_window(projection, Vec3(0, 0, 0.25), {640, 480})->z(), 0.0, 1e-12);
  EXPECT_NEAR(clip_to_window(projection, Vec3(0, 0, 12.0), {640, 480})->z(), 1.0, 1e-12);
  EXPECT_FALSE(clip_to_window(projection, Vec3(0, 0, -1.0), {640, 480}));
}

TEST(GlProjection, WindowAndPixelCoordinatesInvertEachOther) {
  const ImageSize size{800, 600};
  const Vec2 pixel(12.25, 599.0);
  EXPECT_TRUE(window_to_pixel(pixel_to_window(pixel, size), size).isApprox(pixel));
}

TEST(GlProjection, RejectsBadClipRangesAndSizes) {
  Intrinsics k;
  k.fx = k.fy = 600;
  const auto zero_near = gl_projection(k, {640, 480}, {0.0, 10});
  ASSERT_FALSE(zero_near);
  EXPECT_NE(zero_near.error().message.find("near"), std::string::npos);
  EXPECT_FALSE(gl_projection(k, {640, 480}, {2.0, 1.0}));
  EXPECT_FALSE(gl_projection(k, {640, 480}, {1.0, std::numeric_limits<double>::infinity()}));
  EXPECT_FALSE(gl_projection(k, {0, 480}, {0.1, 10}));
}

}  // namespace
}  // namespace arkiosk

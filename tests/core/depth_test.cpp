// Depth-buffer values and camera-space Z, checked against the closed forms of the
// perspective depth mapping and against independent geometry.
#include "arkiosk/core/depth.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace arkiosk {
namespace {

constexpr ClipRange kClip{0.1, 25.0};

TEST(Depth, ClosedFormValues) {
  EXPECT_NEAR(z_to_window_depth(kClip.near_m, kClip), 0.0, 1e-15);
  EXPECT_NEAR(z_to_window_depth(kClip.far_m, kClip), 1.0, 1e-15);
  // Window depth 1/2 is the harmonic mean of near and far: 2 n f / (n + f).
  EXPECT_NEAR(window_depth_to_z(0.5, kClip), 2 * 0.1 * 25.0 / 25.1, 1e-12);
}

TEST(Depth, RoundTripsAcrossTheRange) {
  for (double z = kClip.near_m; z <= kClip.far_m; z *= 1.01) {
    EXPECT_NEAR(window_depth_to_z(z_to_window_depth(z, kClip), kClip), z, 1e-12 * z);
  }
}

TEST(Depth, FixedPointBuffersQuantiseAsTheDerivativePredicts) {
  // dz/dd = z^2 (f - n) / (f n): one step of a b-bit buffer is that over 2^b - 1.
  for (int b : {16, 24, 32}) {
    const DepthBits bits = *depth_bits(b);
    for (double z : {0.5, 1.0, 3.0, 10.0}) {
      const std::uint32_t v = z_to_depth_buffer(z, bits, kClip);
      const double step = depth_buffer_to_z(v + 1, bits, kClip) - depth_buffer_to_z(v, bits, kClip);
      const double predicted = z * z * (kClip.far_m - kClip.near_m) /
                               (kClip.far_m * kClip.near_m) / (std::ldexp(1.0, b) - 1.0);
      EXPECT_NEAR(step / predicted, 1.0, 0.02) << b << " bits at " << z << " m";
      // And the stored value reads back within one step.
      EXPECT_NEAR(depth_buffer_to_z(v, bits, kClip), z, step) << b << " bits at " << z;
    }
  }
  EXPECT_EQ(z_to_depth_buffer(kClip.far_m, DepthBits::b24, kClip), (1u << 24) - 1);
  EXPECT_EQ(z_to_depth_buffer(kClip.far_m, DepthBits::b32, kClip), 0xFFFFFFFFu);
  EXPECT_EQ(z_to_depth_buffer(kClip.near_m, DepthBits::b16, kClip), 0u);
  EXPECT_EQ(z_to_depth_buffer(1000.0, DepthBits::b16, kClip), 65535u);  // beyond far clamps
  EXPECT_EQ(z_to_depth_buffer(-1.0, DepthBits::b16, kClip), 0u);        // behind the eye too
  EXPECT_EQ(z_to_depth_buffer(std::nan(""), DepthBits::b16, kClip), 0u);
}

TEST(Depth, OnlySixteenTwentyFourAndThirtyTwoBitBuffersExist) {
  EXPECT_TRUE(depth_bits(24));
  for (int bad : {0, 8, 25, 33, -16}) {
    auto r = depth_bits(bad);
    ASSERT_FALSE(r) << bad;
    EXPECT_NE(r.error().message.find(std::to_string(bad) + " bits"), std::string::npos);
  }
}

TEST(Depth, ClearedAndInvalidPixelsBecomeNoData) {
  const std::vector<float> buffer = {
      static_cast<float>(z_to_window_depth(2.0, kClip)), 1.0f, std::nanf(""), 0.0f};
  std::vector<float> map(buffer.size(), -1.0f);
  ASSERT_TRUE(window_depths_to_depth_map(buffer, kClip, map));
  EXPECT_NEAR(map[0], 2.0f, 1e-4f);
  EXPECT_EQ(map[1], 0.0f);  // the clear value: nothing was drawn there
  EXPECT_EQ(map[2], 0.0f);
  EXPECT_NEAR(map[3], kClip.near_m, 1e-6);

  std::vector<float> wrong_size(3);
  auto mismatch = window_depths_to_depth_map(buffer, kClip, wrong_size);
  ASSERT_FALSE(mismatch);
  EXPECT_NE(mismatch.error().message.find("4 values"), std::string::npos);
}

TEST(Depth, RayDistanceBecomesDistanceFromTheImagePlane) {
  Intrinsics k;
  k.fx = 500;
  k.fy = 400;
  k.cx = 320;
  k.cy = 240;
  const CameraModel camera = *CameraModel::create(k, {640, 480});
  // On the optical axis Z equals the distance along the ray.
  EXPECT_NEAR(*ray_distance_to_z(camera, Vec2(320, 240), 3.0), 3.0, 1e-12);
  // Off axis, Z = r cos(theta), with theta from the pixel offsets.
  const double tx = (0 - 320) / 500.0, ty = (0 - 240) / 400.0;
  const double cos_theta = 1.0 / std::sqrt(1.0 + tx * tx + ty * ty);
  EXPECT_NEAR(*ray_distance_to_z(camera, Vec2(0, 0), 3.0), 3.0 * cos_theta, 1e-12);
}

}  // namespace
}  // namespace arkiosk

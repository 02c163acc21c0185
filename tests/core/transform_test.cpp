#include "arkiosk/core/transform.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

namespace arkiosk {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Transform, NamesComposeLeftToRight) {
  // T_world_camera * T_camera_object = T_world_object: p_world = T_world_camera * p_camera.
  const Transform T_world_camera =
      make_transform(Quat(Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ())), Vec3(1, 0, 0));
  const Transform T_camera_object = make_transform(Mat3::Identity(), Vec3(0, 0, 2));
  const Vec3 p_object(0.5, 0, 0);
  const Vec3 p_world = (T_world_camera * T_camera_object) * p_object;
  // The object point sits 2 m along camera z and 0.5 m along camera x; the camera is
  // turned 90 degrees about world z, so camera x is world y.
  EXPECT_TRUE(p_world.isApprox(Vec3(1, 0.5, 2), 1e-12)) << p_world.transpose();
  EXPECT_TRUE((T_world_camera.inverse() * p_world).isApprox(T_camera_object * p_object, 1e-12));
}

TEST(Transform, NormalizedQuatRejectsZeroAndNonFinite) {
  auto q = normalized_quat(2, 0, 0, 0);
  ASSERT_TRUE(q);
  EXPECT_NEAR(q->w(), 1.0, 1e-15);
  auto zero = normalized_quat(0, 0, 0, 0);
  ASSERT_FALSE(zero);
  EXPECT_NE(zero.error().message.find("zero or non-finite"), std::string::npos);
  EXPECT_FALSE(normalized_quat(std::nan(""), 0, 0, 1));
  EXPECT_FALSE(normalized_quat(1e308, 1e308, 0, 0));  // overflows to infinity
}

TEST(Transform, RotationVectorsRoundTrip) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 500; ++i) {
    const Vec3 rotvec = Vec3(u(rng), u(rng), u(rng)).normalized() * (3.1 * std::abs(u(rng)));
    const Mat3 r = rotation_from_rotvec(rotvec);
    EXPECT_TRUE(is_rotation(r));
    EXPECT_TRUE(rotvec_from_rotation(r).isApprox(rotvec, 1e-9));
  }
  EXPECT_TRUE(rotation_from_rotvec(Vec3::Zero()).isIdentity());
}

TEST(Transform, AngleBetweenFoldsTheDoubleCover) {
  const Quat a(Eigen::AngleAxisd(0.3, Vec3::UnitX()));
  const Quat b(Eigen::AngleAxisd(0.3 + 0.25, Vec3::UnitX()));
  EXPECT_NEAR(angle_between(a, b), 0.25, 1e-12);
  const Quat minus_b(-b.w(), -b.x(), -b.y(), -b.z());  // the same rotation as b
  EXPECT_NEAR(angle_between(a, minus_b), 0.25, 1e-12);
  EXPECT_NEAR(angle_between(a, a), 0.0, 1e-15);
  // Tiny angles keep their precision (acos of the dot product would return 0 here).
  const Quat c(Eigen::AngleAxisd(0.3 + 1e-9, Vec3::UnitX()));
  EXPECT_NEAR(angle_between(a, c), 1e-9, 1e-15);
}

TEST(Transform, NearestRotationRepairsADriftedMatrix) {
  const Mat3 r = rotation_from_rotvec(Vec3(0.2, -0.4, 1.1));
  Mat3 noisy = r;
  noisy(0, 1) += 1e-3;
  noisy(2, 0) -= 2e-3;
  EXPECT_FALSE(is_rotation(noisy, 1e-6));
  const Mat3 fixed = nearest_rotation(noisy);
  EXPECT_TRUE(is_rotation(fixed, 1e-12));
  EXPECT_LT((fixed - r).norm(), 3e-3);
  // A reflection is turned into a proper rotation, never kept.
  EXPECT_GT(nearest_rotation(-Mat3::Identity()).determinant(), 0.0);
}

TEST(Transform, InterpolateSlerpsRotationAndLerpsTranslation) {
  const Transform a = make_transform(Quat::Identity(), Vec3(0, 0, 0));
  const Transform b = make_transform(Quat(Eigen::AngleAxisd(1.0, Vec3::UnitY())), Vec3(2, 4, 6));
  const Transform mid = interpolate(a, b, 0.5);
  EXPECT_TRUE(mid.translation().isApprox(Vec3(1, 2, 3)));
  EXPECT_NEAR(angle_between(Quat(mid.linear()), Quat::Identity()), 0.5, 1e-12);
  EXPECT_TRUE(interpolate(a, b, 1.0).isApprox(b, 1e-12));
}

}  // namespace
}  // namespace arkiosk

// The stereo rig on an unrectified pair, on the CPU: a textured, tilted plane ray-cast
// through two cameras with different intrinsics and lens distortion, the right one
// 12 cm to the side, toed in 3 degrees and rolled 1 degree. The truth is the plane's
// analytic Z on each original left pixel (rays through OpenCV's undistortPoints, not
// through core's camera model). Matching the raw pair directly must do far worse, so
// the test fails if rectification stops working. And bad rigs are named.
#include "arkiosk/world/stereo_rig.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

namespace arkiosk::world {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const ImageSize kSize{640, 480};

StereoRig turned_rig() {
  StereoRig rig;
  rig.size = kSize;
  rig.left.fx = 520;
  rig.left.fy = 521;
  rig.left.cx = 322.5;
  rig.left.cy = 237.0;
  rig.left.distortion = {-0.12, 0.03, 0.001, -0.0005, 0.0};
  rig.right.fx = 530;
  rig.right.fy = 529;
  rig.right.cx = 316.0;
  rig.right.cy = 243.5;
  rig.right.distortion = {-0.09, 0.015, -0.0008, 0.0006, 0.0};
  // The right camera 12 cm along the left's x, turned toward it and rolled.
  const Mat3 R_left_right = rotation_from_rotvec(Vec3(0, -3.0 * kDeg, 0)) * rotation_from_rotvec(Vec3(0, 0, 1.0 * kDeg));
  rig.T_right_left = make_transform(R_left_right, Vec3(0.12, 0.004, -0.003)).inverse();
  return rig;
}

// A plane n . X = d in the left camera's frame, about 2 m away and tilted, with a
// band-limited value-noise texture fixed to it (6 mm cells, two octaves).
struct Plane {
  Vec3 n = Vec3(0.15, -0.1, 1.0).normalized();
  double d = 2.0 * Vec3(0.15, -0.1, 1.0).normalized().z();
  Vec3 e1 = n.cross(Vec3::UnitY()).normalized(), e2 = n.cross(e1);
  std::vector<float> grid = [] {
    std::mt19937 rng(3);
    std::vector<float> g(1024 * 1024);
    for (float& x : g) x = static_cast<float>(rng() % 256);
    return g;
  }();
  double noise(double a, double b) const {
    const double fa = std::floor(a), fb = std::floor(b);
    const auto at = [&](double i, double j) {
      const auto ii = static_cast<std::size_t>(static_cast<long>(i) & 1023), jj = static_cast<std::size_t>(static_cast<long>(j) & 1023);
      return static_cast<double>(grid[jj * 1024 + ii]);
    };
    const double s = a - fa, t = b - fb;
    return (1 - s) * (1 - t) * at(fa, fb) + s * (1 - t) * at(fa + 1, fb) + (1 - s) * t * at(fa, fb + 1) + s * t * at(fa + 1, fb + 1);
  }
  // Grey level where the ray o + t dir meets the plane; its t (the Z for a unit-z dir).
  std::pair<double, double> cast(const Vec3& o, const Vec3& dir) const {
    const double t = (d - n.dot(o)) / n.dot(dir);
    const Vec3 x = o + t * dir;
    const double a = x.dot(e1) / 0.006, b = x.dot(e2) / 0.006;
    return {0.65 * noise(a, b) + 0.35 * noise(0.31 * a + 500, 0.31 * b + 500), t};
  }
};

cv::Mat camera_matrix(const Intrinsics& k) { return (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1); }

// Each pixel's undistorted unit-z ray in its own camera, from OpenCV.
std::vector<Vec3> rays(const Intrinsics& k) {
  std::vector<cv::Point2d> px, out;
  for (int v = 0; v < kSize.height; ++v)
    for (int u = 0; u < kSize.width; ++u) px.emplace_back(u, v);
  const Distortion& d = k.distortion;
  cv::undistortPoints(px, out, camera_matrix(k), std::vector<double>{d.k1, d.k2, d.p1, d.p2, d.k3}, cv::noArray(),
                      cv::noArray(), cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12));
  std::vector<Vec3> r;
  for (const auto& p : out) r.emplace_back(p.x, p.y, 1.0);
  return r;
}

struct Pair {
  GreyImage left{kSize, {}}, right{kSize, {}};
  DepthMap truth{kSize, {}};
};

Pair render(const StereoRig& rig, const Plane& plane) {
  Pair p;
  const Transform T_left_right = rig.T_right_left.inverse();
  const std::vector<Vec3> left = rays(rig.left), right = rays(rig.right);
  for (std::size_t i = 0; i < left.size(); ++i) {
    const auto [grey, z] = plane.cast(Vec3::Zero(), left[i]);
    p.left.px.push_back(static_cast<std::uint8_t>(std::lround(grey)));
    p.truth.z_m.push_back(static_cast<float>(z));
    const auto [grey_r, t] = plane.cast(T_left_right.translation(), T_left_right.linear() * right[i]);
    p.right.px.push_back(static_cast<std::uint8_t>(std::lround(grey_r)));
  }
  return p;
}

struct Score {
  double coverage = 0, within = 0;  // shares of the truth's pixels
  double median_error = 1;          // of (got - truth) / truth where given: a bias shows here
};

// Over columns [u0, u1) of the image.
Score score(const DepthMap& got, const DepthMap& truth, double tolerance, int u0 = 0, int u1 = kSize.width) {
  std::size_t known = 0, close = 0;
  std::vector<double> errors;
  for (std::size_t i = 0; i < truth.z_m.size(); ++i) {
    const int u = static_cast<int>(i % static_cast<std::size_t>(kSize.width));
    if (u < u0 || u >= u1 || !(truth.z_m[i] > 0)) continue;
    ++known;
    if (!(got.z_m[i] > 0)) continue;
    errors.push_back((got.z_m[i] - truth.z_m[i]) / truth.z_m[i]);
    close += std::abs(errors.back()) <= tolerance;
  }
  Score s{static_cast<double>(errors.size()) / static_cast<double>(known),
          static_cast<double>(close) / static_cast<double>(known)};
  if (!errors.empty()) {
    std::nth_element(errors.begin(), errors.begin() + static_cast<std::ptrdiff_t>(errors.size() / 2), errors.end());
    s.median_error = errors[errors.size() / 2];
  }
  return s;
}

TEST(StereoRig, AnUnrectifiedDistortedPairGivesThePlanesDepthOnTheLeftPixels) {
  const StereoRig rig = turned_rig();
  const Plane plane;
  const Pair pair = render(rig, plane);
  auto rectifier = StereoRectifier::create(rig);
  ASSERT_TRUE(rectifier) << rectifier.error().message;
  // The rectified baseline is the distance between the camera centres.
  EXPECT_NEAR(rectifier->baseline_m(), Vec3(0.12, 0.004, -0.003).norm(), 1e-9);
  StereoOptions o;
  o.min_disparity = 0;
  o.max_disparity = 64;  // the plane's 1.6 to 2.6 m: about 24 to 39 px
  auto depth = rectifier->depth(pair.left, pair.right, o);
  ASSERT_TRUE(depth) << depth.error().message;
  ASSERT_EQ(depth->z_m.size(), pair.truth.z_m.size());
  const Score s = score(*depth, pair.truth, 0.02);

  // The old path: the raw pair straight into semi-global matching.
  auto raw = stereo_disparity(pair.left, pair.right, o);
  ASSERT_TRUE(raw) << raw.error().message;
  const Score r = score(disparity_to_depth(*raw, rig.left.fx, 0.12), pair.truth, 0.02);
  std::printf("rectified (f %.1f px, B %.1f mm): coverage %.1f %%, within 2 %% of the truth %.1f %%, median error %+.3f %%\n",
              rectifier->focal_px(), 1e3 * rectifier->baseline_m(), 100 * s.coverage, 100 * s.within,
              100 * s.median_error);
  std::printf("unrectified, matched directly: coverage %.1f %%, within 2 %% %.1f %%\n", 100 * r.coverage, 100 * r.within);
  // Measured: 91.0 % covered, all of it within 2 %; the raw pair 0.1 %.
  EXPECT_GT(s.coverage, 0.86);
  EXPECT_GT(s.within, 0.86);
  // No bias, and none that grows across the image: the rectified camera is turned about
  // 1.5 degrees from the left one, so its Z (not rotated back) would be about 1 % off,
  // with opposite signs, at the two sides.
  const Score left_side = score(*depth, pair.truth, 0.02, 64, 200), right_side = score(*depth, pair.truth, 0.02, 440, 640);
  std::printf("median error: %+.3f %% on columns 64-199, %+.3f %% on 440-639\n", 100 * left_side.median_error,
              100 * right_side.median_error);
  EXPECT_LT(std::abs(s.median_error), 0.002);
  EXPECT_LT(std::abs(left_side.median_error - right_side.median_error), 0.003);
  EXPECT_LT(r.within, 0.1);
}

TEST(StereoRig, BadRigsAreNamed) {
  const auto refused = [](const StereoRig& rig, const std::string& part, RectifyOptions o = {}) {
    auto r = StereoRectifier::create(rig, o);
    ASSERT_FALSE(r) << part;
    EXPECT_NE(r.error().message.find(part), std::string::npos) << r.error().message;
  };
  StereoRig rig = turned_rig();
  rig.T_right_left = Transform::Identity();
  refused(rig, "a baseline of at least 1 mm");
  rig.T_right_left = make_transform(Quat::Identity(), Vec3(0.12, 0, 0));  // right camera at -x
  refused(rig, "along the left camera's +x");
  rig.T_right_left = make_transform(Quat::Identity(), Vec3(0, -0.12, 0));  // stacked vertically
  refused(rig, "along the left camera's +x");
  const Mat3 turned = rotation_from_rotvec(Vec3(0, 0.7, 0));  // 40 degrees, the centre still at +x
  rig.T_right_left = make_transform(turned, -(turned * Vec3(0.12, 0, 0)));
  refused(rig, "degrees apart");
  rig.T_right_left = make_transform(Quat::Identity(), Vec3(-0.12, std::nan(""), 0));
  refused(rig, "finite and rigid");
  rig.T_right_left.linear() *= 1.1;
  refused(rig, "finite and rigid");
  rig = turned_rig();
  rig.right.fx = 0;
  refused(rig, "right camera");
  rig = turned_rig();
  rig.size = {0, 480};
  refused(rig, "left camera");
  refused(turned_rig(), "alpha", RectifyOptions{1.5});
  // Images that do not fit the rig.
  auto r = StereoRectifier::create(turned_rig());
  ASSERT_TRUE(r);
  const GreyImage small{{320, 240}, std::vector<std::uint8_t>(320 * 240)}, good{kSize, std::vector<std::uint8_t>(640 * 480)};
  auto d = r->depth(small, good, StereoOptions{0, 64});
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().message.find("the left image is 320x240 but the rig's cameras are 640x480"), std::string::npos)
      << d.error().message;
  auto z = r->depth_from_disparity(Disparity{{320, 240}, std::vector<float>(320 * 240)});
  ASSERT_FALSE(z);
  EXPECT_NE(z.error().message.find("disparity map is 320x240"), std::string::npos);
}

}  // namespace
}  // namespace arkiosk::world

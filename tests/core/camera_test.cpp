// The camera model of Eq. 1 against independent truth: the paper's equation written
// out literally, and OpenCV's projectPoints for the distortion extension.
#include "arkiosk/core/camera.hpp"

#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

namespace arkiosk {
namespace {

Intrinsics test_intrinsics() {
  Intrinsics k;
  k.fx = 812.5;
  k.fy = 798.0;
  k.cx = 331.2;
  k.cy = 247.9;
  return k;
}

CameraModel make(const Intrinsics& k, ImageSize size = {640, 480}) {
  auto c = CameraModel::create(k, size);
  EXPECT_TRUE(c.has_value());
  return *c;
}

// A random rotation and a point cloud in front of the camera.
struct Scene {
  Mat3 R;
  Vec3 T;
  std::vector<Vec3> world;
};

Scene random_scene(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Scene s;
  s.R = Eigen::AngleAxisd(0.4 * u(rng), Vec3(u(rng), u(rng), u(rng)).normalized())
            .toRotationMatrix();
  s.T = Vec3(0.1 * u(rng), 0.1 * u(rng), 3.0);
  for (int i = 0; i < 200; ++i) s.world.emplace_back(u(rng), u(rng), u(rng));
  return s;
}

TEST(CameraModel, MatchesEquationOneWrittenAsInThePaper) {
  // Eq. 1: (r - r0)/fu = (r1.p + t1)/(r3.p + t3), (c - c0)/fv = (r2.p + t2)/(r3.p + t3),
  // r = row, c = column. The paper's camera x' runs down the rows, y' along columns.
  const double r0 = 241.0, c0 = 322.5, fu = 790.0, fv = 805.0;
  const CameraModel camera = make(Intrinsics::from_paper(r0, c0, fu, fv));
  std::mt19937 rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    const Scene s = random_scene(rng);
    for (const Vec3& p : s.world) {
      const Vec3 q = s.R * p + s.T;  // the paper's camera coordinates (x', y', z')
      const double row = r0 + fu * q.x() / q.z();
      const double col = c0 + fv * q.y() / q.z();
      // Our camera frame has x along columns and y along rows: (y', x', z').
      const auto pixel = camera.project(Vec3(q.y(), q.x(), q.z()));
      ASSERT_TRUE(pixel);
      EXPECT_NEAR(pixel->x(), col, 1e-9);
      EXPECT_NEAR(pixel->y(), row, 1e-9);
    }
  }
  EXPECT_EQ(camera.intrinsics().paper_r0(), r0);
  EXPECT_EQ(camera.intrinsics().paper_c0(), c0);
  EXPECT_EQ(camera.intrinsics().paper_fu(), fu);
  EXPECT_EQ(camera.intrinsics().paper_fv(), fv);
}

TEST(CameraModel, RowsGrowDownAndColumnsGrowRight) {
  const CameraModel camera = make(test_intrinsics());
  const Vec2 centre = *camera.project(Vec3(0, 0, 2));
  EXPECT_NEAR(centre.x(), 331.2, 1e-12);
  EXPECT_NEAR(centre.y(), 247.9, 1e-12);
  EXPECT_GT(camera.project(Vec3(0, 0.1, 2))->y(), centre.y());  // +y is down
  EXPECT_GT(camera.project(Vec3(0.1, 0, 2))->x(), centre.x());  // +x is right
}

TEST(CameraModel, DistortionMatchesOpenCvProjectPoints) {
  Intrinsics k = test_intrinsics();
  k.distortion = {-0.28, 0.09, 0.0011, -0.0007, -0.012};
  const CameraModel camera = make(k);
  std::mt19937 rng(2);
  const Scene s = random_scene(rng);

  std::vector<cv::Point3d> object;
  for (const Vec3& p : s.world) object.emplace_back(p.x(), p.y(), p.z());
  cv::Mat R(3, 3, CV_64F), rvec;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R.at<double>(i, j) = s.R(i, j);
  cv::Rodrigues(R, rvec);
  const cv::Mat tvec = (cv::Mat_<double>(3, 1) << s.T.x(), s.T.y(), s.T.z());
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const cv::Mat dist = (cv::Mat_<double>(1, 5) << k.distortion.k1, k.distortion.k2,
                        k.distortion.p1, k.distortion.p2, k.distortion.k3);
  std::vector<cv::Point2d> reference;
  cv::projectPoints(object, rvec, tvec, K, dist, reference);

  for (std::size_t i = 0; i < object.size(); ++i) {
    const auto pixel = camera.project(s.R * s.world[i] + s.T);
    ASSERT_TRUE(pixel);
    EXPECT_NEAR(pixel->x(), reference[i].x, 1e-7);
    EXPECT_NEAR(pixel->y(), reference[i].y, 1e-7);
  }
}

TEST(CameraModel, UnprojectInvertsProjectWithDistortion) {
  Intrinsics k = test_intrinsics();
  k.distortion = {-0.25, 0.07, 0.001, -0.0005, 0.0};
  const CameraModel camera = make(k);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 2000; ++i) {
    const Vec2 pixel(u(rng) * 640 - 0.5, u(rng) * 480 - 0.5);
    const double z = 0.3 + 5.0 * u(rng);
    const auto p = camera.unproject(pixel, z);
    ASSERT_TRUE(p) << p.error().message;
    EXPECT_NEAR(p->z(), z, 1e-12);
    const Vec2 back = *camera.project(*p);
    EXPECT_NEAR((back - pixel).norm(), 0.0, 1e-8) << "pixel " << pixel.transpose();
  }
}

TEST(CameraModel, PointsBehindTheCameraDoNotProject) {
  const CameraModel camera = make(test_intrinsics());
  EXPECT_FALSE(camera.project(Vec3(0, 0, 0)));
  EXPECT_FALSE(camera.project(Vec3(0.2, 0.1, -1)));
}

TEST(CameraModel, RejectsBadParametersWithAMessage) {
  Intrinsics k = test_intrinsics();
  k.fx = 0;
  auto bad_focal = CameraModel::create(k, {640, 480});
  ASSERT_FALSE(bad_focal);
  EXPECT_EQ(bad_focal.error().code, Errc::invalid_argument);
  EXPECT_NE(bad_focal.error().message.find("fx=0"), std::string::npos);

  auto bad_size = CameraModel::create(test_intrinsics(), {0, 480});
  ASSERT_FALSE(bad_size);
  EXPECT_NE(bad_size.error().message.find("0x480"), std::string::npos);

  k = test_intrinsics();
  k.cy = std::nan("");
  EXPECT_FALSE(CameraModel::create(k, {640, 480}));

  const CameraModel camera = make(test_intrinsics());
  EXPECT_FALSE(camera.unproject(Vec2(10, 10), 0.0));
  EXPECT_FALSE(camera.unproject(Vec2(10, 10), -1.0));
  EXPECT_FALSE(camera.unproject(Vec2(10, 10), std::numeric_limits<double>::infinity()));
}

TEST(CameraModel, UndistortFailsOutsideTheInvertibleRegion) {
  Intrinsics k = test_intrinsics();
  k.distortion.k1 = -0.5;  // radial factor 1 - 0.5 r^2 folds back beyond r = 0.82
  const CameraModel camera = make(k);
  auto far_out = camera.undistort(Vec2(3.0, 3.0));
  ASSERT_FALSE(far_out);
  EXPECT_EQ(far_out.error().code, Errc::numeric);
  EXPECT_TRUE(camera.undistort(Vec2(0.2, -0.1)));
}

TEST(CameraModel, PointsBeyondTheDistortionFoldDoNotProject) {
  Intrinsics k = test_intrinsics();
  k.distortion.k1 = -0.5;  // x/z = 1.5 has radial factor 1 - 0.5 * 2.25 < 0: it would land
                           // mirrored on the other side of the image
  const CameraModel camera = make(k);
  EXPECT_FALSE(camera.project(Vec3(1.5, 0.0, 1.0)));
  EXPECT_FALSE(camera.project(Vec3(0.7, 0.7, 1.0)));  // past the fold at r = 0.816
  EXPECT_TRUE(camera.project(Vec3(0.3, -0.2, 1.0)));
}

TEST(CameraModel, ContainsUsesPixelEdges) {
  const CameraModel camera = make(test_intrinsics(), {4, 3});
  EXPECT_TRUE(camera.contains(Vec2(-0.5, -0.5)));
  EXPECT_TRUE(camera.contains(Vec2(3.49, 2.49)));
  EXPECT_FALSE(camera.contains(Vec2(3.5, 1)));
  EXPECT_FALSE(camera.contains(Vec2(1, -0.51)));
}

}  // namespace
}  // namespace arkiosk

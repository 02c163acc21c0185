// Camera calibration against independent truth: OpenCV's calibrateCamera on the same
// corners of Debian's real chessboard images (opencv-doc), synthetic rigs with known
// parameters, and ChArUco boards rendered through a known camera.
#include "arkiosk/calib/camera_calibration.hpp"

#include <filesystem>
#include <random>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace arkiosk::calib {
namespace {

const std::filesystem::path kOpenCvData = "/usr/share/doc/opencv-doc/examples/data";

std::vector<CalibrationView> left_views(ImageSize& size) {
  std::vector<CalibrationView> views;
  for (int i = 1; i <= 14; ++i) {
    const auto path = kOpenCvData / fmt::format("left{:02d}.jpg", i);
    if (i == 10) continue;  // opencv-doc ships no left10
    auto d = detect_target(path, TargetSpec{});
    EXPECT_TRUE(d) << path << ": " << (d ? "" : d.error().message)
                   << " (scripts/setup installs opencv-doc)";
    if (!d) continue;
    EXPECT_TRUE(d->found) << path;
    if (d->found) views.push_back(d->view);
    size = d->size;
  }
  return views;
}

struct OpenCvResult {
  cv::Mat k, dist, stddev;
  double rms = 0;
  std::vector<double> per_view;
};

OpenCvResult opencv_calibrate(const std::vector<CalibrationView>& views, ImageSize size, int flags) {
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  for (const auto& v : views) {
    object.emplace_back();
    image.emplace_back();
    for (const auto& p : v.points) {
      object.back().emplace_back(static_cast<float>(p.point.x()), static_cast<float>(p.point.y()), 0.0f);
      image.back().emplace_back(static_cast<float>(p.pixel.x()), static_cast<float>(p.pixel.y()));
    }
  }
  OpenCvResult r;
  r.k = cv::Mat::eye(3, 3, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat stddev_extrinsic, per_view;
  r.rms = cv::calibrateCamera(object, image, cv::Size(size.width, size.height), r.k, r.dist, rvecs,
                              tvecs, r.stddev, stddev_extrinsic, per_view, flags);
  for (int i = 0; i < per_view.rows; ++i) r.per_view.push_back(per_view.at<double>(i));
  return r;
}

void expect_matches_opencv(const CameraCalibration& ours, const OpenCvResult& cv) {
  EXPECT_NEAR(ours.intrinsics.fx, cv.k.at<double>(0, 0), 1.0);
  EXPECT_NEAR(ours.intrinsics.fy, cv.k.at<double>(1, 1), 1.0);
  EXPECT_NEAR(ours.intrinsics.cx, cv.k.at<double>(0, 2), 1.0);
  EXPECT_NEAR(ours.intrinsics.cy, cv.k.at<double>(1, 2), 1.0);
  EXPECT_LE(ours.rms_px, cv.rms + 0.01);
  ASSERT_EQ(ours.views.size(), cv.per_view.size());
  for (std::size_t i = 0; i < ours.views.size(); ++i)
    EXPECT_NEAR(ours.views[i].rms_px, cv.per_view[i], 0.02) << ours.views[i].name;
  std::printf("ours   fx %.3f fy %.3f cx %.3f cy %.3f rms %.4f\n", ours.intrinsics.fx,
              ours.intrinsics.fy, ours.intrinsics.cx, ours.intrinsics.cy, ours.rms_px);
  std::printf("opencv fx %.3f fy %.3f cx %.3f cy %.3f rms %.4f\n", cv.k.at<double>(0, 0),
              cv.k.at<double>(1, 1), cv.k.at<double>(0, 2), cv.k.at<double>(1, 2), cv.rms);
}

TEST(PlanarCalibration, MatchesOpenCvOnTheRealChessboardImages) {
  ImageSize size;
  const auto views = left_views(size);
  ASSERT_EQ(views.size(), 13u);
  const auto ours = calibrate_planar(views, size);
  ASSERT_TRUE(ours) << ours.error().message;
  const auto cv = opencv_calibrate(views, size, 0);
  expect_matches_opencv(*ours, cv);
  EXPECT_EQ(ours->verdict, CalibrationVerdict::ok) << ours->message;
  // Ceres' covariance, scaled by the residual variance, against OpenCV's deviations.
  // OpenCV divides the squared error by (points - parameters) where the residuals number
  // 2 x points, so its deviations come out sqrt(2) larger; the single-view test below
  // shows that ours are the true spread.
  EXPECT_NEAR(ours->stddev.fx * std::sqrt(2.0), cv.stddev.at<double>(0), 0.1 * cv.stddev.at<double>(0));
  EXPECT_NEAR(ours->stddev.cx * std::sqrt(2.0), cv.stddev.at<double>(2), 0.1 * cv.stddev.at<double>(2));
  std::printf("stddev fx %.3f (opencv %.3f), cx %.3f (opencv %.3f)\n", ours->stddev.fx,
              cv.stddev.at<double>(0), ours->stddev.cx, cv.stddev.at<double>(2));
  // left02 and only left02 is the outlier, and the warning names it.
  for (const auto& v : ours->views) EXPECT_EQ(v.outlier, v.name == "left02.jpg") << v.name;
  bool named = false;
  for (const auto& w : ours->warnings) named |= w.find("outlier view: left02.jpg") != std::string::npos;
  EXPECT_TRUE(named);
  EXPECT_GT(ours->max_px, ours->rms_px);
  EXPECT_EQ(ours->views[ours->max_view].points, 54u);
}

TEST(PlanarCalibration, FixedAspectMatchesOpenCvAndTheStoredReference) {
  ImageSize size;
  const auto views = left_views(size);
  CameraCalibrationOptions options;
  options.fix_aspect = true;
  const auto ours = calibrate_planar(views, size, options);
  ASSERT_TRUE(ours) << ours.error().message;
  EXPECT_DOUBLE_EQ(ours->intrinsics.fx, ours->intrinsics.fy);
  expect_matches_opencv(*ours, opencv_calibrate(views, size, cv::CALIB_FIX_ASPECT_RATIO));
  // left_intrinsics.yml, written by OpenCV's own sample on these images.
  cv::FileStorage stored((kOpenCvData / "left_intrinsics.yml").string(), cv::FileStorage::READ);
  ASSERT_TRUE(stored.isOpened());
  cv::Mat k;
  stored["camera_matrix"] >> k;
  EXPECT_NEAR(ours->intrinsics.fx, k.at<double>(0, 0), 2.0);
  EXPECT_NEAR(ours->intrinsics.cx, k.at<double>(0, 2), 2.0);
  EXPECT_NEAR(ours->intrinsics.cy, k.at<double>(1, 2), 2.0);
}

TEST(PlanarCalibration, RefusesTooFewViewsAndWarnsBelowTen) {
  ImageSize size;
  auto views = left_views(size);
  views.resize(2);
  auto r = calibrate_planar(views, size);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("too few views: 2"), std::string::npos) << r.error().message;
  views = left_views(size);
  views.resize(5);
  r = calibrate_planar(views, size);
  ASSERT_TRUE(r) << r.error().message;
  bool warned = false;
  for (const auto& w : r->warnings) warned |= w.find("too few views: 5 used") != std::string::npos;
  EXPECT_TRUE(warned);
}

// A rig of three orthogonal 30x30 grids (the inside of a box corner, 45 cm a side), like
// the paper's calibration object, seen by a known camera.
struct Rig {
  Intrinsics k;
  Transform T_camera_world;
  std::vector<Vec3> points;
};

Rig make_rig() {
  Rig rig;
  rig.k.fx = 812.0;
  rig.k.fy = 790.0;
  rig.k.cx = 331.5;
  rig.k.cy = 247.25;
  for (int a = 1; a <= 30; ++a)
    for (int b = 1; b <= 30; ++b) {
      rig.points.emplace_back(0.015 * a, 0.015 * b, 0.0);
      rig.points.emplace_back(0.015 * a, 0.0, 0.015 * b);
      rig.points.emplace_back(0.0, 0.015 * a, 0.015 * b);
    }
  // Looking into the corner from about 0.9 m, so the rig fills most of the image.
  const Vec3 target(0.17, 0.17, 0.17), eye = target + 1.5 * Vec3(1.0, 0.92, 1.0).normalized();
  const Vec3 z = (target - eye).normalized();
  const Vec3 x = z.cross(Vec3(0, 0, 1)).normalized();
  const Vec3 y = z.cross(x);
  Mat3 r_world_camera;
  r_world_camera << x, y, z;
  rig.T_camera_world = make_transform(r_world_camera, eye).inverse();
  return rig;
}

std::vector<PointPixel> observe(const Rig& rig, double noise_px, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, noise_px);
  std::vector<PointPixel> out;
  for (const Vec3& p : rig.points) {
    const Vec3 c = rig.T_camera_world * p;
    const Vec2 px(rig.k.fx * c.x() / c.z() + rig.k.cx, rig.k.fy * c.y() / c.z() + rig.k.cy);
    out.push_back({p, px + Vec2(noise(rng), noise(rng))});
  }
  return out;
}

TEST(SingleViewCalibration, RecoversANonCoplanarRigWithin_0_5PercentAnd1Px) {
  const Rig rig = make_rig();
  CameraCalibrationOptions options;
  options.distortion_terms = 0;
  std::mt19937 rng(7);
  double worst_f = 0, worst_c = 0, z2 = 0;
  Intrinsics last_stddev;
  const int trials = 20;
  for (int trial = 0; trial < trials; ++trial) {
    const auto obs = observe(rig, 0.3, rng);
    for (const auto& o : obs) ASSERT_TRUE(o.pixel.x() > 0 && o.pixel.x() < 640 && o.pixel.y() > 0 && o.pixel.y() < 480) << o.pixel.transpose();
    const auto r = calibrate_single_view(obs, {640, 480}, options);
    ASSERT_TRUE(r) << r.error().message;
    const auto& k = r->intrinsics;
    worst_f = std::max({worst_f, std::abs(k.fx / rig.k.fx - 1), std::abs(k.fy / rig.k.fy - 1)});
    worst_c = std::max({worst_c, std::abs(k.cx - rig.k.cx), std::abs(k.cy - rig.k.cy)});
    EXPECT_NEAR(r->rms_px, 0.3 * std::sqrt(2.0), 0.08);
    z2 += std::pow((k.fx - rig.k.fx) / r->stddev.fx, 2);
    last_stddev = r->stddev;
    EXPECT_TRUE(is_rotation(r->views[0].T_camera_view.linear(), 1e-12));  // the manifold
    const Transform delta = r->views[0].T_camera_view * rig.T_camera_world.inverse();
    EXPECT_LT(delta.translation().norm(), 0.01);
  }
  std::printf("stddev of fx %.3f px, cx %.3f px\n", last_stddev.fx, last_stddev.cx);
  std::printf("worst focal error %.3f %%, worst principal point error %.3f px, "
              "focal error / stddev RMS %.2f\n",
              100 * worst_f, worst_c, std::sqrt(z2 / trials));
  EXPECT_LT(worst_f, 0.005);
  EXPECT_LT(worst_c, 1.0);
  // The reported standard deviation is the real one (the normalised error has unit RMS).
  EXPECT_GT(std::sqrt(z2 / trials), 0.6);
  EXPECT_LT(std::sqrt(z2 / trials), 1.5);
}

TEST(SingleViewCalibration, RefusesCoplanarCollinearTooFewAndBadPoints) {
  const Rig rig = make_rig();
  std::mt19937 rng(1);
  auto obs = observe(rig, 0.0, rng);
  std::vector<PointPixel> plane;
  for (const auto& o : obs)
    if (o.point.z() == 0.0) plane.push_back(o);
  auto r = calibrate_single_view(plane, {640, 480});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("coplanar"), std::string::npos) << r.error().message;

  std::vector<PointPixel> line;
  for (const auto& o : obs)
    if (o.point.y() == 0.0 && o.point.z() == 0.015) line.push_back(o);
  ASSERT_GE(line.size(), 6u);
  r = calibrate_single_view(line, {640, 480});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("collinear"), std::string::npos) << r.error().message;

  r = calibrate_single_view(std::span(obs).first(5), {640, 480});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("too few points: 5"), std::string::npos);
  CameraCalibrationOptions five_terms;
  five_terms.distortion_terms = 5;  // 15 unknowns: 12 points would fit exactly
  r = calibrate_single_view(std::span(obs).first(12), {640, 480}, five_terms);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("has 15 unknowns and needs at least 15 points"), std::string::npos)
      << r.error().message;

  auto bad = obs;
  bad[3].pixel.x() = std::nan("");
  r = calibrate_single_view(bad, {640, 480});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("pixel 4 is not finite"), std::string::npos) << r.error().message;

  bad = obs;
  bad[9].point = bad[2].point;
  r = calibrate_single_view(bad, {640, 480});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("points 3 and 10 are the same"), std::string::npos) << r.error().message;
}

TEST(SingleViewCalibration, PointsInTheMiddleOfTheImageOnlyWarnOfPoorCoverage) {
  const Rig rig = make_rig();
  std::mt19937 rng(2);
  const auto obs = observe(rig, 0.3, rng);
  CameraCalibrationOptions options;
  options.distortion_terms = 0;
  auto all = calibrate_single_view(obs, {640, 480}, options);
  ASSERT_TRUE(all) << all.error().message;
  std::vector<PointPixel> corner;
  for (const auto& o : obs)
    if ((o.pixel - Vec2(320, 240)).norm() < 110) corner.push_back(o);  // around the box's corner
  auto some = calibrate_single_view(corner, {640, 480}, options);
  ASSERT_TRUE(some) << some.error().message;
  std::printf("coverage: %.2f with every point, %.2f with those near the centre\n", all->coverage, some->coverage);
  EXPECT_GT(all->coverage, 0.5);
  EXPECT_LT(some->coverage, 0.5);
  const auto warned = [](const CameraCalibration& c) {
    for (const auto& w : c.warnings)
      if (w.find("poor coverage of the image") != std::string::npos) return true;
    return false;
  };
  EXPECT_FALSE(warned(*all));
  EXPECT_TRUE(warned(*some));
}

TEST(SingleViewCalibration, AMismatchedPixelFailsTheRmsGate) {
  const Rig rig = make_rig();
  std::mt19937 rng(3);
  auto obs = observe(rig, 0.3, rng);
  std::swap(obs[0].pixel, obs[1000].pixel);  // two picks assigned to the wrong points
  std::swap(obs[20].pixel, obs[600].pixel);
  CameraCalibrationOptions options;
  options.distortion_terms = 0;
  const auto r = calibrate_single_view(obs, {640, 480}, options);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->verdict, CalibrationVerdict::error_too_high) << r->message;
}

// A ChArUco board rendered through a known pinhole camera: each view is the board image
// warped by the homography K [r1 r2 t] (board metres -> pixels).
TEST(PlanarCalibration, ChArUcoBoardsRenderedThroughAKnownCamera) {
  const int squares_x = 7, squares_y = 5;
  const double square = 0.04, marker = 0.03;
  const double px_per_m = 4000;  // board texture resolution
  const auto dictionary = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  const auto board = cv::aruco::CharucoBoard::create(squares_x, squares_y, static_cast<float>(square),
                                                     static_cast<float>(marker), dictionary);
  cv::Mat texture;
  board->draw(cv::Size(static_cast<int>(squares_x * square * px_per_m),
                       static_cast<int>(squares_y * square * px_per_m)),
              texture, 0, 1);
  Mat3 k;
  k << 700, 0, 322, 0, 700, 238, 0, 0, 1;
  const auto dir = std::filesystem::temp_directory_path() / ("arkiosk-charuco-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::vector<CalibrationView> views;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> tilt(-0.5, 0.5), shift(-0.06, 0.06);
  TargetSpec spec;
  spec.kind = TargetSpec::Kind::charuco;
  spec.columns = squares_x;
  spec.rows = squares_y;
  spec.square_m = square;
  spec.marker_m = marker;
  for (int v = 0; v < 12; ++v) {
    const Mat3 r = rotation_from_rotvec(Vec3(tilt(rng), tilt(rng), 0.2 * tilt(rng)));
    const Vec3 centre(squares_x * square / 2, squares_y * square / 2, 0);
    const Vec3 t = Vec3(shift(rng), shift(rng), 0.55) - r * centre;
    Mat3 h;
    h << r.col(0), r.col(1), t;
    // Rendered 4x oversized, then averaged down (area), so edges are anti-aliased as a
    // lens and sensor would leave them: low-res pixel u covers high-res 4u .. 4u+3.
    Mat3 upscale;
    upscale << 4, 0, 1.5, 0, 4, 1.5, 0, 0, 1;
    h = upscale * k * h;
    // Texture pixel (col, row) is board point ((col + 0.5) / px_per_m, ...).
    Mat3 texture_to_board;
    texture_to_board << 1 / px_per_m, 0, 0.5 / px_per_m, 0, 1 / px_per_m, 0.5 / px_per_m, 0, 0, 1;
    const Mat3 hm = h * texture_to_board;
    cv::Mat hcv(3, 3, CV_64F);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) hcv.at<double>(i, j) = hm(i, j);
    cv::Mat large, image;
    cv::warpPerspective(texture, large, hcv, cv::Size(2560, 1920), cv::INTER_LINEAR,
                        cv::BORDER_CONSTANT, cv::Scalar(128));
    cv::resize(large, image, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
    const auto file = dir / fmt::format("view{:02d}.png", v);
    ASSERT_TRUE(cv::imwrite(file.string(), image));
    auto d = detect_target(file, spec);
    ASSERT_TRUE(d) << d.error().message;
    if (d->found) views.push_back(d->view);
  }
  std::filesystem::remove_all(dir);
  ASSERT_GE(views.size(), 10u);
  CameraCalibrationOptions options;
  options.distortion_terms = 0;
  const auto r = calibrate_planar(views, {640, 480}, options);
  ASSERT_TRUE(r) << r.error().message;
  std::printf("charuco: %zu views, fx %.2f fy %.2f cx %.2f cy %.2f rms %.3f px\n", views.size(),
              r->intrinsics.fx, r->intrinsics.fy, r->intrinsics.cx, r->intrinsics.cy, r->rms_px);
  EXPECT_NEAR(r->intrinsics.fx, 700, 3.5);
  EXPECT_NEAR(r->intrinsics.fy, 700, 3.5);
  EXPECT_NEAR(r->intrinsics.cx, 322, 2.0);
  EXPECT_NEAR(r->intrinsics.cy, 238, 2.0);
  EXPECT_LT(r->rms_px, 0.5);
}

TEST(TargetDetection, BadInputsSayWhatIsWrong) {
  auto d = detect_target("/nonexistent/left01.jpg", TargetSpec{});
  ASSERT_FALSE(d);
  EXPECT_EQ(d.error().code, Errc::not_found);
  d = detect_target(kOpenCvData / "left_intrinsics.yml", TargetSpec{});
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().message.find("cannot read it as an image"), std::string::npos);
  TargetSpec charuco;
  charuco.kind = TargetSpec::Kind::charuco;
  charuco.marker_m = 0.02;
  charuco.dictionary = "DICT_9X9_1";
  d = detect_target(kOpenCvData / "left01.jpg", charuco);
  ASSERT_FALSE(d);
  EXPECT_NE(d.error().message.find("unknown ArUco dictionary 'DICT_9X9_1'"), std::string::npos);
  d = detect_target(kOpenCvData / "left01.jpg", TargetSpec{TargetSpec::Kind::chessboard, 7, 4, 0.025});
  ASSERT_TRUE(d);
  EXPECT_FALSE(d->found);  // a 9x6 board is not a 7x4 one
  EXPECT_FALSE(parse_board_size("9x"));
  EXPECT_FALSE(parse_board_size("1x6"));
  EXPECT_EQ(*parse_board_size("9x6"), std::pair(9, 6));
}

}  // namespace
}  // namespace arkiosk::calib

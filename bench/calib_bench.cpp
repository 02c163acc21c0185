// Each calibration solve against OpenCV (or the closed form) on the same data:
// the planar path vs cv::calibrateCamera on Debian's chessboard corners, the single view
// vs cv::calibrateCamera with an intrinsic guess, PnP vs cv::solvePnP, registration vs
// Eigen's bare Umeyama, pivot vs a plain cv::solve of the stacked system, the robust pivot
// (least median of squares, then Ceres) vs the plain fit on a recording a quarter bad.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <opencv2/calib3d.hpp>

#include "arkiosk/calib/camera_calibration.hpp"
#include "arkiosk/calib/image_registration.hpp"
#include "arkiosk/calib/input_files.hpp"
#include "arkiosk/calib/pivot.hpp"
#include "arkiosk/calib/point_registration.hpp"

namespace arkiosk::calib {
namespace {

struct Corners {
  std::vector<CalibrationView> views;
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  ImageSize size;
};

const Corners& chessboard() {
  static const Corners c = [] {
    Corners out;
    for (int i = 1; i <= 14; ++i) {
      auto d = detect_target(fmt::format("/usr/share/doc/opencv-doc/examples/data/left{:02d}.jpg", i), {});
      if (!d || !d->found) continue;
      out.size = d->size;
      out.object.emplace_back();
      out.image.emplace_back();
      for (const auto& p : d->view.points) {
        out.object.back().emplace_back(static_cast<float>(p.point.x()), static_cast<float>(p.point.y()), 0.f);
        out.image.back().emplace_back(static_cast<float>(p.pixel.x()), static_cast<float>(p.pixel.y()));
      }
      out.views.push_back(d->view);
    }
    return out;
  }();
  return c;
}

void Planar_arkiosk(benchmark::State& state) {
  const Corners& c = chessboard();
  if (c.views.size() < 3) return state.SkipWithError("opencv-doc's images are missing");
  for (auto _ : state) benchmark::DoNotOptimize(calibrate_planar(c.views, c.size));
}

void Planar_opencv(benchmark::State& state) {
  const Corners& c = chessboard();
  if (c.views.size() < 3) return state.SkipWithError("opencv-doc's images are missing");
  for (auto _ : state) {
    cv::Mat k, dist;
    std::vector<cv::Mat> r, t;
    benchmark::DoNotOptimize(cv::calibrateCamera(c.object, c.image, cv::Size(c.size.width, c.size.height), k, dist, r, t));
  }
}

// The paper's single view: three 12x12 grids seen from 1.3 m, 0.3 px noise.
struct Rig {
  std::vector<PointPixel> points;
  Intrinsics k;
};

const Rig& rig() {
  static const Rig r = [] {
    Rig out;
    out.k.fx = 812;
    out.k.fy = 790;
    out.k.cx = 331.5;
    out.k.cy = 247.25;
    const Transform T = make_transform(rotation_from_rotvec(Vec3(-2.0, 0.6, 0.5)), Vec3(0.0, 0.05, 1.3));
    std::mt19937 rng(1);
    std::normal_distribution<double> noise(0, 0.3);
    for (int a = 1; a <= 12; ++a)
      for (int b = 1; b <= 12; ++b)
        for (const Vec3& p : {Vec3(0.02 * a, 0.02 * b, 0), Vec3(0.02 * a, 0, 0.02 * b), Vec3(0, 0.02 * a, 0.02 * b)}) {
          const Vec3 c = T * p;
          out.points.push_back({p, Vec2(out.k.fx * c.x() / c.z() + out.k.cx + noise(rng),
                                        out.k.fy * c.y() / c.z() + out.k.cy + noise(rng))});
        }
    return out;
  }();
  return r;
}

void SingleView_arkiosk(benchmark::State& state) {
  CameraCalibrationOptions options;
  options.distortion_terms = 0;
  for (auto _ : state) benchmark::DoNotOptimize(calibrate_single_view(rig().points, {640, 480}, options));
}

void SingleView_opencv(benchmark::State& state) {
  // OpenCV needs an intrinsic guess for a non-planar view: the nominal 60 deg camera.
  std::vector<std::vector<cv::Point3f>> object(1);
  std::vector<std::vector<cv::Point2f>> image(1);
  for (const auto& p : rig().points) {
    object[0].emplace_back(static_cast<float>(p.point.x()), static_cast<float>(p.point.y()), static_cast<float>(p.point.z()));
    image[0].emplace_back(static_cast<float>(p.pixel.x()), static_cast<float>(p.pixel.y()));
  }
  const int flags = cv::CALIB_USE_INTRINSIC_GUESS | cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K1 |
                    cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3;
  for (auto _ : state) {
    cv::Mat k = (cv::Mat_<double>(3, 3) << 554, 0, 320, 0, 554, 240, 0, 0, 1), dist;
    std::vector<cv::Mat> r, t;
    benchmark::DoNotOptimize(cv::calibrateCamera(object, image, cv::Size(640, 480), k, dist, r, t, flags));
  }
}

struct PnpData {
  std::vector<PointPixel> landmarks;
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
};

PnpData pnp_data(const std::vector<Vec3>& model) {
  const CameraModel camera = *CameraModel::create(rig().k, {640, 480});
  const Transform T = make_transform(rotation_from_rotvec(Vec3(0.3, 0.2, 0.1)), Vec3(0.02, -0.01, 0.7));
  PnpData d;
  std::mt19937 rng(2);
  std::normal_distribution<double> noise(0, 0.2);
  for (const Vec3& p : model) {
    const Vec2 px = *camera.project(T * p) + Vec2(noise(rng), noise(rng));
    d.landmarks.push_back({p, px});
    d.object.emplace_back(p.x(), p.y(), p.z());
    d.image.emplace_back(px.x(), px.y());
  }
  return d;
}

const std::vector<Vec3> kObject = {{0, 0, 0}, {0.2, 0, 0}, {0, 0.15, 0}, {0, 0, 0.1}, {0.18, 0.14, 0.02}, {0.05, 0.12, 0.09}};
const std::vector<Vec3> kSquare = {{0, 0, 0}, {0.1, 0, 0}, {0.1, 0.1, 0}, {0, 0.1, 0}};

void Pnp_arkiosk(benchmark::State& state) {
  const CameraModel camera = *CameraModel::create(rig().k, {640, 480});
  const PnpData d = pnp_data(kObject);
  for (auto _ : state) benchmark::DoNotOptimize(register_image(d.landmarks, camera));
}

void Pnp_opencv(benchmark::State& state) {
  const PnpData d = pnp_data(kObject);
  const cv::Matx33d k(812, 0, 331.5, 0, 790, 247.25, 0, 0, 1);
  for (auto _ : state) {
    cv::Mat r, t;
    benchmark::DoNotOptimize(cv::solvePnP(d.object, d.image, k, cv::noArray(), r, t));
  }
}

void PnpPlanar_arkiosk(benchmark::State& state) {
  const CameraModel camera = *CameraModel::create(rig().k, {640, 480});
  const PnpData d = pnp_data(kSquare);
  for (auto _ : state) benchmark::DoNotOptimize(register_image(d.landmarks, camera));
}

void PnpPlanar_opencv(benchmark::State& state) {
  const PnpData d = pnp_data(kSquare);
  const cv::Matx33d k(812, 0, 331.5, 0, 790, 247.25, 0, 0, 1);
  for (auto _ : state) {
    std::vector<cv::Mat> r, t;
    benchmark::DoNotOptimize(cv::solvePnPGeneric(d.object, d.image, k, cv::noArray(), r, t, false, cv::SOLVEPNP_IPPE));
  }
}

std::pair<std::vector<Vec3>, std::vector<Vec3>> landmark_pairs() {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.0003);
  const Transform T = make_transform(rotation_from_rotvec(Vec3(0.4, -0.3, 0.9)), Vec3(0.5, -0.2, 0.8));
  std::vector<Vec3> world;
  for (const Vec3& p : kObject) world.push_back(T * p + Vec3(noise(rng), noise(rng), noise(rng)));
  return {kObject, world};
}

void Registration_arkiosk(benchmark::State& state) {
  const auto [model, world] = landmark_pairs();
  for (auto _ : state) benchmark::DoNotOptimize(register_points(model, world));
}

// Eight landmarks, one touched 20 mm off: robust mode names and leaves it out; the
// baseline is the plain fit of the same eight (which keeps it).
std::pair<std::vector<Vec3>, std::vector<Vec3>> landmark_pairs_one_wrong() {
  auto [model, world] = landmark_pairs();
  model.push_back({0.1, 0.05, 0.12});
  model.push_back({0.15, 0.02, 0.06});
  const Transform T = make_transform(rotation_from_rotvec(Vec3(0.4, -0.3, 0.9)), Vec3(0.5, -0.2, 0.8));
  world.push_back(T * model[6]);
  world.push_back(T * model[7]);
  world[2] += Vec3(0.02, 0, 0);
  return {model, world};
}

void RegistrationRobust_arkiosk(benchmark::State& state) {
  const auto [model, world] = landmark_pairs_one_wrong();
  PointRegistrationOptions options;
  options.robust = true;
  for (auto _ : state) benchmark::DoNotOptimize(register_points(model, world, {}, options));
}

void RegistrationRobust_plain(benchmark::State& state) {
  const auto [model, world] = landmark_pairs_one_wrong();
  for (auto _ : state) benchmark::DoNotOptimize(register_points(model, world));
}

void Registration_umeyama(benchmark::State& state) {
  const auto [model, world] = landmark_pairs();
  Eigen::Matrix3Xd src(3, 6), dst(3, 6);
  for (int i = 0; i < 6; ++i) {
    src.col(i) = model[static_cast<std::size_t>(i)];
    dst.col(i) = world[static_cast<std::size_t>(i)];
  }
  for (auto _ : state) benchmark::DoNotOptimize(Eigen::umeyama(src, dst, false));
}

const std::vector<Transform>& pivot_poses() {
  static const std::vector<Transform> poses =
      *load_poses(ARKIOSK_PIVOT_DATA "/pivotCalibrationData.txt", 1e-3);
  return poses;
}

void Pivot_arkiosk(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(calibrate_pivot(pivot_poses()));
}

void Pivot_opencv(benchmark::State& state) {
  const auto& poses = pivot_poses();
  for (auto _ : state) {
    cv::Mat a(static_cast<int>(3 * poses.size()), 6, CV_64F), b(static_cast<int>(3 * poses.size()), 1, CV_64F), x;
    for (std::size_t i = 0; i < poses.size(); ++i)
      for (int r = 0; r < 3; ++r) {
        const int row = static_cast<int>(3 * i) + r;
        for (int c = 0; c < 3; ++c) {
          a.at<double>(row, c) = poses[i].linear()(r, c);
          a.at<double>(row, 3 + c) = r == c ? -1.0 : 0.0;
        }
        b.at<double>(row) = -poses[i].translation()(r);
      }
    benchmark::DoNotOptimize(cv::solve(a, b, x, cv::DECOMP_SVD));
  }
}

// 500 poses swung 40 degrees about a pivot, 0.25 mm of noise, a quarter of them moved by
// up to 40 mm a side: what --robust and the field flow solve.
const std::vector<Transform>& bad_pivot_poses() {
  static const std::vector<Transform> poses = [] {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::normal_distribution<double> noise(0.0, 0.25e-3);
    const Vec3 tip(0.01, -0.005, 0.16), pivot(0.1, 0.2, -1.0);
    std::vector<Transform> out;
    for (int i = 0; i < 500; ++i) {
      const Mat3 R = rotation_from_rotvec(Vec3(u(rng), u(rng), u(rng)).normalized() * (40.0 * std::abs(u(rng)) * M_PI / 180.0));
      Vec3 t = pivot - R * tip + Vec3(noise(rng), noise(rng), noise(rng));
      if (i % 4 == 0) t += 0.040 * Vec3(u(rng), u(rng), u(rng));
      out.push_back(make_transform(R, t));
    }
    return out;
  }();
  return poses;
}

void PivotRobust_arkiosk(benchmark::State& state) {
  PivotOptions robust;
  robust.robust = true;
  for (auto _ : state) benchmark::DoNotOptimize(calibrate_pivot(bad_pivot_poses(), robust));
}

// Today's default, the plain least-squares fit, on the same poses (it fails them).
void PivotRobust_plain(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(calibrate_pivot(bad_pivot_poses()));
}

BENCHMARK(Planar_arkiosk)->Name("calibrate_planar_13_views/arkiosk")->Unit(benchmark::kMillisecond);
BENCHMARK(Planar_opencv)->Name("calibrate_planar_13_views/baseline")->Unit(benchmark::kMillisecond);
BENCHMARK(SingleView_arkiosk)->Name("calibrate_single_view_432/arkiosk");
BENCHMARK(SingleView_opencv)->Name("calibrate_single_view_432/baseline");
BENCHMARK(Pnp_arkiosk)->Name("register_image_6/arkiosk");
BENCHMARK(Pnp_opencv)->Name("register_image_6/baseline");
BENCHMARK(PnpPlanar_arkiosk)->Name("register_image_planar_4/arkiosk");
BENCHMARK(PnpPlanar_opencv)->Name("register_image_planar_4/baseline");
BENCHMARK(Registration_arkiosk)->Name("register_points_6/arkiosk");
BENCHMARK(Registration_umeyama)->Name("register_points_6/baseline");
BENCHMARK(RegistrationRobust_arkiosk)->Name("register_points_robust_8/arkiosk");
BENCHMARK(RegistrationRobust_plain)->Name("register_points_robust_8/baseline");
BENCHMARK(Pivot_arkiosk)->Name("calibrate_pivot_481/arkiosk");
BENCHMARK(Pivot_opencv)->Name("calibrate_pivot_481/baseline");
BENCHMARK(PivotRobust_arkiosk)->Name("calibrate_pivot_robust_500/arkiosk")->Unit(benchmark::kMillisecond);
BENCHMARK(PivotRobust_plain)->Name("calibrate_pivot_robust_500/baseline")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace arkiosk::calib

// host/core's per-frame and per-sample maths against OpenCV, and the state store's
// durable save against a plain write (the price of fsync).
#include <benchmark/benchmark.h>

#include <fcntl.h>
#include <random>
#include <unistd.h>
#include <vector>

#include <opencv2/calib3d.hpp>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/depth.hpp"
#include "arkiosk/core/state_store.hpp"

namespace arkiosk {
namespace {

constexpr int kPoints = 1000;

Intrinsics lens() {
  Intrinsics k;
  k.fx = 812.5;
  k.fy = 798.0;
  k.cx = 331.2;
  k.cy = 247.9;
  k.distortion = {-0.28, 0.09, 0.0011, -0.0007, -0.012};
  return k;
}

std::vector<Vec3> points() {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::vector<Vec3> out;
  for (int i = 0; i < kPoints; ++i) out.emplace_back(u(rng), u(rng), 2.0 + u(rng));
  return out;
}

void ProjectDistorted_arkiosk(benchmark::State& state) {
  const CameraModel camera = *CameraModel::create(lens(), {640, 480});
  const auto pts = points();
  for (auto _ : state) {
    for (const Vec3& p : pts) benchmark::DoNotOptimize(camera.project(p));
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
}

void ProjectDistorted_opencv(benchmark::State& state) {
  const Intrinsics k = lens();
  std::vector<cv::Point3d> object;
  for (const Vec3& p : points()) object.emplace_back(p.x(), p.y(), p.z());
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const cv::Mat dist = (cv::Mat_<double>(1, 5) << k.distortion.k1, k.distortion.k2,
                        k.distortion.p1, k.distortion.p2, k.distortion.k3);
  const cv::Mat zero = cv::Mat::zeros(3, 1, CV_64F);
  std::vector<cv::Point2d> pixels;
  for (auto _ : state) {
    cv::projectPoints(object, zero, zero, K, dist, pixels);
    benchmark::DoNotOptimize(pixels.data());
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
}

// Ours runs Newton to 1e-14; OpenCV's default is 5 fixed-point steps (less exact).
void Undistort_arkiosk(benchmark::State& state) {
  const CameraModel camera = *CameraModel::create(lens(), {640, 480});
  std::vector<Vec2> pixels;
  for (const Vec3& p : points()) pixels.push_back(*camera.project(p));
  for (auto _ : state) {
    for (const Vec2& px : pixels) benchmark::DoNotOptimize(camera.pixel_to_ray(px));
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
}

void Undistort_opencv(benchmark::State& state) {
  const Intrinsics k = lens();
  const CameraModel camera = *CameraModel::create(k, {640, 480});
  std::vector<cv::Point2d> pixels, rays;
  for (const Vec3& p : points()) {
    const Vec2 px = *camera.project(p);
    pixels.emplace_back(px.x(), px.y());
  }
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const cv::Mat dist = (cv::Mat_<double>(1, 5) << k.distortion.k1, k.distortion.k2,
                        k.distortion.p1, k.distortion.p2, k.distortion.k3);
  for (auto _ : state) {
    cv::undistortPoints(pixels, rays, K, dist);
    benchmark::DoNotOptimize(rays.data());
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
}

// One 640x480 read-back depth buffer to a depth map in metres, once per frame.
void DepthBufferToDepthMap(benchmark::State& state) {
  const ClipRange clip{0.05, 20.0};
  std::vector<float> buffer(640 * 480), map(buffer.size());
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (float& d : buffer) d = u(rng);
  for (auto _ : state) {
    benchmark::DoNotOptimize(window_depths_to_depth_map(buffer, clip, map));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(buffer.size()));
}

StateDocument calibration_sized_document() {
  nlohmann::json values = nlohmann::json::array();
  for (int i = 0; i < 64; ++i) values.push_back(0.001 * i);
  return {"camera_calibration", 1, 0, {{"intrinsics", values}, {"covariance", values}}};
}

void StateSave_arkiosk(benchmark::State& state) {
  char dir[] = "/tmp/arkiosk-bench-XXXXXX";
  ::mkdtemp(dir);
  const StateStore store = *StateStore::open(dir);
  const StateDocument doc = calibration_sized_document();
  for (auto _ : state) benchmark::DoNotOptimize(store.save("camera", doc));
  std::filesystem::remove_all(dir);
}

// The same bytes written in place, without temp file, fsync or rename: not crash safe.
void StateSave_baseline(benchmark::State& state) {
  char dir[] = "/tmp/arkiosk-bench-XXXXXX";
  ::mkdtemp(dir);
  const std::string path = std::string(dir) + "/camera.json";
  const std::string bytes = calibration_sized_document().data.dump(2);
  for (auto _ : state) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    benchmark::DoNotOptimize(::write(fd, bytes.data(), bytes.size()));
    ::close(fd);
  }
  std::filesystem::remove_all(dir);
}

BENCHMARK(ProjectDistorted_arkiosk)->Name("project_1000_distorted/arkiosk");
BENCHMARK(ProjectDistorted_opencv)->Name("project_1000_distorted/baseline");
BENCHMARK(Undistort_arkiosk)->Name("undistort_1000/arkiosk");
BENCHMARK(Undistort_opencv)->Name("undistort_1000/baseline");
BENCHMARK(DepthBufferToDepthMap)->Name("depth_buffer_to_map_640x480");
BENCHMARK(StateSave_arkiosk)->Name("state_save/arkiosk");
BENCHMARK(StateSave_baseline)->Name("state_save/baseline");

}  // namespace
}  // namespace arkiosk

// Stereo depth on Middlebury's Aloe pair (Debian's opencv-doc, 1282x1110) against its
// ground truth:
//   stereo_aloe/arkiosk    world::stereo_disparity (semi-global matching, 3-way)
//   stereo_aloe/baseline   OpenCV's block matcher (StereoBM) over the same range
//   stereo_720p/arkiosk    world::StereoRectifier::depth on an unrectified 1280x720 pair:
//                          remap both, semi-global matching (16 to 64 px, 7 px blocks, as
//                          tests/hil/stereo_rig_test uses), Z resampled onto the left pixels
//   stereo_720p/baseline   the same matching and Z on the pair as it is (no rectification)
//   stereo_rig_setup       StereoRectifier::create at 720p (once per rig)
// Counters: bad_percent = known pixels off by more than 2 px or unmatched;
// wrong_matched_percent = matched pixels off by more than 2 px. The 720p pair is Aloe's
// top-left 1280x720 with the right image turned 3 degrees: for timing only.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "arkiosk/world/stereo_depth.hpp"
#include "arkiosk/world/stereo_rig.hpp"

namespace arkiosk::world {
namespace {

const std::string kData = "/usr/share/doc/opencv-doc/examples/data/";

GreyImage grey(const cv::Mat& m) { return {{m.cols, m.rows}, std::vector<std::uint8_t>(m.datastart, m.dataend)}; }

struct Aloe {
  cv::Mat left, right;
  Disparity truth;
};

const Aloe* aloe() {
  static const Aloe a = [] {
    Aloe x{cv::imread(kData + "aloeL.jpg", cv::IMREAD_GRAYSCALE), cv::imread(kData + "aloeR.jpg", cv::IMREAD_GRAYSCALE), {}};
    const cv::Mat gt = cv::imread(kData + "aloeGT.png", cv::IMREAD_UNCHANGED);
    x.truth = {{gt.cols, gt.rows}, std::vector<float>(gt.datastart, gt.dataend)};
    return x;
  }();
  return a.left.empty() ? nullptr : &a;
}

void report(benchmark::State& state, const Disparity& d) {
  const StereoScore s = score_disparity(d, aloe()->truth, 2.0);
  state.counters["bad_percent"] = 100.0 * s.bad_share();
  state.counters["wrong_matched_percent"] =
      100.0 * static_cast<double>(s.bad - s.unmatched) / static_cast<double>(s.compared - s.unmatched);
}

void Sgbm(benchmark::State& state) {
  if (!aloe()) return state.SkipWithError("opencv-doc's aloe images are missing");
  StereoOptions o;
  o.min_disparity = 16;
  o.max_disparity = 224;
  Disparity d;
  for (auto _ : state) d = *stereo_disparity(grey(aloe()->left), grey(aloe()->right), o);
  report(state, d);
}

void BlockMatching(benchmark::State& state) {
  if (!aloe()) return state.SkipWithError("opencv-doc's aloe images are missing");
  auto bm = cv::StereoBM::create(208, 15);
  bm->setMinDisparity(16);
  cv::Mat fixed;
  for (auto _ : state) bm->compute(aloe()->left, aloe()->right, fixed);
  Disparity d{aloe()->truth.size, std::vector<float>(aloe()->truth.px.size())};
  for (int v = 0; v < fixed.rows; ++v)
    for (int u = 0; u < fixed.cols; ++u) {
      const short s = fixed.at<short>(v, u);
      d.px[static_cast<std::size_t>(v * fixed.cols + u)] = s < 16 * 16 ? NAN : static_cast<float>(s) / 16.0f;
    }
  report(state, d);
}

// A 720p rig: the right camera 12 cm to the side, toed in 3 degrees and rolled 1.
StereoRig rig_720p() {
  StereoRig rig;
  rig.size = {1280, 720};
  rig.left.fx = rig.left.fy = 1000;
  rig.left.cx = 639.5;
  rig.left.cy = 359.5;
  rig.left.distortion.k1 = -0.05;
  rig.right = rig.left;
  const Mat3 R_left_right = rotation_from_rotvec(Vec3(0, -0.0524, 0)) * rotation_from_rotvec(Vec3(0, 0, 0.0175));
  rig.T_right_left = make_transform(R_left_right, Vec3(0.12, 0, 0)).inverse();
  return rig;
}

const std::pair<GreyImage, GreyImage>* pair_720p() {
  static const std::pair<GreyImage, GreyImage> p = [] {
    if (!aloe()) return std::pair<GreyImage, GreyImage>{};
    const cv::Rect crop(0, 0, 1280, 720);
    cv::Mat right;
    cv::warpAffine(aloe()->right(crop), right, cv::getRotationMatrix2D(cv::Point2f(640, 360), 1.0, 1.0),
                   cv::Size(1280, 720));
    return std::pair{grey(aloe()->left(crop).clone()), grey(right)};
  }();
  return p.first.px.empty() ? nullptr : &p;
}

StereoOptions options_720p() {
  StereoOptions o;
  o.min_disparity = 16;
  o.max_disparity = 64;
  o.block_size = 7;
  return o;
}

void Rectified720p(benchmark::State& state) {
  if (!pair_720p()) return state.SkipWithError("opencv-doc's aloe images are missing");
  const auto rectifier = StereoRectifier::create(rig_720p());
  if (!rectifier) return state.SkipWithError(rectifier.error().message.c_str());
  for (auto _ : state) benchmark::DoNotOptimize(rectifier->depth(pair_720p()->first, pair_720p()->second, options_720p()));
}

void Unrectified720p(benchmark::State& state) {
  if (!pair_720p()) return state.SkipWithError("opencv-doc's aloe images are missing");
  for (auto _ : state) {
    auto d = stereo_disparity(pair_720p()->first, pair_720p()->second, options_720p());
    benchmark::DoNotOptimize(disparity_to_depth(*d, 1000.0, 0.12));
  }
}

void RigSetup720p(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(StereoRectifier::create(rig_720p()));
}

BENCHMARK(Rectified720p)->Name("stereo_720p/arkiosk")->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);
BENCHMARK(Unrectified720p)->Name("stereo_720p/baseline")->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);
BENCHMARK(RigSetup720p)->Name("stereo_rig_setup")->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(Sgbm)->Name("stereo_aloe/arkiosk")->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(BlockMatching)->Name("stereo_aloe/baseline")->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace
}  // namespace arkiosk::world

// Stereo depth on Middlebury's Aloe pair (Debian's opencv-doc, 1282x1110) against its
// ground truth:
//   stereo_aloe/arkiosk    world::stereo_disparity (semi-global matching, 3-way)
//   stereo_aloe/baseline   OpenCV's block matcher (StereoBM) over the same range
// Counters: bad_percent = known pixels off by more than 2 px or unmatched;
// wrong_matched_percent = matched pixels off by more than 2 px.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "arkiosk/world/stereo_depth.hpp"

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

BENCHMARK(Sgbm)->Name("stereo_aloe/arkiosk")->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(BlockMatching)->Name("stereo_aloe/baseline")->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace
}  // namespace arkiosk::world

#include "arkiosk/world/stereo_depth.hpp"

#include <cmath>
#include <limits>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

namespace arkiosk::world {

Status check_stereo_options(const StereoOptions& o, ImageSize size) {
  const int range = o.max_disparity - o.min_disparity;
  if (o.min_disparity < 0 || range <= 0 || range % 16 != 0 || o.max_disparity >= size.width) {
    return fail(Errc::invalid_argument, "stereo: disparities " + std::to_string(o.min_disparity) + " to " +
                                            std::to_string(o.max_disparity) +
                                            ": the range must be a positive multiple of 16, within the image width");
  }
  if (o.block_size < 3 || o.block_size > 11 || o.block_size % 2 == 0) {
    return fail(Errc::invalid_argument, "stereo: block_size " + std::to_string(o.block_size) + " must be odd, 3 to 11");
  }
  return {};
}

Result<Disparity> stereo_disparity(const GreyImage& left, const GreyImage& right, const StereoOptions& o) {
  const auto bad = [](const std::string& what) { return fail(Errc::invalid_argument, "stereo: " + what); };
  for (const GreyImage* g : {&left, &right})
    if (g->size.width <= 0 || g->size.height <= 0 ||
        g->px.size() != static_cast<std::size_t>(g->size.width) * g->size.height) {
      return bad("an image is empty or its pixels do not match its size");
    }
  if (left.size.width != right.size.width || left.size.height != right.size.height) {
    return bad("the left image is " + std::to_string(left.size.width) + "x" + std::to_string(left.size.height) +
               " but the right is " + std::to_string(right.size.width) + "x" + std::to_string(right.size.height));
  }
  if (auto ok = check_stereo_options(o, left.size); !ok) return tl::unexpected(ok.error());
  const int range = o.max_disparity - o.min_disparity;
  const cv::Mat l(left.size.height, left.size.width, CV_8UC1, const_cast<std::uint8_t*>(left.px.data()));
  const cv::Mat r(right.size.height, right.size.width, CV_8UC1, const_cast<std::uint8_t*>(right.px.data()));
  // P1, P2: the smoothness penalties OpenCV's own sample uses for a grey image.
  const int area = o.block_size * o.block_size;
  auto sgbm = cv::StereoSGBM::create(o.min_disparity, range, o.block_size, 8 * area, 32 * area, 1, 63,
                                     o.uniqueness_percent, o.speckle_window, o.speckle_range,
                                     cv::StereoSGBM::MODE_SGBM_3WAY);
  cv::Mat fixed;  // CV_16S, disparity x 16; (min - 1) x 16 where there is no match
  sgbm->compute(l, r, fixed);
  Disparity d{left.size, std::vector<float>(left.px.size())};
  for (int v = 0; v < fixed.rows; ++v)
    for (int u = 0; u < fixed.cols; ++u) {
      const short s = fixed.at<short>(v, u);
      d.px[static_cast<std::size_t>(v * fixed.cols + u)] =
          s < 16 * o.min_disparity ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(s) / 16.0f;
    }
  return d;
}

DepthMap disparity_to_depth(const Disparity& disparity, double fx_px, double baseline_m) {
  DepthMap depth{disparity.size, std::vector<float>(disparity.px.size(), 0.0f)};
  for (std::size_t i = 0; i < disparity.px.size(); ++i) {
    const float d = disparity.px[i];
    if (d > 0.0f) depth.z_m[i] = static_cast<float>(fx_px * baseline_m / d);  // NaN fails d > 0
  }
  return depth;
}

StereoScore score_disparity(const Disparity& got, const Disparity& truth, double threshold_px) {
  StereoScore s;
  if (got.px.size() != truth.px.size()) return s;
  for (std::size_t i = 0; i < truth.px.size(); ++i) {
    if (!(truth.px[i] > 0.0f)) continue;
    ++s.compared;
    if (std::isnan(got.px[i])) {
      ++s.unmatched;
      ++s.bad;
    } else if (std::abs(got.px[i] - truth.px[i]) > threshold_px) {
      ++s.bad;
    }
  }
  return s;
}

}  // namespace arkiosk::world

// Stereo depth: a synthetic pair with a known disparity everywhere, the depth formula,
// bad input named, and Middlebury's Aloe pair (Debian's opencv-doc) against its ground
// truth: the share of pixels off by more than 2 px.
#include "arkiosk/world/stereo_depth.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

namespace arkiosk::world {
namespace {

const char* kData = "/usr/share/doc/opencv-doc/examples/data/";

GreyImage grey(const cv::Mat& m) {
  GreyImage g{{m.cols, m.rows}, std::vector<std::uint8_t>(m.datastart, m.dataend)};
  return g;
}

TEST(StereoDepth, APairShiftedByAKnownDisparityIsRecovered) {
  // Random texture; the right camera sees it 12 px further left: right(u) = left(u + 12).
  const int w = 320, h = 200, shift = 12;
  std::mt19937 rng(5);
  cv::Mat texture(h, w + shift, CV_8UC1);
  for (auto it = texture.begin<std::uint8_t>(); it != texture.end<std::uint8_t>(); ++it)
    *it = static_cast<std::uint8_t>(rng() % 256);
  const cv::Mat left = texture(cv::Rect(0, 0, w, h)).clone(), right = texture(cv::Rect(shift, 0, w, h)).clone();
  StereoOptions o;
  o.max_disparity = 32;
  auto d = stereo_disparity(grey(left), grey(right), o);
  ASSERT_TRUE(d) << d.error().message;
  std::size_t inside = 0, exact = 0;
  for (int v = 10; v < h - 10; ++v)
    for (int u = 40; u < w - 10; ++u) {  // columns with a full search range
      ++inside;
      exact += std::abs(d->px[static_cast<std::size_t>(v * w + u)] - shift) <= 0.25f;
    }
  EXPECT_GE(static_cast<double>(exact), 0.99 * static_cast<double>(inside));
  // Z = f B / d: f = 500 px, B = 0.1 m, d = 12 px: 4.1667 m.
  const DepthMap z = disparity_to_depth(*d, 500.0, 0.1);
  EXPECT_NEAR(z.z_m[static_cast<std::size_t>(100 * w + 160)], 500.0 * 0.1 / shift, 0.1);
  EXPECT_EQ(z.z_m[0], 0.0f);  // the left edge has no match: no data, not a wild Z
}

TEST(StereoDepth, BadInputIsNamed) {
  GreyImage a{{64, 48}, std::vector<std::uint8_t>(64 * 48)}, b{{32, 48}, std::vector<std::uint8_t>(32 * 48)};
  auto r = stereo_disparity(a, b, {});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("left image is 64x48 but the right is 32x48"), std::string::npos);
  StereoOptions o;
  o.max_disparity = 20;
  r = stereo_disparity(a, a, o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("multiple of 16"), std::string::npos) << r.error().message;
  o.max_disparity = 16;
  o.block_size = 4;
  r = stereo_disparity(a, a, o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("must be odd"), std::string::npos);
}

TEST(StereoDepth, TheAloePairAgainstMiddleburysGroundTruth) {
  const cv::Mat l = cv::imread(std::string(kData) + "aloeL.jpg", cv::IMREAD_GRAYSCALE);
  const cv::Mat r = cv::imread(std::string(kData) + "aloeR.jpg", cv::IMREAD_GRAYSCALE);
  const cv::Mat gt = cv::imread(std::string(kData) + "aloeGT.png", cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(l.empty() || r.empty() || gt.empty()) << "opencv-doc's aloe images are missing";
  // Aloe's disparities run from 32 to 211 px at this full size: search 16 to 224.
  StereoOptions o;
  o.min_disparity = 16;
  o.max_disparity = 224;
  auto d = stereo_disparity(grey(l), grey(r), o);
  ASSERT_TRUE(d) << d.error().message;
  Disparity truth{{gt.cols, gt.rows}, std::vector<float>(gt.datastart, gt.dataend)};  // px; 0 unknown
  // The truth's scale, checked rather than assumed: matched disparities over the truth.
  std::vector<float> ratio;
  for (std::size_t i = 0; i < truth.px.size(); i += 7)
    if (truth.px[i] > 0 && d->px[i] > 0) ratio.push_back(d->px[i] / truth.px[i]);
  std::nth_element(ratio.begin(), ratio.begin() + ratio.size() / 2, ratio.end());
  const double scale = ratio[ratio.size() / 2];
  const StereoScore s = score_disparity(*d, truth, 2.0);
  const double matched = static_cast<double>(s.compared - s.unmatched);
  const double wrong = static_cast<double>(s.bad - s.unmatched);
  std::printf("aloe %dx%d: median disparity / truth %.3f; of %zu known pixels %.2f %% are bad (off by more than "
              "2 px or unmatched), %.2f %% unmatched; of the matched ones %.2f %% are off by more than 2 px\n",
              gt.cols, gt.rows, scale, s.compared, 100 * s.bad_share(),
              100.0 * static_cast<double>(s.unmatched) / static_cast<double>(s.compared), 100.0 * wrong / matched);
  EXPECT_NEAR(scale, 1.0, 0.01);  // the truth is in full-size pixels
  EXPECT_LT(wrong / matched, 0.10);  // where it answers, it is right
  EXPECT_LT(s.bad_share(), 0.35);    // the left 224 columns (17 %) and occlusions cannot match
}

}  // namespace
}  // namespace arkiosk::world

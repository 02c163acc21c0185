#pragma once
// Depth from a stereo pair: the paper's "in progress" source of depth maps. Semi-global
// matching (OpenCV's StereoSGBM) on a rectified pair gives a disparity per left-image
// pixel; Z = fx * baseline / disparity turns it into a camera-space depth map.
#include <cstdint>
#include <vector>

#include "arkiosk/core/depth.hpp"
#include "arkiosk/core/error.hpp"

namespace arkiosk::world {

struct GreyImage {
  ImageSize size;
  std::vector<std::uint8_t> px;  // row 0 at the top
};

struct Disparity {
  ImageSize size;
  std::vector<float> px;  // pixels, left image minus right image column; NaN: no match
};

struct StereoOptions {
  int min_disparity = 0;    // the search range [min, max): the nearest and farthest
  int max_disparity = 256;  // surfaces expected; its width a multiple of 16. The left
                            // max_disparity columns get no match (nothing to search).
  int block_size = 5;       // odd, 3 to 11
  int uniqueness_percent = 10;
  int speckle_window = 100;  // blobs smaller than this many pixels are dropped ...
  int speckle_range = 2;     // ... when their disparity varies by less than this
};

// Fails naming a bad option: a search range that is not a positive multiple of 16 or
// reaches past the image width, a block size that is even or outside 3 to 11.
Status check_stereo_options(const StereoOptions& options, ImageSize size);

// Fails naming what is wrong: sizes that differ, an empty image, a bad option.
Result<Disparity> stereo_disparity(const GreyImage& left, const GreyImage& right, const StereoOptions& options);

// Camera Z of each left-image pixel: fx * baseline / d; 0 (no data) where d is NaN or <= 0.
DepthMap disparity_to_depth(const Disparity& disparity, double fx_px, double baseline_m);

// How a disparity map compares with ground truth where the truth is known (> 0): the
// share of those pixels off by more than `threshold_px`, or with no match at all.
struct StereoScore {
  std::size_t compared = 0, bad = 0, unmatched = 0;
  double bad_share() const { return compared ? static_cast<double>(bad) / static_cast<double>(compared) : 1.0; }
};
StereoScore score_disparity(const Disparity& got, const Disparity& truth, double threshold_px);

}  // namespace arkiosk::world

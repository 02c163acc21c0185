// The USB webcam's Motion-JPEG (camera/webcam_formats.hpp) against truth made here:
// JPEGs encoded from a known picture (with their Huffman tables, and stripped of them as
// MJPEG webcams send them).
#include <cstdlib>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "arkiosk/camera/webcam_formats.hpp"

namespace arkiosk::camera {
namespace {

// A smooth known picture (gradients in R and G, a constant B), as a JPEG.
cv::Mat known_bgr(int w, int h) {
  cv::Mat bgr(h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) bgr.at<cv::Vec3b>(y, x) = {90, std::uint8_t(255 * y / h), std::uint8_t(255 * x / w)};
  return bgr;
}
std::vector<std::uint8_t> jpeg_of(const cv::Mat& bgr) {
  std::vector<std::uint8_t> out;
  EXPECT_TRUE(cv::imencode(".jpg", bgr, out, {cv::IMWRITE_JPEG_QUALITY, 95}));
  return out;
}
// The JPEG without its DHT segments, as an MJPEG webcam sends a frame.
std::vector<std::uint8_t> without_huffman_tables(const std::vector<std::uint8_t>& jpeg) {
  std::vector<std::uint8_t> out(jpeg.begin(), jpeg.begin() + 2);
  std::size_t i = 2;
  while (i + 4 <= jpeg.size() && jpeg[i] == 0xFF && jpeg[i + 1] != 0xDA) {
    const std::size_t length = 2 + ((std::size_t(jpeg[i + 2]) << 8) | jpeg[i + 3]);
    if (jpeg[i + 1] != 0xC4) out.insert(out.end(), jpeg.begin() + std::ptrdiff_t(i), jpeg.begin() + std::ptrdiff_t(i + length));
    i += length;
  }
  out.insert(out.end(), jpeg.begin() + std::ptrdiff_t(i), jpeg.end());
  return out;
}

TEST(WebcamFormats, AnMjpegFrameDecodesToTheRgbPictureItWasMadeFrom) {
  const cv::Mat bgr = known_bgr(64, 48);
  const auto jpeg = jpeg_of(bgr);
  std::vector<std::uint8_t> rgb(64 * 48 * 3);
  ASSERT_TRUE(mjpeg_to_rgb24(jpeg, {64, 48}, rgb));
  int worst = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < 3; ++c)  // RGB out, BGR in
        worst = std::max(worst, std::abs(int(rgb[std::size_t((y * 64 + x) * 3 + c)]) - int(bgr.at<cv::Vec3b>(y, x)[2 - c])));
  EXPECT_LE(worst, 6) << "quality 95 on smooth gradients";
}

TEST(WebcamFormats, AFrameWithoutHuffmanTablesDecodesAsWithThem) {
  const auto jpeg = jpeg_of(known_bgr(64, 48));
  const auto bare = without_huffman_tables(jpeg);
  ASSERT_LT(bare.size(), jpeg.size()) << "the encoder's DHT segments were removed";
  std::vector<std::uint8_t> a(64 * 48 * 3), b(64 * 48 * 3);
  ASSERT_TRUE(mjpeg_to_rgb24(jpeg, {64, 48}, a));
  auto ok = mjpeg_to_rgb24(bare, {64, 48}, b);
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_EQ(a, b);
}

TEST(WebcamFormats, AFramePaddedAfterItsEndMarkerDecodesAsWithout) {
  const auto jpeg = jpeg_of(known_bgr(64, 48));
  auto padded = jpeg;
  padded.resize(jpeg.size() + 1000, 0);  // a camera's fixed-size payload buffer
  std::vector<std::uint8_t> a(64 * 48 * 3), b(64 * 48 * 3);
  ASSERT_TRUE(mjpeg_to_rgb24(jpeg, {64, 48}, a));
  auto ok = mjpeg_to_rgb24(padded, {64, 48}, b);
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_EQ(a, b);
}

TEST(WebcamFormats, BadMjpegFramesAreRefusedNamingWhatIsWrong) {
  const auto jpeg = jpeg_of(known_bgr(64, 48));
  std::vector<std::uint8_t> rgb(64 * 48 * 3);
  const std::vector<std::uint8_t> not_jpeg = {'P', 'N', 'G', 0, 1, 2};
  auto r = mjpeg_to_rgb24(not_jpeg, {64, 48}, rgb);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("does not start with a JPEG start-of-image marker"), std::string::npos);
  r = mjpeg_to_rgb24(std::span(jpeg).first(jpeg.size() / 2), {64, 48}, rgb);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("truncated"), std::string::npos) << r.error().message;
  // A frame header claiming 32768x32768 is refused before anything is decoded.
  std::vector<std::uint8_t> huge = jpeg;
  for (std::size_t i = 2; i + 8 < huge.size(); ++i)
    if (huge[i] == 0xFF && huge[i + 1] == 0xC0) {
      huge[i + 5] = huge[i + 7] = 0x80, huge[i + 6] = huge[i + 8] = 0x00;
      break;
    }
  r = mjpeg_to_rgb24(huge, {64, 48}, rgb);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("is 32768x32768, the stream 64x48"), std::string::npos) << r.error().message;
  std::vector<std::uint8_t> big(640 * 480 * 3);
  r = mjpeg_to_rgb24(jpeg, {640, 480}, big);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("is 64x48, the stream 640x480"), std::string::npos) << r.error().message;
  // A frame header that says 0 rows: refused by its header.
  std::vector<std::uint8_t> empty = jpeg;
  for (std::size_t i = 2; i + 8 < empty.size(); ++i)
    if (empty[i] == 0xFF && empty[i + 1] == 0xC0) {
      empty[i + 5] = empty[i + 6] = 0;  // SOF0: length(2) precision(1) height(2)
      break;
    }
  r = mjpeg_to_rgb24(empty, {64, 48}, rgb);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("is 64x0, the stream 64x48"), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace arkiosk::camera

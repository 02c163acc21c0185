#include "arkiosk/hil_usbip/webcam_pictures.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace arkiosk::hil::usbip {
namespace {

// BT.601, limited range (Y 16-235, Cb and Cr 16-240), from 8-bit R, G, B.
std::uint8_t clamp8(double v) { return std::uint8_t(std::clamp(std::lround(v), 0L, 255L)); }
double luma(double r, double g, double b) { return 16.0 + (65.481 * r + 128.553 * g + 24.966 * b) / 255.0; }
double cb(double r, double g, double b) { return 128.0 + (-37.797 * r - 74.203 * g + 112.0 * b) / 255.0; }
double cr(double r, double g, double b) { return 128.0 + (112.0 * r - 93.786 * g - 18.214 * b) / 255.0; }

}  // namespace

struct WebcamPictures::Image {
  cv::Mat bgr;
};

std::vector<std::uint8_t> rgb_to_yuyv(const std::uint8_t* rgb, int width, int height) {
  std::vector<std::uint8_t> out(std::size_t(width) * std::size_t(height) * 2);
  const auto at = [&](int x, int y, int c) { return double(rgb[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * 3 + std::size_t(c)]); };
  for (int y = 0; y < height; y += 2) {
    for (int x = 0; x < width; x += 2) {
      double r = 0, g = 0, b = 0;  // the block's mean colour gives its chroma
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) r += at(x + dx, y + dy, 0) / 4, g += at(x + dx, y + dy, 1) / 4, b += at(x + dx, y + dy, 2) / 4;
      const std::uint8_t u = clamp8(cb(r, g, b)), v = clamp8(cr(r, g, b));
      for (int dy = 0; dy < 2; ++dy) {
        std::uint8_t* p = out.data() + (std::size_t(y + dy) * std::size_t(width) + std::size_t(x)) * 2;
        p[0] = clamp8(luma(at(x, y + dy, 0), at(x, y + dy, 1), at(x, y + dy, 2)));
        p[1] = u;
        p[2] = clamp8(luma(at(x + 1, y + dy, 0), at(x + 1, y + dy, 1), at(x + 1, y + dy, 2)));
        p[3] = v;
      }
    }
  }
  return out;
}

std::vector<std::uint8_t> yuyv_to_nv12(const std::vector<std::uint8_t>& yuyv, int width, int height) {
  const auto w = std::size_t(width), h = std::size_t(height);
  std::vector<std::uint8_t> out(w * h * 3 / 2);
  for (std::size_t y = 0; y < h; ++y) {
    const std::uint8_t* row = yuyv.data() + y * w * 2;
    for (std::size_t x = 0; x < w; ++x) out[y * w + x] = row[x * 2];
    if (y % 2 == 0) {  // the block's chroma, the same on both of its rows
      std::uint8_t* uv = out.data() + w * h + (y / 2) * w;
      for (std::size_t x = 0; x < w; x += 2) uv[x] = row[x * 2 + 1], uv[x + 1] = row[x * 2 + 3];
    }
  }
  return out;
}

Result<WebcamPictures> WebcamPictures::load(const std::filesystem::path& image, int jpeg_quality) {
  auto img = std::make_shared<Image>();
  img->bgr = cv::imread(image.string(), cv::IMREAD_COLOR);
  if (img->bgr.empty()) return fail(Errc::invalid_argument, image.string() + ": not an image OpenCV can read");
  return WebcamPictures(std::move(img), jpeg_quality);
}

std::vector<std::uint8_t> WebcamPictures::rgb(UvcFrameSize size) const {
  cv::Mat resized, rgb;
  cv::resize(image_->bgr, resized, cv::Size(size.width, size.height), 0, 0, cv::INTER_AREA);
  cv::cvtColor(resized, rgb, cv::COLOR_BGR2RGB);
  return {rgb.data, rgb.data + rgb.total() * 3};
}

const std::vector<std::uint8_t>& WebcamPictures::frame(UvcFormat format, UvcFrameSize size) {
  const std::lock_guard lock(*mutex_);
  const auto key = std::pair{int(format), std::pair{size.width, size.height}};
  auto it = made_.find(key);
  if (it != made_.end()) return it->second;
  std::vector<std::uint8_t> bytes;
  if (format == UvcFormat::yuyv) {
    bytes = rgb_to_yuyv(rgb(size).data(), size.width, size.height);
  } else if (format == UvcFormat::nv12) {
    bytes = yuyv_to_nv12(rgb_to_yuyv(rgb(size).data(), size.width, size.height), size.width, size.height);
  } else {
    std::vector<std::uint8_t> pixels = rgb(size);
    const cv::Mat picture(size.height, size.width, CV_8UC3, pixels.data());
    cv::Mat bgr;
    cv::cvtColor(picture, bgr, cv::COLOR_RGB2BGR);
    cv::imencode(".jpg", bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, quality_});
  }
  return made_.emplace(key, std::move(bytes)).first->second;
}

}  // namespace arkiosk::hil::usbip

#include "arkiosk/camera/webcam_formats.hpp"

#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace arkiosk::camera {
namespace {

std::string size_text(ImageSize s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

// The width and height in a JPEG's frame header (SOF0-SOF15 but DHT, JPG and DAC),
// walking its marker segments from the start-of-image marker.
Result<ImageSize> jpeg_frame_size(std::span<const std::uint8_t> jpeg) {
  std::size_t i = 2;
  while (i + 4 <= jpeg.size()) {
    if (jpeg[i] != 0xFF)
      return fail(Errc::invalid_argument, "the MJPEG frame has no marker at byte " + std::to_string(i) + " of its headers");
    const std::uint8_t marker = jpeg[i + 1];
    if (marker == 0xFF) {  // fill bytes before a marker
      ++i;
      continue;
    }
    const std::size_t length = (std::size_t(jpeg[i + 2]) << 8) | jpeg[i + 3];
    if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC) {
      if (length < 8 || i + 2 + length > jpeg.size())
        return fail(Errc::invalid_argument, "the MJPEG frame's frame header is truncated");
      const int height = (jpeg[i + 5] << 8) | jpeg[i + 6], width = (jpeg[i + 7] << 8) | jpeg[i + 8];
      return ImageSize{width, height};
    }
    if (marker == 0xDA || length < 2)
      break;  // a scan before any frame header, or a segment that cannot be
    i += 2 + length;
  }
  return fail(Errc::invalid_argument, "the MJPEG frame (" + std::to_string(jpeg.size()) +
                                          " bytes) has no frame header before its data");
}

}  // namespace

Status mjpeg_to_rgb24(std::span<const std::uint8_t> jpeg, ImageSize size, std::span<std::uint8_t> rgb) {
  if (size.width <= 0 || size.height <= 0)
    return fail(Errc::invalid_argument, "MJPEG frame size " + size_text(size) + " must be positive");
  if (rgb.size() < std::size_t(size.width) * std::size_t(size.height) * 3)
    return fail(Errc::invalid_argument, "the RGB24 buffer for " + size_text(size) + " is too small");
  if (jpeg.size() < 4 || jpeg[0] != 0xFF || jpeg[1] != 0xD8)
    return fail(Errc::invalid_argument, "the MJPEG frame (" + std::to_string(jpeg.size()) +
                                            " bytes) does not start with a JPEG start-of-image marker");
  // The size its frame header gives, before anything is decoded: a broken camera's
  // header could otherwise have the decoder allocate gigabytes.
  const auto header_size = jpeg_frame_size(jpeg);
  if (!header_size) return tl::unexpected(header_size.error());
  if (header_size->width != size.width || header_size->height != size.height)
    return fail(Errc::invalid_argument, "the MJPEG frame is " + size_text(*header_size) + ", the stream " +
                                            size_text(size));
  // Some cameras pad a frame after its end-of-image marker: decode up to the marker.
  std::size_t end = jpeg.size();
  while (end >= 2 && !(jpeg[end - 2] == 0xFF && jpeg[end - 1] == 0xD9)) --end;
  if (end < 2)
    return fail(Errc::invalid_argument, "the MJPEG frame (" + std::to_string(jpeg.size()) +
                                            " bytes) is truncated: no end-of-image marker");
  // A frame without Huffman tables (as many webcams send them) needs nothing here:
  // libjpeg-turbo decodes it with JPEG's standard tables (annex K.3), as MJPEG means.
  const cv::Mat encoded(1, int(end), CV_8UC1, const_cast<std::uint8_t*>(jpeg.data()));
  cv::Mat bgr;
  try {
    bgr = cv::imdecode(encoded, cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION);
  } catch (const cv::Exception& e) {
    return fail(Errc::invalid_argument, std::string("the MJPEG frame cannot be decoded: ") + e.what());
  }
  if (bgr.empty()) return fail(Errc::invalid_argument, "the MJPEG frame cannot be decoded (corrupt JPEG data)");
  if (bgr.cols != size.width || bgr.rows != size.height)
    return fail(Errc::invalid_argument, "the MJPEG frame decoded to " + std::to_string(bgr.cols) + "x" +
                                            std::to_string(bgr.rows) + ", the stream is " + size_text(size));
  cv::Mat out(size.height, size.width, CV_8UC3, rgb.data());
  cv::cvtColor(bgr, out, cv::COLOR_BGR2RGB);
  return {};
}

}  // namespace arkiosk::camera

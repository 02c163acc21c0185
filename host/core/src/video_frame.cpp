#include "arkiosk/core/video_frame.hpp"

#include <string>

namespace arkiosk {

const char* format_name(PixelFormat f) {
  switch (f) {
    case PixelFormat::rgb24: return "RGB24";
    case PixelFormat::nv12: return "NV12";
    case PixelFormat::i420: return "I420";
    case PixelFormat::yuyv: return "YUYV";
  }
  return "an unknown format";
}

int plane_count(PixelFormat format) {
  switch (format) {
    case PixelFormat::rgb24: return 1;
    case PixelFormat::nv12: return 2;
    case PixelFormat::i420: return 3;
    case PixelFormat::yuyv: return 1;
  }
  return 0;
}

ImageSize plane_size(PixelFormat format, ImageSize size, int plane) {
  if (plane == 0 || format == PixelFormat::rgb24 || format == PixelFormat::yuyv) return size;
  return {size.width / 2, size.height / 2};
}

int bytes_per_pixel(PixelFormat format, int plane) {
  if (format == PixelFormat::rgb24) return 3;
  if (format == PixelFormat::yuyv) return 2;
  return format == PixelFormat::nv12 && plane == 1 ? 2 : 1;
}

bool upload_stride_ok(const VideoFrame& frame, int plane) {
  const int unit = frame.format == PixelFormat::yuyv ? 4 : bytes_per_pixel(frame.format, plane);
  return frame.planes[static_cast<std::size_t>(plane)].stride % unit == 0;
}

Status check_video_frame(const VideoFrame& frame) {
  const int planes = plane_count(frame.format);
  if (planes == 0) return fail(Errc::invalid_argument, "video frame: unknown pixel format");
  const std::string what = std::string("video frame (") + format_name(frame.format) + " " +
                           std::to_string(frame.size.width) + "x" + std::to_string(frame.size.height) + ")";
  if (frame.size.width <= 0 || frame.size.height <= 0) return fail(Errc::invalid_argument, what + ": empty");
  if (frame.format == PixelFormat::yuyv && frame.size.width % 2 != 0) {
    return fail(Errc::invalid_argument, what + ": YUYV needs an even width");
  }
  if ((frame.format == PixelFormat::nv12 || frame.format == PixelFormat::i420) &&
      (frame.size.width % 2 != 0 || frame.size.height % 2 != 0)) {
    return fail(Errc::invalid_argument, what + ": YUV 4:2:0 needs an even width and height");
  }
  // The dmabufs, and the mapped planes where the frame has them (a dmabuf frame may be
  // mapped as well: the renderer uploads those where it cannot import).
  const bool mapped = frame.planes[0].data != nullptr;
  for (const bool in_dmabuf : {true, false}) {
    if (in_dmabuf ? !frame.is_dmabuf() : frame.is_dmabuf() && !mapped) continue;
    for (int p = 0; p < planes; ++p) {
      const int row = plane_size(frame.format, frame.size, p).width * bytes_per_pixel(frame.format, p);
      const int stride = in_dmabuf ? static_cast<int>(frame.dmabuf[p].stride) : frame.planes[p].stride;
      const bool present = in_dmabuf ? frame.dmabuf[p].fd >= 0 : frame.planes[p].data != nullptr;
      const std::string name = what + (in_dmabuf ? " dmabuf plane " : " plane ") + std::to_string(p);
      if (!present) return fail(Errc::invalid_argument, name + " is missing");
      if (stride < row) {
        return fail(Errc::invalid_argument, name + ": stride " + std::to_string(stride) +
                                                " bytes is shorter than a row (" + std::to_string(row) + ")");
      }
      // YUYV's unit is a pixel pair (4 bytes): the renderer uploads it one texel a pair. A
      // dmabuf frame's mapping may have any padding (the import takes it); the renderer
      // uploads it only where its rows are whole units (upload_stride_ok).
      if (!in_dmabuf && !frame.is_dmabuf() && !upload_stride_ok(frame, p)) {
        return fail(Errc::invalid_argument, name + ": stride " + std::to_string(stride) + " is not a whole number of " +
                                                (frame.format == PixelFormat::yuyv ? "pixel pairs" : "pixels"));
      }
    }
  }
  return {};
}

}  // namespace arkiosk

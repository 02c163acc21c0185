#pragma once
// A camera frame's layout: a non-owning view of one image in the camera's own format
// (packed RGB, or YUV as NV12 / I420 / YUYV with their strides), or the dmabufs it lives in.
// The camera drivers produce it and the renderer consumes it, with no copy between.
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/error.hpp"

namespace arkiosk {

enum class PixelFormat {
  rgb24,  // one plane, 3 bytes a pixel
  nv12,   // Y plane, then one plane of interleaved U,V at half width and height
  i420,   // Y plane, U plane, V plane; chroma at half width and height
  yuyv,   // one plane, 2 bytes a pixel: Y0 U Y1 V for each pair of pixels (4:2:2, a webcam's)
};

// The YUV encoding: which matrix and whether Y spans 16..235 (limited, video) or 0..255
// (full, JPEG/sYCC). libcamera reports it as the stream's ColorSpace.
enum class YuvMatrix { bt601, bt709 };
enum class YuvRange { limited, full };

struct VideoPlane {
  const std::uint8_t* data = nullptr;
  int stride = 0;  // bytes from one row to the next
};

struct DmabufPlane {
  int fd = -1;
  std::uint32_t offset = 0, stride = 0;
};

struct VideoFrame {
  PixelFormat format = PixelFormat::rgb24;
  ImageSize size;
  std::array<VideoPlane, 3> planes{};  // as many as the format has; row 0 at the top
  YuvMatrix matrix = YuvMatrix::bt601;
  YuvRange range = YuvRange::limited;
  // When dmabuf[0].fd >= 0 the frame lives in these buffers; `planes` may then map them
  // too (the renderer imports the dmabufs where it can and uploads the planes where not).
  std::array<DmabufPlane, 3> dmabuf{};
  std::uint64_t modifier = 0x00ffffffffffffffULL;  // DRM_FORMAT_MOD_INVALID: implicit layout

  bool is_dmabuf() const { return dmabuf[0].fd >= 0; }
};

// Memory for camera frames from another device: a linear dmabuf of at least `bytes`,
// its fd owned by the caller, or an error naming the device. The KMS display gives
// one (display::Display::buffer_allocator) so the camera fills buffers the GPU can import.
using DmabufAllocator = std::function<Result<int>(std::size_t bytes)>;

int plane_count(PixelFormat format);
// Width and height of plane `plane` of a frame of `size`.
ImageSize plane_size(PixelFormat format, ImageSize size, int plane);
int bytes_per_pixel(PixelFormat format, int plane);
const char* format_name(PixelFormat format);  // "RGB24", "NV12", "I420", "YUYV"

// Whether plane `plane` of the frame's mapped planes has a stride of whole pixels (whole
// pixel pairs for YUYV): what an upload into a texture needs.
bool upload_stride_ok(const VideoFrame& frame, int plane);

// Checks a frame's layout before anything reads it: a known format, a size the format
// allows (YUV 4:2:0 needs even width and height, YUYV an even width), planes present, strides that hold a row.
Status check_video_frame(const VideoFrame& frame);

}  // namespace arkiosk

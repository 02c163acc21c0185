#pragma once
// A camera frame as the compositor takes it: a non-owning view of one image in the
// camera's own layout (packed RGB, or YUV as NV12 / I420 with their strides), converted
// to RGB in the shader, so the CPU never touches a pixel. A frame may instead name the
// dmabufs it lives in; the compositor imports those without a copy where EGL offers
// EGL_EXT_image_dma_buf_import.
#include <array>
#include <cstdint>
#include <vector>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/error.hpp"

namespace arkiosk::render {

enum class PixelFormat {
  rgb24,  // one plane, 3 bytes a pixel
  nv12,   // Y plane, then one plane of interleaved U,V at half width and height
  i420,   // Y plane, U plane, V plane; chroma at half width and height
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
  // When dmabuf[0].fd >= 0 the frame lives in these buffers instead of `planes`.
  std::array<DmabufPlane, 3> dmabuf{};
  std::uint64_t modifier = 0x00ffffffffffffffULL;  // DRM_FORMAT_MOD_INVALID: implicit layout

  bool is_dmabuf() const { return dmabuf[0].fd >= 0; }
};

struct RgbImage {
  ImageSize size;
  std::vector<std::uint8_t> rgb;  // row 0 at the top, 3 bytes a pixel
};

// A view of an RgbImage (which must outlive it).
VideoFrame view_of(const RgbImage& image);

int plane_count(PixelFormat format);
// Width and height of plane `plane` of a frame of `size`.
ImageSize plane_size(PixelFormat format, ImageSize size, int plane);
int bytes_per_pixel(PixelFormat format, int plane);

// Checks a frame's layout before anything reads it: a known format, a size the format
// allows (YUV needs even width and height), planes present, strides that hold a row.
Status check_video_frame(const VideoFrame& frame);

// The affine YUV -> RGB map the shader applies, on values normalised to 0..1:
// rgb = matrix * (yuv - offset). Row-major 3x3, then the offset.
struct YuvToRgb {
  std::array<float, 9> matrix;
  std::array<float, 3> offset;
};
YuvToRgb yuv_to_rgb(YuvMatrix matrix, YuvRange range);

// The EGL attribute list (EGL_LINUX_DMA_BUF_EXT) that imports a dmabuf frame: size,
// DRM fourcc, each plane's fd, offset and pitch, the modifier when the driver takes
// modifiers (and the frame has one), and the colour-space hints. Ends with EGL_NONE.
// Refuses a tiled modifier the driver cannot be told about.
Result<std::vector<std::int32_t>> dmabuf_image_attributes(const VideoFrame& frame, bool with_modifier);

}  // namespace arkiosk::render

#pragma once
// A camera frame as the compositor takes it (core/video_frame.hpp: the camera's own
// layout, packed RGB or YUV), converted to RGB in the shader, so the CPU never touches a
// pixel. A frame may instead name the dmabufs it lives in; the compositor imports those
// without a copy where EGL offers EGL_EXT_image_dma_buf_import.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/error.hpp"
#include "arkiosk/core/video_frame.hpp"

namespace arkiosk::render {

using arkiosk::DmabufPlane;
using arkiosk::PixelFormat;
using arkiosk::VideoFrame;
using arkiosk::VideoPlane;
using arkiosk::YuvMatrix;
using arkiosk::YuvRange;

struct RgbImage {
  ImageSize size;
  std::vector<std::uint8_t> rgb;  // row 0 at the top, 3 bytes a pixel
};

// A view of an RgbImage (which must outlive it).
VideoFrame view_of(const RgbImage& image);

// The affine YUV -> RGB map the shader applies, on values normalised to 0..1:
// rgb = matrix * (yuv - offset). Row-major 3x3, then the offset.
struct YuvToRgb {
  std::array<float, 9> matrix;
  std::array<float, 3> offset;
};
YuvToRgb yuv_to_rgb(YuvMatrix matrix, YuvRange range);

// How the camera's frames reached the GPU: sampled from an imported dmabuf with no copy,
// or uploaded from the CPU (a frame in memory, or a dmabuf frame whose import is not
// offered or was refused). `refused`: distinct buffers EGL would not import, the first
// one's reason in `refusal`.
struct VideoPathStats {
  std::uint64_t imported = 0, uploaded = 0, refused = 0;
  std::string refusal;
};

// The EGL attribute list (EGL_LINUX_DMA_BUF_EXT) that imports a dmabuf frame: size,
// DRM fourcc, each plane's fd, offset and pitch, the modifier when the driver takes
// modifiers (and the frame has one), and the colour-space hints. Ends with EGL_NONE.
// Refuses a tiled modifier the driver cannot be told about.
Result<std::vector<std::int32_t>> dmabuf_image_attributes(const VideoFrame& frame, bool with_modifier);

}  // namespace arkiosk::render

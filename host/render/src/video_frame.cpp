#include "arkiosk/render/video_frame.hpp"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <string>

namespace arkiosk::render {

namespace {

// DRM fourccs (drm_fourcc.h), spelled here so render needs no libdrm headers.
constexpr std::int32_t fourcc(char a, char b, char c, char d) {
  return static_cast<std::int32_t>(static_cast<std::uint32_t>(a) | (static_cast<std::uint32_t>(b) << 8) |
                                   (static_cast<std::uint32_t>(c) << 16) | (static_cast<std::uint32_t>(d) << 24));
}
constexpr std::int32_t kDrmBgr888 = fourcc('B', 'G', '2', '4');  // bytes R, G, B in memory
constexpr std::int32_t kDrmNv12 = fourcc('N', 'V', '1', '2');
constexpr std::int32_t kDrmYuv420 = fourcc('Y', 'U', '1', '2');
constexpr std::int32_t kDrmYuyv = fourcc('Y', 'U', 'Y', 'V');

}  // namespace

VideoFrame view_of(const RgbImage& image) {
  VideoFrame f;
  f.format = PixelFormat::rgb24;
  f.size = image.size;
  f.planes[0] = {image.rgb.data(), 3 * image.size.width};
  return f;
}

YuvToRgb yuv_to_rgb(YuvMatrix matrix, YuvRange range) {
  // R = Y + 2(1-Kr) Cr;  B = Y + 2(1-Kb) Cb;  G = (Y - Kr R - Kb B) / Kg  (ITU-R BT.601 / BT.709)
  const double kr = matrix == YuvMatrix::bt601 ? 0.299 : 0.2126;
  const double kb = matrix == YuvMatrix::bt601 ? 0.114 : 0.0722;
  const double kg = 1.0 - kr - kb;
  // Limited range: Y in 16..235 and chroma in 16..240 of 255.
  const double y_scale = range == YuvRange::limited ? 255.0 / 219.0 : 1.0;
  const double c_scale = range == YuvRange::limited ? 255.0 / 224.0 : 1.0;
  const double y_offset = range == YuvRange::limited ? 16.0 / 255.0 : 0.0;
  const double m[9] = {y_scale, 0.0, 2.0 * (1.0 - kr) * c_scale,
                       y_scale, -2.0 * kb * (1.0 - kb) / kg * c_scale, -2.0 * kr * (1.0 - kr) / kg * c_scale,
                       y_scale, 2.0 * (1.0 - kb) * c_scale, 0.0};
  YuvToRgb out{};
  for (int i = 0; i < 9; ++i) out.matrix[static_cast<std::size_t>(i)] = static_cast<float>(m[i]);
  out.offset = {static_cast<float>(y_offset), 128.0f / 255.0f, 128.0f / 255.0f};
  return out;
}

Result<std::vector<std::int32_t>> dmabuf_image_attributes(const VideoFrame& frame, bool with_modifier) {
  if (!frame.is_dmabuf()) return fail(Errc::invalid_argument, "video frame names no dmabuf");
  if (auto ok = check_video_frame(frame); !ok) return tl::unexpected(ok.error());
  constexpr std::uint64_t kInvalid = 0x00ffffffffffffffULL, kLinear = 0;
  // Without the modifiers extension only an implicit or linear layout can be described;
  // a tiled buffer imported as if linear would show as garbage.
  if (!with_modifier && frame.modifier != kInvalid && frame.modifier != kLinear) {
    return fail(Errc::device, "the camera's dmabuf has a tiled layout (modifier " + std::to_string(frame.modifier) +
                                  ") and this EGL lacks EGL_EXT_image_dma_buf_import_modifiers");
  }
  with_modifier = with_modifier && frame.modifier != kInvalid;  // implicit: say nothing
  const std::int32_t drm_format = frame.format == PixelFormat::rgb24  ? kDrmBgr888
                                  : frame.format == PixelFormat::nv12 ? kDrmNv12
                                  : frame.format == PixelFormat::yuyv ? kDrmYuyv
                                                                      : kDrmYuv420;
  std::vector<std::int32_t> a = {EGL_WIDTH, frame.size.width, EGL_HEIGHT, frame.size.height,
                                 EGL_LINUX_DRM_FOURCC_EXT, drm_format};
  // The plane attributes are not consecutive numbers, so they are listed per plane.
  static constexpr std::int32_t plane_keys[3][5] = {
      {EGL_DMA_BUF_PLANE0_FD_EXT, EGL_DMA_BUF_PLANE0_OFFSET_EXT, EGL_DMA_BUF_PLANE0_PITCH_EXT,
       EGL_DMA_BUF_PLANE0_MODIFIER_LO_EXT, EGL_DMA_BUF_PLANE0_MODIFIER_HI_EXT},
      {EGL_DMA_BUF_PLANE1_FD_EXT, EGL_DMA_BUF_PLANE1_OFFSET_EXT, EGL_DMA_BUF_PLANE1_PITCH_EXT,
       EGL_DMA_BUF_PLANE1_MODIFIER_LO_EXT, EGL_DMA_BUF_PLANE1_MODIFIER_HI_EXT},
      {EGL_DMA_BUF_PLANE2_FD_EXT, EGL_DMA_BUF_PLANE2_OFFSET_EXT, EGL_DMA_BUF_PLANE2_PITCH_EXT,
       EGL_DMA_BUF_PLANE2_MODIFIER_LO_EXT, EGL_DMA_BUF_PLANE2_MODIFIER_HI_EXT}};
  for (int p = 0; p < plane_count(frame.format); ++p) {
    const auto& keys = plane_keys[p];
    const DmabufPlane& plane = frame.dmabuf[static_cast<std::size_t>(p)];
    a.insert(a.end(), {keys[0], plane.fd, keys[1], static_cast<std::int32_t>(plane.offset), keys[2],
                       static_cast<std::int32_t>(plane.stride)});
    if (with_modifier) {
      a.insert(a.end(), {keys[3], static_cast<std::int32_t>(frame.modifier & 0xffffffffu), keys[4],
                         static_cast<std::int32_t>(frame.modifier >> 32)});
    }
  }
  if (frame.format != PixelFormat::rgb24) {
    a.insert(a.end(), {EGL_YUV_COLOR_SPACE_HINT_EXT,
                       frame.matrix == YuvMatrix::bt601 ? EGL_ITU_REC601_EXT : EGL_ITU_REC709_EXT,
                       EGL_SAMPLE_RANGE_HINT_EXT,
                       frame.range == YuvRange::full ? EGL_YUV_FULL_RANGE_EXT : EGL_YUV_NARROW_RANGE_EXT});
  }
  a.push_back(EGL_NONE);
  return a;
}

}  // namespace arkiosk::render

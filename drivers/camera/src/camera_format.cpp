// The camera pixel formats, by their libcamera names, and the libcamera entry points of
// a build without libcamera.
#include <algorithm>
#include <cctype>
#include <charconv>

#include "arkiosk/camera/libcamera_source.hpp"

namespace arkiosk::camera {
namespace {

constexpr CameraFormat kFormats[] = {
    {PixelFormat::nv12},  // CaptureFormat's order
    {PixelFormat::i420},
    {PixelFormat::rgb24},
    {PixelFormat::yuyv},
    {PixelFormat::rgb24, CameraWire::mjpeg},
};

std::string upper(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return s;
}

}  // namespace

CameraFormat camera_format_of(CaptureFormat format) { return kFormats[static_cast<std::size_t>(format)]; }

Result<CameraFormat> parse_camera_format(const std::string& name) {
  const std::string key = upper(name);
  if (auto f = enum_named<CaptureFormat>(key)) return camera_format_of(*f);
  // The name people reach for first: say what they would get.
  if (key == "RGB888") {
    return fail(Errc::invalid_argument,
                "camera format 'RGB888' is B,G,R in memory (libcamera and DRM name packed RGB by "
                "the bits of a little-endian word); for R,G,B ask for BGR888");
  }
  std::string list;
  for (const auto& n : enum_choices<CaptureFormat>()) list += (list.empty() ? "" : ", ") + n;
  return fail(Errc::invalid_argument, "camera format '" + name + "' is not supported; use one of " + list +
                                          " (YUV420 is I420; BGR888 is R,G,B in memory; YUYV and MJPEG are a USB "
                                          "webcam's, MJPEG decoded on the CPU)");
}

#ifndef ARKIOSK_CAMERA_WITH_LIBCAMERA
namespace {
constexpr const char* kNoLibcamera =
    "built without libcamera support (install libcamera-dev, configure with "
    "-DARKIOSK_WITH_LIBCAMERA=ON)";
}

Result<std::vector<CameraInfo>> list_cameras() { return fail(Errc::not_found, kNoLibcamera); }

Result<std::unique_ptr<FrameSource>> open_libcamera(const LibcameraOptions&) {
  return fail(Errc::not_found, kNoLibcamera);
}
#endif

Result<std::size_t> choose_camera(const std::vector<std::string>& ids, const std::string& wanted) {
  if (ids.empty()) return fail(Errc::not_found, "no camera is attached (libcamera found none)");
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (ids[i] == wanted) return i;
  std::size_t index = 0;
  const char* end = wanted.data() + wanted.size();
  if (!wanted.empty() && std::from_chars(wanted.data(), end, index).ptr == end && index < ids.size()) return index;
  std::string present;
  for (std::size_t i = 0; i < ids.size(); ++i) present += (i ? ", " : "") + std::to_string(i) + ": " + ids[i];
  return fail(Errc::not_found, "no camera '" + wanted + "'; give an id or an index of those attached (" + present + ")");
}

}  // namespace arkiosk::camera

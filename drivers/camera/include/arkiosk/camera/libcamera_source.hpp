#pragma once
// The box's camera through libcamera (Debian 12: libcamera 0.0.3): enumeration, a
// viewfinder stream (size, pixel format, frame rate) and the request loop, behind
// FrameSource. Buffers are mmapped once and handed out without a copy; a frame's
// request is queued again when the last copy of the frame is dropped. A camera that
// delivers nothing within the stall timeout is stopped and started again (as
// rpicam-apps does), and status() says so, rather than the program failing.
#include <string>
#include <vector>

#include "arkiosk/camera/frame_source.hpp"
#include "arkiosk/core/enum_names.hpp"

namespace arkiosk::camera {

struct CameraInfo {
  std::string id;        // libcamera's id, stable across boots for a given port
  std::string model;     // properties::Model, when the pipeline knows it
  std::string location;  // "front", "back", "external" or ""
};

// Starts a libcamera CameraManager and lists what it finds. An empty list is not an
// error (no camera attached); a manager that cannot start is.
Result<std::vector<CameraInfo>> list_cameras();

struct LibcameraOptions {
  std::string camera = "0";    // a camera id, or its index in list_cameras()
  ImageSize size{1280, 720};
  std::string format = "NV12";  // NV12, YUV420 (I420), BGR888 (R,G,B in memory), YUYV or MJPEG: parse_camera_format
  double fps = 30.0;
  int buffers = 4;
  TimeNs stall_timeout_ns = 1'000'000'000;  // no frame for this long: restart the camera
  // Where the frames' memory comes from: empty, the camera's own (libcamera allocates);
  // else each buffer is a dmabuf from here, which the camera fills: the display's card
  // (Display::buffer_allocator), so the renderer imports memory of its own device where
  // it cannot import the camera's (virtio-gpu on Linux 6.1). docs/camera.md.
  DmabufAllocator allocate;
};

// What a camera sends, and so how its frames reach the renderer: as they are (NV12,
// I420, RGB24, YUYV: the formats the renderer samples, straight from the camera's
// buffers), or decoded on the CPU first, as a USB webcam's MJPEG is (into RGB24:
// webcam_formats.hpp).
enum class CameraWire { direct, mjpeg };
struct CameraFormat {
  PixelFormat delivered = PixelFormat::nv12;  // what the frames handed out are
  CameraWire wire = CameraWire::direct;
};

// The formats one may ask a camera for, by their libcamera (DRM fourcc) names: the
// configuration's camera.format. libcamera and DRM name packed RGB by the bits of a
// little-endian word, so BGR888 is R,G,B in memory (our rgb24).
enum class CaptureFormat { nv12, yuv420, bgr888, yuyv, mjpeg };
inline constexpr EnumName<CaptureFormat> kCaptureFormatNames[] = {
    {CaptureFormat::nv12, "NV12"},   {CaptureFormat::yuv420, "YUV420"}, {CaptureFormat::bgr888, "BGR888"},
    {CaptureFormat::yuyv, "YUYV"},   {CaptureFormat::mjpeg, "MJPEG"},   {CaptureFormat::yuv420, "I420", {}, true},
};
constexpr std::span<const EnumName<CaptureFormat>> enum_names(CaptureFormat) { return kCaptureFormatNames; }
CameraFormat camera_format_of(CaptureFormat format);

// A camera format by its name in any case (NV12, YUV420, BGR888, YUYV or MJPEG). Fails
// naming the format and listing the supported ones.
Result<CameraFormat> parse_camera_format(const std::string& name);

// Which of the cameras present (their ids, in libcamera's order) `wanted` names: its id,
// or else its index. Pure, so the choice is tested without a camera; fails saying none
// is attached, or naming the ones that are.
Result<std::size_t> choose_camera(const std::vector<std::string>& ids, const std::string& wanted);

// Opens and starts the camera. Fails with a clear message when there is no camera, when
// the id or index names none (listing those present), or when the camera cannot deliver
// the size or format asked for (naming what it offers instead).
Result<std::unique_ptr<FrameSource>> open_libcamera(const LibcameraOptions& options);

}  // namespace arkiosk::camera

#pragma once
// A USB webcam as a device for the USB/IP server: a UVC 1.1 camera (USB Video Class,
// "Universal Serial Bus Device Class Definition for Video Devices" 1.1), so that the
// kernel's uvcvideo binds it and libcamera's UVC pipeline handler finds it, as it
// would a webcam a kiosk builder plugs in. High speed; one video streaming interface
// with a bulk IN endpoint (one alternate setting: uvcvideo then streams over bulk).
//
// Formats (bFormatIndex): 1 uncompressed YUY2 (YUYV 4:2:2), 2 MJPEG, 3 uncompressed
// NV12 (4:2:0, what the renderer samples straight from the camera's buffers); frames
// (bFrameIndex) 1 640x480 and 2 1280x720 in each, 30 fps. The host negotiates with
// the probe and commit controls (UVC 1.1 4.3.1.1, 34 bytes); a commit starts the
// stream, the host's CLEAR_FEATURE(ENDPOINT_HALT) on the endpoint stops it (what
// uvcvideo and Windows send to a bulk camera). Each payload is a
// 2-byte header (FID toggling each frame, EOF on its last payload) and up to
// dwMaxPayloadTransferSize - 2 bytes of the frame, in as many bulk transfers as the
// host's transfer lengths need (uvcvideo's are the payload's size, 16 KiB).
//
// The pictures come from a FrameSupplier, called on the camera's own thread for each
// frame it sends.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "arkiosk/hil_usbip/usbip.hpp"

namespace arkiosk::hil::usbip {

inline constexpr std::uint16_t kUvcVendor = 0x1209, kUvcProduct = 0x000c;  // pid.codes test range

enum class UvcFormat : std::uint8_t { yuyv = 1, mjpeg = 2, nv12 = 3 };  // bFormatIndex
// "yuyv", "mjpeg", "nv12"
const char* uvc_format_name(UvcFormat format);
struct UvcFrameSize {
  int width = 0, height = 0;
};
inline constexpr UvcFrameSize kUvcFrameSizes[] = {{640, 480}, {1280, 720}};  // bFrameIndex 1, 2

// One frame's bytes as the format has them on the wire: YUYV exactly width x height x 2
// bytes, NV12 width x height x 3/2 (the Y rows, then the interleaved Cb Cr rows), MJPEG
// one JPEG. `frame` counts from 0 at each stream start.
using FrameSupplier = std::function<std::vector<std::uint8_t>(UvcFormat, UvcFrameSize, std::uint64_t frame)>;

struct UsbUvcCameraOptions {
  FrameSupplier frames;
  double fps = 30.0;
  std::string serial = "AKC-USBIP-0001";
};

struct UsbUvcCameraCounters {
  std::uint64_t probes = 0, commits = 0;  // SET_CUR on the probe and commit controls
  std::uint64_t streams = 0;              // stream starts (commits while stopped)
  std::uint64_t frames_sent = 0;          // frames whose last payload went out
  std::uint64_t payloads = 0;
  std::uint64_t refused = 0;              // requests the device stalled
  bool streaming = false;
  UvcFormat format = UvcFormat::yuyv;     // as committed
  UvcFrameSize size;
};

class UsbUvcCamera final : public UsbDevice {
 public:
  explicit UsbUvcCamera(UsbUvcCameraOptions options);
  ~UsbUvcCamera() override;  // stops its thread
  UsbUvcCamera(const UsbUvcCamera&) = delete;
  UsbUvcCamera& operator=(const UsbUvcCamera&) = delete;

  // A fresh camera: unconfigured, not streaming, its controls at their defaults. Done
  // by the constructor; call it again before each replug's attach, so the kernel's
  // first requests meet the fresh device.
  void power_cycle();
  // Starts the camera's thread, which sends its frames to server (attached already),
  // and stops it (before the server goes away).
  void power_on(Server& server);
  void power_off();

  Speed speed() const override { return Speed::high; }
  ControlReply control(const SetupPacket& setup, std::span<const std::uint8_t> out_data) override;
  void in_token(Server& server, std::uint8_t ep) override;
  std::int32_t out(std::uint8_t ep, std::span<const std::uint8_t> data) override;

  UsbUvcCameraCounters counters() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// The configuration descriptor with every class-specific descriptor (the tests read it).
std::vector<std::uint8_t> uvc_configuration_descriptor();

}  // namespace arkiosk::hil::usbip

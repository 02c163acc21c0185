#pragma once
// The emulated webcam's pictures: one still image (a render of the emulated world,
// such as `arkiosk render frame --mode none` makes) at each frame size the camera
// offers, as the wire has them. YUYV and NV12 are BT.601 limited range, their chroma the
// mean of each 2x2 block (in YUYV, 4:2:0 content in the 4:2:2 container: both formats
// carry the same samples, so a test can expect the same pixels from either); MJPEG is a
// baseline JPEG. Made
// once per format and size, on first use.
#include <cstdint>
#include <filesystem>
#include <map>
#include <mutex>
#include <utility>
#include <vector>

#include "arkiosk/core/error.hpp"
#include "arkiosk/hil_usbip/usb_uvc_camera.hpp"

namespace arkiosk::hil::usbip {

// R, G, B rows to YUYV (Y0 U Y1 V); width and height even.
std::vector<std::uint8_t> rgb_to_yuyv(const std::uint8_t* rgb, int width, int height);
// YUYV (as rgb_to_yuyv makes it) to NV12: the same luma, each 2x2 block's one chroma pair.
std::vector<std::uint8_t> yuyv_to_nv12(const std::vector<std::uint8_t>& yuyv, int width, int height);

class WebcamPictures {
 public:
  // Loads the image (PNG, PPM...). Fails naming the file.
  static Result<WebcamPictures> load(const std::filesystem::path& image, int jpeg_quality = 90);
  // The picture resized to size (area averaging), in format.
  const std::vector<std::uint8_t>& frame(UvcFormat format, UvcFrameSize size);
  // The resized picture itself, R, G, B rows: the truth a test compares with.
  std::vector<std::uint8_t> rgb(UvcFrameSize size) const;

 private:
  struct Image;
  explicit WebcamPictures(std::shared_ptr<const Image> image, int quality) : image_(std::move(image)), quality_(quality) {}
  std::shared_ptr<const Image> image_;
  int quality_;
  std::shared_ptr<std::mutex> mutex_ = std::make_shared<std::mutex>();
  std::map<std::pair<int, std::pair<int, int>>, std::vector<std::uint8_t>> made_;
};

}  // namespace arkiosk::hil::usbip

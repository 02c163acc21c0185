// Fuzz target: a USB webcam's frames (camera/webcam_formats.hpp) over arbitrary bytes,
// as a broken or hostile camera could send them. The first two bytes choose the size
// the stream claims (2..64 x 2..64); the rest is the frame, tried as Motion-JPEG.
// Properties: never crashes, never writes past the output; a refusal says why.
#include <cstdint>
#include <span>
#include <vector>

#include "fuzz_require.hpp"

#include "arkiosk/camera/webcam_formats.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace arkiosk::camera;
  if (size < 2) return 0;
  const arkiosk::ImageSize claimed{2 + (data[0] % 32) * 2, 2 + (data[1] % 32) * 2};
  const std::span<const std::uint8_t> frame(data + 2, size - 2);
  const std::size_t pixels = std::size_t(claimed.width) * std::size_t(claimed.height);
  std::vector<std::uint8_t> rgb(pixels * 3 + 16, 0xA5);
  if (auto ok = mjpeg_to_rgb24(frame, claimed, std::span(rgb).first(pixels * 3)); !ok)
    fuzz_require(!ok.error().message.empty(), "a refused MJPEG frame says why");
  for (std::size_t i = pixels * 3; i < rgb.size(); ++i) fuzz_require(rgb[i] == 0xA5, "nothing written past the RGB frame");
  return 0;
}

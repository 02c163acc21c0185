#pragma once
// Motion-JPEG, the compressed format a USB webcam sends (UVC 1.1), which the renderer
// cannot sample: each frame is decoded into RGB24 on the CPU first. (A webcam's other
// format, packed YUYV 4:2:2, the renderer samples itself.) A pure function, for the
// libcamera source with camera.format = "MJPEG" (docs/camera.md).
#include <cstdint>
#include <span>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/error.hpp"

namespace arkiosk::camera {

// One Motion-JPEG frame into RGB24 (R, G, B; width x 3 bytes a row, no padding),
// through OpenCV's imdecode (libjpeg-turbo). Frames without Huffman tables, as many
// webcams send them, decode with JPEG's standard tables; padding after the end marker
// is ignored. The frame header's size is checked before decoding. Fails naming what is
// wrong: not a JPEG, truncated or corrupt, a size other than `size`, too small an output.
Status mjpeg_to_rgb24(std::span<const std::uint8_t> jpeg, ImageSize size, std::span<std::uint8_t> rgb);

}  // namespace arkiosk::camera

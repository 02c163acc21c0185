#pragma once
// The formats a USB webcam sends (UVC 1.1): packed YUYV 4:2:2 and Motion-JPEG. The
// renderer samples NV12, I420 and RGB24 (core/video_frame.hpp), so a frame in either is
// turned into one of those first, on the CPU: YUYV into I420 (the chroma of each two
// rows averaged, as 4:2:2 becomes 4:2:0), an MJPEG frame decoded into RGB24. Pure
// functions, for the libcamera source with a camera that offers only these
// (camera.format = "YUYV" or "MJPEG": docs/camera.md).
#include <cstdint>
#include <span>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/error.hpp"

namespace arkiosk::camera {

// Bytes of an I420 frame of this size (even width and height).
std::size_t i420_bytes(ImageSize size);

// YUYV (Y0 U Y1 V per two pixels, `stride` bytes a row) to I420 planes packed one
// after the other in `i420` (Y, then U and V at half size, no padding). Fails naming
// what is wrong: an odd or non-positive size, a stride under 2 x width, too few bytes.
Status yuyv_to_i420(std::span<const std::uint8_t> yuyv, int stride, ImageSize size, std::span<std::uint8_t> i420);

// One Motion-JPEG frame into RGB24 (R, G, B; width x 3 bytes a row, no padding),
// through OpenCV's imdecode (libjpeg-turbo). Frames without Huffman tables, as many
// webcams send them, decode with JPEG's standard tables; padding after the end marker
// is ignored. The frame header's size is checked before decoding. Fails naming what is
// wrong: not a JPEG, truncated or corrupt, a size other than `size`, too small an output.
Status mjpeg_to_rgb24(std::span<const std::uint8_t> jpeg, ImageSize size, std::span<std::uint8_t> rgb);

}  // namespace arkiosk::camera

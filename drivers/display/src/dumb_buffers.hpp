#pragma once
// The KMS card's dumb buffers as dmabufs, for the camera to fill: memory the card's own
// EGL imports whatever its driver can import from other devices (virtio-gpu on Linux 6.1
// imports none: the camera's own buffers fail there with ENODEV). See docs/camera.md,
// "Buffers from the display".
#include <string>

#include "arkiosk/core/video_frame.hpp"

namespace arkiosk::display {

// An allocator on the open card `fd` (duplicated: it may outlive the caller's), or an
// empty one where the card cannot export PRIME buffers, with the reason in `why_not`.
DmabufAllocator dumb_buffer_allocator(int fd, const std::string& path, std::string* why_not);

}  // namespace arkiosk::display

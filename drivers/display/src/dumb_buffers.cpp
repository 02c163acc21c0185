#include "dumb_buffers.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <xf86drm.h>

#include <cerrno>
#include <cstring>
#include <memory>

namespace arkiosk::display {

DmabufAllocator dumb_buffer_allocator(int fd, const std::string& path, std::string* why_not) {
  std::uint64_t prime = 0;
  if (drmGetCap(fd, DRM_CAP_PRIME, &prime) != 0 || (prime & DRM_PRIME_CAP_EXPORT) == 0) {
    if (why_not != nullptr) *why_not = path + " cannot export its buffers as dmabufs (no PRIME export)";
    return {};
  }
  std::uint64_t dumb = 0;
  if (drmGetCap(fd, DRM_CAP_DUMB_BUFFER, &dumb) != 0 || dumb == 0) {
    if (why_not != nullptr) *why_not = path + " has no dumb buffers";
    return {};
  }
  const int own = ::fcntl(fd, F_DUPFD_CLOEXEC, 0);
  if (own < 0) {
    if (why_not != nullptr) *why_not = path + ": cannot duplicate its fd: " + std::strerror(errno);
    return {};
  }
  auto card = std::shared_ptr<int>(new int(own), [](int* f) {
    ::close(*f);
    delete f;
  });
  return [card, path](std::size_t bytes) -> Result<int> {
    // 32-bit pixels, 4096-byte rows: the one depth every driver's dumb buffers take
    // (virtio-gpu refuses any other); the camera sees only bytes.
    constexpr std::size_t kRow = 4096;
    drm_mode_create_dumb create{};
    create.width = kRow / 4;
    create.height = static_cast<std::uint32_t>((bytes + kRow - 1) / kRow);
    create.bpp = 32;
    if (drmIoctl(*card, DRM_IOCTL_MODE_CREATE_DUMB, &create) != 0) {
      const int e = errno;
      return fail(Errc::device, path + ": cannot make a dumb buffer of " + std::to_string(bytes) +
                                    " bytes: " + std::strerror(e));
    }
    int dmabuf = -1;
    const int rc = drmPrimeHandleToFD(*card, create.handle, DRM_CLOEXEC | DRM_RDWR, &dmabuf);
    const int e = errno;
    drm_mode_destroy_dumb destroy{create.handle};
    drmIoctl(*card, DRM_IOCTL_MODE_DESTROY_DUMB, &destroy);  // the dmabuf keeps the buffer
    if (rc != 0) return fail(Errc::device, path + ": cannot export a dumb buffer as a dmabuf: " + std::strerror(e));
    return dmabuf;
  };
}

}  // namespace arkiosk::display

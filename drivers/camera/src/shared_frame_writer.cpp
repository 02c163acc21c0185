// The writing end of the shared camera: creates the object, and publishes each frame
// into the next slot under that slot's seqlock.
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "shared_frames_channel.hpp"

namespace arkiosk::camera {
namespace {

std::string os_error(const std::string& what) { return what + ": " + std::strerror(errno); }

// A leftover object of a writer that died (kill -9 leaves it behind) may be replaced;
// anything else under the name is kept, and the error says why.
Status claim_leftover(const std::string& name) {
  const int fd = ::shm_open(name.c_str(), O_RDONLY, 0);
  if (fd < 0) return errno == ENOENT ? Status{} : fail(Errc::io, os_error("shared camera '" + name + "'"));
  std::array<std::byte, kSharedFramesDescriptionBytes> header{};
  struct stat st {};
  const bool read_ok = ::fstat(fd, &st) == 0 && ::pread(fd, header.data(), header.size(), 0) == std::ssize(header);
  ::close(fd);
  auto layout = parse_shared_frames_header(header, read_ok ? static_cast<std::uint64_t>(st.st_size) : 0);
  if (!layout) {
    return fail(Errc::io, "shared camera '" + name + "' already exists and is not a camera this build reads (" +
                              layout.error().message + "): give another name, or remove /dev/shm" + name);
  }
  if (detail::process_alive(layout->writer_pid)) {
    return fail(Errc::io, "shared camera '" + name + "' already exists and its writer (pid " +
                              std::to_string(layout->writer_pid) + ") is running: give another name");
  }
  ::shm_unlink(name.c_str());
  return {};
}

}  // namespace

Result<SharedFrameWriter> SharedFrameWriter::create(const std::string& name, ImageSize size, PixelFormat format,
                                                    std::uint32_t slots) {
  if (auto ok = check_shared_name(name); !ok) return tl::unexpected(ok.error());
  auto layout = shared_frames_layout(size, format, slots, static_cast<std::int32_t>(::getpid()));
  if (!layout) return tl::unexpected(layout.error());

  SharedFrameWriter w;
  w.name_ = name;
  w.layout_ = *layout;
  w.fd_ = ::shm_open(name.c_str(), O_RDWR | O_CREAT | O_EXCL, 0600);
  if (w.fd_ < 0 && errno == EEXIST) {
    if (auto ok = claim_leftover(name); !ok) return tl::unexpected(ok.error());
    w.fd_ = ::shm_open(name.c_str(), O_RDWR | O_CREAT | O_EXCL, 0600);
  }
  if (w.fd_ < 0) return fail(Errc::io, os_error("cannot create shared camera '" + name + "'"));
  const auto bytes = static_cast<off_t>(layout->object_bytes());
  // fallocate, not only ftruncate: a full /dev/shm fails here, not as SIGBUS mid-frame.
  if (::ftruncate(w.fd_, bytes) != 0 || (errno = ::posix_fallocate(w.fd_, 0, bytes)) != 0) {
    return fail(Errc::io, os_error("shared camera '" + name + "': cannot reserve " + std::to_string(bytes) +
                                   " bytes (is /dev/shm full?)"));  // ~SharedFrameWriter unlinks it
  }
  void* map = ::mmap(nullptr, static_cast<std::size_t>(bytes), PROT_READ | PROT_WRITE, MAP_SHARED, w.fd_, 0);
  if (map == MAP_FAILED) return fail(Errc::io, os_error("shared camera '" + name + "': cannot map it"));
  w.base_ = static_cast<std::byte*>(map);
  w.staging_ = std::make_unique<std::uint64_t[]>(detail::frame_words(w.layout_));

  // The description first, the magic last: a reader that sees the magic sees the rest.
  const auto header = pack_shared_frames_header(w.layout_);
  std::memcpy(w.base_ + 8, header.data() + 8, header.size() - 8);
  detail::field<std::uint32_t>(w.base_, detail::at::state).store(detail::kWriterOpen, std::memory_order_relaxed);
  std::uint64_t magic = 0;
  std::memcpy(&magic, header.data(), sizeof magic);
  detail::field<std::uint64_t>(w.base_, detail::at::magic).store(magic, std::memory_order_release);
  return w;
}

SharedFrameWriter::SharedFrameWriter(SharedFrameWriter&& other) noexcept { *this = std::move(other); }

SharedFrameWriter& SharedFrameWriter::operator=(SharedFrameWriter&& other) noexcept {
  if (this != &other) {
    close();
    name_ = std::move(other.name_);
    fd_ = std::exchange(other.fd_, -1);
    base_ = std::exchange(other.base_, nullptr);
    layout_ = other.layout_;
    published_ = other.published_;
    staging_ = std::move(other.staging_);
  }
  return *this;
}

SharedFrameWriter::~SharedFrameWriter() { close(); }

void SharedFrameWriter::close() {
  if (base_ != nullptr) {
    detail::field<std::uint32_t>(base_, detail::at::state).store(detail::kWriterClosed, std::memory_order_release);
    detail::field<std::uint32_t>(base_, detail::at::wake).fetch_add(1, std::memory_order_release);
    detail::wake_all(base_);
    ::munmap(base_, layout_.object_bytes());
    base_ = nullptr;
  }
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
    ::shm_unlink(name_.c_str());
  }
}

Status SharedFrameWriter::publish(const VideoFrame& frame, TimeNs t_ns) {
  if (base_ == nullptr) return fail(Errc::invalid_argument, "shared camera writer: it was moved from");
  if (frame.format != layout_.format || frame.size.width != layout_.size.width ||
      frame.size.height != layout_.size.height) {
    return fail(Errc::invalid_argument, "shared camera '" + name_ + "': a " + std::to_string(frame.size.width) + "x" +
                                            std::to_string(frame.size.height) + " " + format_name(frame.format) +
                                            " frame, but the channel carries " + std::to_string(layout_.size.width) +
                                            "x" + std::to_string(layout_.size.height) + " " +
                                            format_name(layout_.format));
  }
  if (frame.is_dmabuf() && frame.planes[0].data == nullptr) {
    return fail(Errc::invalid_argument, "shared camera '" + name_ + "': the frame is only in a dmabuf; map it first");
  }
  VideoFrame cpu = frame;
  cpu.dmabuf = {};  // check the CPU planes, which are what is copied
  if (auto ok = check_video_frame(cpu); !ok) return ok;

  // Packed into whole words first, whatever the strides, so the slot is written by
  // aligned word stores only.
  auto* packed = reinterpret_cast<std::uint8_t*>(staging_.get());
  for (int p = 0; p < plane_count(layout_.format); ++p) {
    const ImageSize ps = plane_size(layout_.format, layout_.size, p);
    const auto row = static_cast<std::size_t>(ps.width * bytes_per_pixel(layout_.format, p));
    std::uint8_t* to = packed + detail::plane_offset(layout_, p);
    for (int r = 0; r < ps.height; ++r) {
      std::memcpy(to + static_cast<std::size_t>(r) * row,
                  frame.planes[p].data + static_cast<std::ptrdiff_t>(r) * frame.planes[p].stride, row);
    }
  }

  std::byte* slot = detail::slot_at(base_, layout_, published_);
  auto seq = detail::field<std::uint64_t>(slot, detail::at::slot_seq);
  const std::uint64_t s = seq.load(std::memory_order_relaxed);
  seq.store(s + 1, std::memory_order_relaxed);  // odd: being written; the release stores below keep it first
  detail::field<TimeNs>(slot, detail::at::slot_t_ns).store(t_ns, std::memory_order_release);
  detail::field<std::uint64_t>(slot, detail::at::slot_sequence).store(published_, std::memory_order_release);
  detail::store_words(slot + kSharedSlotHeaderBytes, staging_.get(), detail::frame_words(layout_));
  seq.store(s + 2, std::memory_order_release);  // even: complete

  ++published_;
  detail::field<std::uint64_t>(base_, detail::at::published).store(published_, std::memory_order_release);
  detail::field<std::uint32_t>(base_, detail::at::wake).fetch_add(1, std::memory_order_release);
  detail::wake_all(base_);
  return {};
}

}  // namespace arkiosk::camera

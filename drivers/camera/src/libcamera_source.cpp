// The libcamera backend (libcamera 0.0.3, Debian 12): one viewfinder stream, a fixed set
// of requests that go round between libcamera and the frames handed out, and a stall
// watchdog. See docs/camera.md, "libcamera".
//
// Threads: libcamera completes requests on its own thread (requestCompleted); next() runs
// on the consumer's; a frame may be dropped on any thread. All three meet in Shared, under
// one mutex. libcamera calls made under that mutex never wait for libcamera's thread
// (queueRequest only posts a message); Camera::stop() does wait for it, so it is always
// called with the mutex released. next() is for one consumer thread at a time.
#include <fcntl.h>
#include <linux/dma-buf.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <deque>
#include <mutex>

#include <libcamera/libcamera.h>

#include "arkiosk/camera/libcamera_source.hpp"
#include "arkiosk/camera/webcam_formats.hpp"
#include "frame_pool.hpp"

namespace arkiosk::camera {
namespace {

namespace lc = libcamera;

std::string errno_text(int e) { return std::strerror(e); }

// libcamera 0.0.3 allows one CameraManager per process (a second one is a fatal error
// inside libcamera), so list_cameras() and every open source share this one. It stops
// when the last user lets go; a new one is only made after the old one is gone.
class ManagerRegistry {
 public:
  static Result<std::shared_ptr<lc::CameraManager>> get() {
    ManagerRegistry& r = instance();
    std::unique_lock lock(r.mutex_);
    if (auto m = r.current_.lock()) return m;
    r.gone_.wait(lock, [&] { return !r.alive_; });  // the last user may be stopping it now
    auto manager = std::make_unique<lc::CameraManager>();
    if (const int rc = manager->start(); rc != 0)
      return fail(Errc::device, "libcamera's camera manager did not start: " + errno_text(-rc));
    std::shared_ptr<lc::CameraManager> shared(manager.release(), [](lc::CameraManager* m) {
      ManagerRegistry& reg = instance();
      std::lock_guard guard(reg.mutex_);
      m->stop();
      delete m;
      reg.alive_ = false;
      reg.gone_.notify_all();
    });
    r.current_ = shared;
    r.alive_ = true;
    return shared;
  }

 private:
  static ManagerRegistry& instance() {
    static ManagerRegistry r;
    return r;
  }
  std::mutex mutex_;
  std::condition_variable gone_;
  std::weak_ptr<lc::CameraManager> current_;
  bool alive_ = false;
};

std::string location_name(const lc::ControlList& properties) {
  switch (properties.get(lc::properties::Location).value_or(-1)) {
    case lc::properties::CameraLocationFront: return "front";
    case lc::properties::CameraLocationBack: return "back";
    case lc::properties::CameraLocationExternal: return "external";
    default: return "";
  }
}

lc::PixelFormat to_libcamera(CameraFormat f) {
  if (f.wire == CameraWire::mjpeg) return lc::formats::MJPEG;
  switch (f.delivered) {
    case PixelFormat::nv12: return lc::formats::NV12;
    case PixelFormat::i420: return lc::formats::YUV420;
    case PixelFormat::rgb24: return lc::formats::BGR888;  // R,G,B in memory
    case PixelFormat::yuyv: return lc::formats::YUYV;
  }
  return {};
}

// What a stream can deliver, for the error when it cannot deliver what was asked.
std::string offered(const lc::StreamFormats& formats) {
  std::string out;
  for (const lc::PixelFormat& pf : formats.pixelformats()) {
    std::string sizes;
    const std::vector<lc::Size> discrete = formats.sizes(pf);
    for (std::size_t i = 0; i < discrete.size() && i < 8; ++i)
      sizes += (i == 0 ? "" : ", ") + discrete[i].toString();
    if (discrete.size() > 8) sizes += ", ...";
    if (sizes.empty()) sizes = formats.range(pf).toString();
    out += (out.empty() ? "" : "; ") + pf.toString() + " " + sizes;
  }
  return out.empty() ? "nothing" : out;
}

// A plane's stride from the luma stride libcamera reports, as libcamera derives it: the
// same for NV12's chroma, half for I420's.
unsigned plane_stride(PixelFormat format, unsigned luma_stride, int plane) {
  return luma_stride / (format == PixelFormat::i420 && plane > 0 ? 2 : 1);
}

TimeNs clock_ns(clockid_t clock) {
  timespec ts{};
  ::clock_gettime(clock, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// controls::SensorTimestamp is documented as CLOCK_BOOTTIME, but the pipelines copy the
// V4L2 buffer timestamp, which is CLOCK_MONOTONIC (libcamera bug 254). The two clocks
// differ only by the time spent suspended; a stamp nearer BOOTTIME's "now" than
// MONOTONIC's is moved back by that difference, so either way t_ns is CLOCK_MONOTONIC.
TimeNs sensor_time_to_monotonic(std::int64_t t) {
  const TimeNs mono = monotonic_ns(), boot = clock_ns(CLOCK_BOOTTIME);
  const TimeNs suspended = boot - mono;
  if (suspended > 0 && std::llabs(t - boot) < std::llabs(t - mono)) return t - suspended;
  return t;
}

// The CPU mappings and our own dmabuf descriptors of every buffer. Frames share it, so a
// frame still held when the source is gone keeps valid pixels and fds (munmap and close
// happen when the last of them goes).
struct Mappings {
  struct Map {
    int source_fd = -1;  // libcamera's descriptor
    int fd = -1;         // our dup of it
    std::uint8_t* base = nullptr;
    std::size_t length = 0;
  };
  std::vector<Map> maps;

  Mappings() = default;
  Mappings(const Mappings&) = delete;
  Mappings& operator=(const Mappings&) = delete;
  ~Mappings() {
    for (const Map& m : maps) {
      ::munmap(m.base, m.length);
      ::close(m.fd);
    }
  }

  // Maps each descriptor once, over its whole dmabuf (as libcamera's own apps do: NV12
  // and I420 planes usually share one fd at different offsets). `needed`: the end of the
  // last plane in it.
  Result<Map> map(int fd, std::size_t needed, const std::string& what) {
    auto m = std::find_if(maps.begin(), maps.end(), [fd](const Map& k) { return k.source_fd == fd; });
    if (m == maps.end()) {
      const off_t size = ::lseek(fd, 0, SEEK_END);  // the dmabuf's size, where the exporter says
      auto made = map_whole(fd, size > 0 ? static_cast<std::size_t>(size) : needed, what);
      if (!made) return made;
      m = maps.insert(maps.end(), *made);
    }
    if (m->length < needed) {
      return fail(Errc::device, what + ": its dmabuf holds " + std::to_string(m->length) +
                                    " bytes, the planes need " + std::to_string(needed));
    }
    return *m;
  }

  static Result<Map> map_whole(int fd, std::size_t length, const std::string& what) {
    Map m{fd, ::fcntl(fd, F_DUPFD_CLOEXEC, 0), nullptr, length};
    if (m.fd < 0) return fail(Errc::io, what + ": cannot duplicate its dmabuf fd: " + errno_text(errno));
    void* base = ::mmap(nullptr, length, PROT_READ, MAP_SHARED, m.fd, 0);
    if (base == MAP_FAILED) {
      const int e = errno;
      ::close(m.fd);
      return fail(Errc::io,
                  what + ": cannot mmap its dmabuf (" + std::to_string(length) + " bytes): " + errno_text(e));
    }
    m.base = static_cast<std::uint8_t*>(base);
    return m;
  }
};

// Bracket CPU reads of a dmabuf, so caches are kept coherent where the hardware is not.
void dmabuf_sync(const VideoFrame& view, std::uint64_t flags) {
  int done[3] = {-1, -1, -1};
  for (int p = 0; p < plane_count(view.format); ++p) {
    const int fd = view.dmabuf[static_cast<std::size_t>(p)].fd;
    if (std::find(std::begin(done), std::end(done), fd) != std::end(done)) continue;
    done[p] = fd;
    dma_buf_sync sync{flags | DMA_BUF_SYNC_READ};
    ::ioctl(fd, DMA_BUF_IOCTL_SYNC, &sync);  // EINTR or an exporter without it: reads still work
  }
}

// One buffer and its request, and where it is in its round.
struct Slot {
  enum class At { idle, queued, completed, held };
  lc::Request* request = nullptr;  // owned by LibcameraSource
  At at = At::idle;
  VideoFrame view;  // the buffer's planes, mapped and as dmabufs (a direct format)
  const std::uint8_t* wire = nullptr;  // a converted format's bytes, mapped
  std::size_t wire_length = 0;
  int wire_fd = -1;
};

// What libcamera's thread, the consumer and the frames' deleters share.
struct Shared {
  std::mutex mutex;
  std::condition_variable completed_cv;
  lc::Camera* camera = nullptr;  // used only while `streaming`
  std::vector<Slot> slots;
  std::deque<std::size_t> completed;
  bool streaming = false;
  bool disconnected = false;
  TimeNs last_completion_ns = 0;
  SourceStatus status;

  // With the mutex held.
  void queue(std::size_t i) {
    if (!streaming) {
      slots[i].at = Slot::At::idle;  // queued when the camera starts (again)
      return;
    }
    Slot& slot = slots[i];
    slot.request->reuse(lc::Request::ReuseBuffers);
    // Refused (the camera is stopping or gone): it stays idle and the next start queues it.
    slot.at = camera->queueRequest(slot.request) == 0 ? Slot::At::queued : Slot::At::idle;
  }

  // libcamera's thread: every queued request comes back here, cancelled ones at stop().
  void on_request_completed(lc::Request* request) {
    std::lock_guard lock(mutex);
    const auto i = static_cast<std::size_t>(request->cookie());
    if (request->status() == lc::Request::RequestCancelled) {
      slots[i].at = Slot::At::idle;
      return;
    }
    const bool damaged = std::any_of(request->buffers().begin(), request->buffers().end(), [](const auto& b) {
      return b.second->metadata().status != lc::FrameMetadata::FrameSuccess;
    });
    if (damaged && !completed.empty()) {  // a good older frame waits: keep it, not this one
      queue(i);
      return;
    }
    slots[i].at = Slot::At::completed;
    completed.push_back(i);
    // Only the newest waits: an older frame nobody took goes back to the camera, so a
    // consumer slower than the camera (or one that paused) never starves it, and the
    // frame it takes next is at most a frame time old.
    while (completed.size() > 1) {
      queue(completed.front());
      completed.pop_front();
      ++status.skipped;
    }
    last_completion_ns = monotonic_ns();
    completed_cv.notify_one();
  }

  void on_disconnected() {
    std::lock_guard lock(mutex);
    disconnected = true;
    status.state = "disconnected";
    completed_cv.notify_all();
  }

  // Any thread: the last copy of a frame was dropped.
  void release(std::size_t i) {
    std::lock_guard lock(mutex);
    queue(i);
  }
};

// The deleter of CapturedFrame::buffer.
struct ReturnBuffer {
  std::weak_ptr<Shared> shared;
  std::shared_ptr<const Mappings> mappings;
  std::size_t slot;
  VideoFrame view;
  void operator()(const void*) const {
    dmabuf_sync(view, DMA_BUF_SYNC_END);
    if (auto s = shared.lock()) s->release(slot);  // the source may be gone: then nothing to queue
  }
};

class LibcameraSource final : public FrameSource {
 public:
  LibcameraSource(std::shared_ptr<lc::CameraManager> manager, std::shared_ptr<lc::Camera> camera)
      : manager_(std::move(manager)), camera_(std::move(camera)), id_(camera_->id()) {}

  // Each step fails with a message naming the camera; the destructor undoes what was done.
  Status open(const LibcameraOptions& o, CameraFormat format);

  ~LibcameraSource() override {
    {
      std::lock_guard lock(shared_->mutex);
      shared_->streaming = false;  // from here no deleter touches a request
    }
    if (started_) camera_->stop();  // returns every queued request, cancelled
    camera_->requestCompleted.disconnect(shared_.get());
    camera_->disconnected.disconnect(shared_.get());
    requests_.clear();
    buffers_.clear();
    own_buffers_.clear();
    allocator_.reset();  // frames still held keep their memory through Mappings
    if (acquired_) camera_->release();
    camera_.reset();
    manager_.reset();  // the last user stops the manager
  }

  Result<CapturedFrame> next(TimeNs timeout_ns) override;
  ImageSize size() const override { return size_; }
  std::string describe() const override { return describe_; }
  SourceStatus status() const override {
    std::lock_guard lock(shared_->mutex);
    return shared_->status;
  }

 private:
  Status configure(const LibcameraOptions& o, CameraFormat format);
  Status allocate_buffers(const DmabufAllocator& from);
  Status map_buffers(PixelFormat format);
  Status map_wire_buffers();
  Status add_request(std::size_t b, Slot slot);
  Status convert(const Slot& slot, const lc::FrameBuffer& buffer, CapturedFrame& frame);
  Status frame_rate(double fps);
  Status start();
  Status restart();
  std::string name() const { return "camera " + id_; }

  std::shared_ptr<lc::CameraManager> manager_;
  std::shared_ptr<lc::Camera> camera_;
  std::string id_, describe_;
  ImageSize size_;
  TimeNs stall_timeout_ns_ = 0;
  bool acquired_ = false, started_ = false;
  std::unique_ptr<lc::CameraConfiguration> config_;
  lc::Stream* stream_ = nullptr;
  std::unique_ptr<lc::FrameBufferAllocator> allocator_;  // the camera's own buffers, or
  std::vector<std::unique_ptr<lc::FrameBuffer>> own_buffers_;  // ones in the allocator's dmabufs
  std::vector<lc::FrameBuffer*> buffers_;                      // either, one per request
  std::string buffers_from_;                                   // for describe()
  std::vector<std::unique_ptr<lc::Request>> requests_;
  lc::ControlList start_controls_;
  std::shared_ptr<Mappings> mappings_ = std::make_shared<Mappings>();
  CameraFormat format_;
  std::unique_ptr<detail::FramePool> converted_;  // frames decoded from a webcam's MJPEG
  std::shared_ptr<Shared> shared_ = std::make_shared<Shared>();
  std::uint64_t sequence_base_ = 0, last_sequence_ = 0;  // sequence keeps rising across restarts
};

Status LibcameraSource::open(const LibcameraOptions& o, CameraFormat format) {
  stall_timeout_ns_ = o.stall_timeout_ns;
  if (const int rc = camera_->acquire(); rc != 0) {
    return fail(Errc::device, name() + " cannot be acquired: " + errno_text(-rc) +
                                  (rc == -EBUSY ? " (another process or source is using it)" : ""));
  }
  acquired_ = true;
  if (auto ok = configure(o, format); !ok) return ok;
  format_ = format;
  if (auto ok = allocate_buffers(o.allocate); !ok) return ok;
  if (auto ok = format.wire == CameraWire::direct ? map_buffers(format.delivered) : map_wire_buffers(); !ok) return ok;
  if (auto ok = frame_rate(o.fps); !ok) return ok;
  camera_->requestCompleted.connect(shared_.get(), &Shared::on_request_completed);
  camera_->disconnected.connect(shared_.get(), &Shared::on_disconnected);
  return start();
}

Status LibcameraSource::configure(const LibcameraOptions& o, CameraFormat format) {
  config_ = camera_->generateConfiguration({lc::StreamRole::Viewfinder});
  if (config_ == nullptr || config_->size() != 1)
    return fail(Errc::device, name() + " offers no viewfinder stream");
  lc::StreamConfiguration& cfg = config_->at(0);
  const lc::PixelFormat asked_format = to_libcamera(format);
  const lc::Size asked_size(static_cast<unsigned>(o.size.width), static_cast<unsigned>(o.size.height));
  cfg.pixelFormat = asked_format;
  cfg.size = asked_size;
  cfg.bufferCount = static_cast<unsigned>(o.buffers);
  const std::string asked = asked_size.toString() + " " + asked_format.toString();
  const auto validity = config_->validate();
  // Adjusted may only touch what we did not ask for (the buffer count, the colour space).
  const bool invalid = validity == lc::CameraConfiguration::Invalid;
  if (invalid || cfg.pixelFormat != asked_format || cfg.size != asked_size) {
    const std::string instead =
        invalid ? "" : " (it would give " + cfg.size.toString() + " " + cfg.pixelFormat.toString() + ")";
    return fail(Errc::invalid_argument,
                name() + " cannot deliver " + asked + instead + "; it offers " + offered(cfg.formats()));
  }
  if (const int rc = camera_->configure(config_.get()); rc != 0)
    return fail(Errc::device, name() + " refused the configuration " + cfg.toString() + ": " + errno_text(-rc));
  stream_ = cfg.stream();
  size_ = o.size;
  return {};
}

// The stream's buffers: libcamera's (the camera's own memory, exported as dmabufs), or
// dmabufs from `from` (the display's card), which the camera then fills (V4L2 imports
// them), each plane where libcamera would put it in one of its own.
Status LibcameraSource::allocate_buffers(const DmabufAllocator& from) {
  const lc::StreamConfiguration& cfg = config_->at(0);
  if (!from) {
    allocator_ = std::make_unique<lc::FrameBufferAllocator>(camera_);
    if (const int rc = allocator_->allocate(stream_); rc <= 0)
      return fail(Errc::device, name() + " could not allocate buffers: " + errno_text(rc < 0 ? -rc : ENOMEM));
    for (const auto& b : allocator_->buffers(stream_)) buffers_.push_back(b.get());
    buffers_from_ = "the camera's";
    return {};
  }
  std::vector<unsigned> lengths;  // the planes, one after the other
  if (format_.wire == CameraWire::direct) {
    for (int p = 0; p < plane_count(format_.delivered); ++p) {
      lengths.push_back(plane_stride(format_.delivered, cfg.stride, p) *
                        static_cast<unsigned>(plane_size(format_.delivered, size_, p).height));
    }
  } else {
    lengths.push_back(cfg.frameSize);  // one plane: a JPEG of at most this
  }
  unsigned total = 0;
  for (const unsigned l : lengths) total += l;
  for (unsigned b = 0; b < cfg.bufferCount; ++b) {
    auto fd = from(std::max(total, cfg.frameSize));
    if (!fd) return fail(Errc::device, name() + " buffer " + std::to_string(b) + ": " + fd.error().message);
    const lc::SharedFD shared{lc::UniqueFD(*fd)};
    std::vector<lc::FrameBuffer::Plane> planes;
    unsigned offset = 0;
    for (const unsigned l : lengths) {
      lc::FrameBuffer::Plane plane;
      plane.fd = shared;
      plane.offset = offset;
      plane.length = l;
      planes.push_back(plane);
      offset += l;
    }
    own_buffers_.push_back(std::make_unique<lc::FrameBuffer>(planes));
    buffers_.push_back(own_buffers_.back().get());
  }
  buffers_from_ = "the display's";
  return {};
}

Status LibcameraSource::map_buffers(PixelFormat format) {
  const lc::StreamConfiguration& cfg = config_->at(0);

  VideoFrame view;
  view.format = format;
  view.size = size_;
  view.modifier = 0;  // DRM_FORMAT_MOD_LINEAR: V4L2 buffers are never tiled
  if (cfg.colorSpace) {  // Rec2020's matrix is not sampled: Rec709's is the nearer
    const auto e = cfg.colorSpace->ycbcrEncoding;
    using Encoding = lc::ColorSpace::YcbcrEncoding;
    view.matrix = e == Encoding::Rec709 || e == Encoding::Rec2020 ? YuvMatrix::bt709 : YuvMatrix::bt601;
    view.range = cfg.colorSpace->range == lc::ColorSpace::Range::Full ? YuvRange::full : YuvRange::limited;
  }
  const int planes = plane_count(format);
  std::array<int, 3> stride{};
  for (int p = 0; p < planes; ++p) stride[p] = static_cast<int>(plane_stride(format, cfg.stride, p));

  for (std::size_t b = 0; b < buffers_.size(); ++b) {
    const std::string what = name() + " buffer " + std::to_string(b);
    const auto& fb_planes = buffers_[b]->planes();
    // One FrameBuffer plane may carry every colour plane, one after the other.
    const bool one_plane = fb_planes.size() == 1;
    if (fb_planes.empty() || (!one_plane && fb_planes.size() < static_cast<std::size_t>(planes)))
      return fail(Errc::device, what + " has " + std::to_string(fb_planes.size()) + " planes for " +
                                    format_name(format));
    std::array<int, 3> fd{};
    std::array<std::size_t, 3> offset{}, end{};
    for (int p = 0; p < planes; ++p) {
      const lc::FrameBuffer::Plane& fp = fb_planes[one_plane ? 0 : static_cast<std::size_t>(p)];
      fd[p] = fp.fd.get();
      offset[p] = one_plane && p > 0 ? end[p - 1]
                  : fp.offset == lc::FrameBuffer::Plane::kInvalidOffset ? 0  // V4L2's placeholder
                                                                          : fp.offset;
      const auto rows = static_cast<std::size_t>(plane_size(format, size_, p).height);
      end[p] = offset[p] + static_cast<std::size_t>(stride[p]) * rows;
    }
    for (int p = 0; p < planes; ++p) {
      std::size_t needed = 0;
      for (int q = 0; q < planes; ++q)
        if (fd[q] == fd[p]) needed = std::max(needed, end[q]);
      auto map = mappings_->map(fd[p], needed, what + " plane " + std::to_string(p));
      if (!map) return tl::unexpected(map.error());
      view.planes[p] = {map->base + offset[p], stride[p]};
      view.dmabuf[p] = {map->fd, static_cast<std::uint32_t>(offset[p]), static_cast<std::uint32_t>(stride[p])};
    }
    if (auto ok = check_video_frame(view); !ok) return fail(Errc::device, what + ": " + ok.error().message);

    Slot slot;
    slot.view = view;
    if (auto ok = add_request(b, slot); !ok) return ok;
  }
  describe_ = "libcamera " + id_ + " " + cfg.size.toString() + " " + cfg.pixelFormat.toString() + " (" +
              lc::ColorSpace::toString(cfg.colorSpace) + ", stride " + std::to_string(cfg.stride) + "), " +
              std::to_string(buffers_.size()) + " of " + buffers_from_ + " buffers";
  return {};
}

Status LibcameraSource::add_request(std::size_t b, Slot slot) {
  std::unique_ptr<lc::Request> request = camera_->createRequest(b);
  if (request == nullptr) return fail(Errc::device, name() + " could not create a request");
  if (const int rc = request->addBuffer(stream_, buffers_[b]); rc != 0)
    return fail(Errc::device, name() + " buffer " + std::to_string(b) + " cannot join a request: " + errno_text(-rc));
  slot.request = request.get();
  std::lock_guard lock(shared_->mutex);
  shared_->slots.push_back(slot);
  requests_.push_back(std::move(request));
  return {};
}

// An MJPEG webcam's buffers hold one JPEG each: mapped for the CPU, which decodes each
// frame into a buffer of the source's own (the renderer cannot sample JPEG), so the
// camera's buffer goes straight back to it.
Status LibcameraSource::map_wire_buffers() {
  const lc::StreamConfiguration& cfg = config_->at(0);
  for (std::size_t b = 0; b < buffers_.size(); ++b) {
    const std::string what = name() + " buffer " + std::to_string(b);
    if (buffers_[b]->planes().empty()) return fail(Errc::device, what + " has no plane");
    const lc::FrameBuffer::Plane& plane = buffers_[b]->planes()[0];
    const std::size_t offset = plane.offset == lc::FrameBuffer::Plane::kInvalidOffset ? 0 : plane.offset;
    auto map = mappings_->map(plane.fd.get(), offset + plane.length, what);
    if (!map) return tl::unexpected(map.error());
    Slot slot;
    slot.wire = map->base + offset;
    slot.wire_length = plane.length;
    slot.wire_fd = map->fd;
    if (auto ok = add_request(b, slot); !ok) return ok;
  }
  const std::size_t bytes = std::size_t(size_.width) * std::size_t(size_.height) * 3;
  converted_ = std::make_unique<detail::FramePool>(buffers_.size(), bytes);
  describe_ = "libcamera " + id_ + " " + cfg.size.toString() + " " + cfg.pixelFormat.toString() +
              ", decoded into RGB24, " +
              std::to_string(buffers_.size()) + " of " + buffers_from_ + " buffers";
  return {};
}

// One MJPEG frame into one of the source's own buffers, as RGB24. A truncated or corrupt
// JPEG fails naming what is wrong.
Status LibcameraSource::convert(const Slot& slot, const lc::FrameBuffer& buffer, CapturedFrame& frame) {
  std::shared_ptr<std::vector<std::uint8_t>> pixels = converted_->acquire();
  if (pixels == nullptr) return fail(Errc::timeout, "the consumer holds every converted frame");
  const auto& planes = buffer.metadata().planes();
  const std::size_t used = std::min<std::size_t>(planes.empty() ? 0 : planes[0].bytesused, slot.wire_length);
  const std::span<const std::uint8_t> wire(slot.wire, used);
  dma_buf_sync sync{DMA_BUF_SYNC_START | DMA_BUF_SYNC_READ};
  ::ioctl(slot.wire_fd, DMA_BUF_IOCTL_SYNC, &sync);
  Status ok = mjpeg_to_rgb24(wire, size_, *pixels);
  sync.flags = DMA_BUF_SYNC_END | DMA_BUF_SYNC_READ;
  ::ioctl(slot.wire_fd, DMA_BUF_IOCTL_SYNC, &sync);
  if (!ok) return ok;
  VideoFrame& view = frame.image;
  view = VideoFrame{};
  view.format = format_.delivered;
  view.size = size_;
  std::uint8_t* base = pixels->data();
  view.planes[0] = {base, 3 * size_.width};
  frame.buffer = std::shared_ptr<const void>(pixels, base);
  return {};
}

std::string fps_text(double fps) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g fps", fps);
  return text;
}

// A scalar int64 control limit, or 0 where the pipeline gives none (or gives an array).
std::int64_t limit_us(const lc::ControlValue& v) {
  return v.type() == lc::ControlTypeInteger64 && !v.isArray() ? v.get<std::int64_t>() : 0;
}

// A fixed frame duration where the pipeline has the control (FrameDurationLimits, in µs);
// otherwise the camera keeps its own rate.
Status LibcameraSource::frame_rate(double fps) {
  start_controls_ = lc::ControlList(camera_->controls());
  const auto info = camera_->controls().find(lc::controls::FrameDurationLimits.id());
  if (info == camera_->controls().end()) {
    describe_ += ", at the camera's own rate (it has no FrameDurationLimits)";
    return {};
  }
  const std::int64_t us = std::llround(1e6 / fps);
  const std::int64_t shortest = limit_us(info->second.min()), longest = limit_us(info->second.max());
  if (shortest > 0 && longest > 0 && (us < shortest || us > longest)) {
    return fail(Errc::invalid_argument, name() + " cannot run at " + fps_text(fps) + " at this size; it runs " +
                                            fps_text(1e6 / static_cast<double>(longest)) + " to " +
                                            fps_text(1e6 / static_cast<double>(shortest)));
  }
  start_controls_.set(lc::controls::FrameDurationLimits, {us, us});
  describe_ += ", at " + fps_text(fps);
  return {};
}

Status LibcameraSource::start() {
  if (const int rc = camera_->start(&start_controls_); rc != 0)
    return fail(Errc::device, name() + " did not start: " + errno_text(-rc));
  started_ = true;
  std::lock_guard lock(shared_->mutex);
  shared_->camera = camera_.get();
  shared_->streaming = true;
  shared_->completed.clear();
  shared_->last_completion_ns = monotonic_ns();
  for (std::size_t i = 0; i < shared_->slots.size(); ++i) {
    Slot& slot = shared_->slots[i];
    if (slot.at == Slot::At::completed) slot.at = Slot::At::idle;  // stale: from before a stop
    if (slot.at == Slot::At::idle) shared_->queue(i);
  }
  if (shared_->status.state.empty()) shared_->status.state = "running";
  return {};
}

// Stop and start again, as rpicam-apps does when a camera stops delivering (a sensor that
// lost sync, a CSI-2 receiver that hung): held frames stay valid and are queued when dropped.
Status LibcameraSource::restart() {
  {
    std::lock_guard lock(shared_->mutex);
    shared_->streaming = false;
    shared_->last_completion_ns = monotonic_ns();  // a failed start is tried again a timeout later
    ++shared_->status.restarts;
  }
  if (started_) camera_->stop();
  started_ = false;
  sequence_base_ = last_sequence_ + 1;
  auto ok = start();
  std::lock_guard lock(shared_->mutex);
  shared_->status.state = ok ? "stalled, restarted" : "stalled, restart failed: " + ok.error().message;
  return ok;
}

Result<CapturedFrame> LibcameraSource::next(TimeNs timeout_ns) {
  Shared& s = *shared_;
  const TimeNs wait_ns = std::clamp<TimeNs>(timeout_ns, 0, 86'400'000'000'000);  // a day: no overflow
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::nanoseconds(wait_ns);
  std::unique_lock lock(s.mutex);
  for (;;) {
    if (s.disconnected) return fail(Errc::device, name() + " was disconnected");
    while (!s.completed.empty()) {
      const std::size_t i = s.completed.front();
      s.completed.pop_front();
      Slot& slot = s.slots[i];
      const lc::FrameBuffer* buffer = slot.request->findBuffer(stream_);
      if (buffer == nullptr || buffer->metadata().status != lc::FrameMetadata::FrameSuccess) {
        s.queue(i);  // a damaged frame: straight back to the camera
        continue;
      }
      slot.at = Slot::At::held;
      if (format_.wire == CameraWire::direct) {  // a converted frame counts once it converted
        ++s.status.frames;
        s.status.state = "running";
      }
      lock.unlock();

      CapturedFrame frame;
      const auto stamp = slot.request->metadata().get(lc::controls::SensorTimestamp);
      frame.t_ns = stamp ? sensor_time_to_monotonic(*stamp) : monotonic_ns();
      const std::uint64_t sequence = sequence_base_ + buffer->metadata().sequence;
      if (format_.wire != CameraWire::direct) {
        Status converted = convert(slot, *buffer, frame);
        lock.lock();
        s.queue(i);  // the pixels are ours now: the camera's buffer goes back at once
        if (!converted && converted.error().code == Errc::timeout) {
          ++s.status.skipped;  // the frame is dropped: no buffer of ours to put it in
          return fail(Errc::timeout, name() + ": " + converted.error().message);
        }
        if (!converted) {
          ++s.status.damaged;
          s.status.state = "running, a damaged frame dropped: " + converted.error().message;
          continue;
        }
        ++s.status.frames;
        s.status.state = "running";
        last_sequence_ = frame.sequence = sequence;
        return frame;
      }
      frame.image = slot.view;
      last_sequence_ = frame.sequence = sequence;
      dmabuf_sync(slot.view, DMA_BUF_SYNC_START);
      frame.buffer =
          std::shared_ptr<const void>(slot.view.planes[0].data, ReturnBuffer{shared_, mappings_, i, slot.view});
      return frame;
    }
    if (s.completed_cv.wait_until(lock, deadline) == std::cv_status::timeout && s.completed.empty() &&
        !s.disconnected)
      break;
  }

  // Nothing came. A consumer that holds every buffer starves the camera, and a restart
  // would not help; otherwise a camera silent for the stall timeout is restarted.
  const bool all_held = std::all_of(s.slots.begin(), s.slots.end(),
                                    [](const Slot& slot) { return slot.at == Slot::At::held; });
  const TimeNs silent_ns = monotonic_ns() - s.last_completion_ns;
  lock.unlock();
  const std::string waited =
      name() + " delivered no frame within " + std::to_string(wait_ns / 1'000'000) + " ms";
  if (all_held) return fail(Errc::timeout, waited + " (the consumer holds every buffer)");
  if (silent_ns < stall_timeout_ns_) return fail(Errc::timeout, waited);
  if (auto ok = restart(); !ok)
    return fail(Errc::device, waited + " and could not be restarted: " + ok.error().message);
  return fail(Errc::timeout, waited + "; silent for " + std::to_string(silent_ns / 1'000'000) + " ms, restarted");
}

// Options are checked before libcamera is asked anything, so their errors need no camera.
Status check_options(const LibcameraOptions& o, CameraFormat camera_format) {
  const PixelFormat format = camera_format.delivered;
  const std::string size = std::to_string(o.size.width) + "x" + std::to_string(o.size.height);
  if (o.size.width <= 0 || o.size.height <= 0)
    return fail(Errc::invalid_argument, "camera size " + size + " is empty; give a width and height above 0");
  if (format == PixelFormat::yuyv && o.size.width % 2 != 0)
    return fail(Errc::invalid_argument, "camera size " + size + ": YUYV needs an even width");
  if ((format == PixelFormat::nv12 || format == PixelFormat::i420) && (o.size.width % 2 != 0 || o.size.height % 2 != 0))
    return fail(Errc::invalid_argument, "camera size " + size + ": " + format_name(format) +
                                            " needs an even width and height");
  if (!(o.fps > 0.0) || !std::isfinite(o.fps))
    return fail(Errc::invalid_argument, "camera fps " + std::to_string(o.fps) + " must be above 0");
  if (o.buffers < 2 || o.buffers > 32)
    return fail(Errc::invalid_argument, "camera buffers " + std::to_string(o.buffers) + " must be 2 to 32 "
                                        "(one on screen and one being filled, at least)");
  if (o.stall_timeout_ns <= 0)
    return fail(Errc::invalid_argument, "camera stall timeout must be above 0");
  return {};
}

}  // namespace

Result<std::vector<CameraInfo>> list_cameras() {
  auto manager = ManagerRegistry::get();
  if (!manager) return tl::unexpected(manager.error());
  std::vector<CameraInfo> out;
  for (const auto& camera : (*manager)->cameras()) {
    const lc::ControlList& properties = camera->properties();
    // Model is a std::string before libcamera 0.6 and a std::string_view since.
    out.push_back({camera->id(), std::string(properties.get(lc::properties::Model).value_or("")),
                   location_name(properties)});
  }
  return out;
}

Result<std::unique_ptr<FrameSource>> open_libcamera(const LibcameraOptions& options) {
  auto format = parse_camera_format(options.format);
  if (!format) return tl::unexpected(format.error());
  if (auto ok = check_options(options, *format); !ok) return tl::unexpected(ok.error());

  auto manager = ManagerRegistry::get();
  if (!manager) return tl::unexpected(manager.error());
  const auto cameras = (*manager)->cameras();
  std::vector<std::string> ids;
  for (const auto& c : cameras) ids.push_back(c->id());
  auto chosen = choose_camera(ids, options.camera);
  if (!chosen) return tl::unexpected(chosen.error());
  const std::shared_ptr<lc::Camera> camera = cameras[*chosen];

  auto source = std::make_unique<LibcameraSource>(*manager, camera);
  if (auto ok = source->open(options, *format); !ok) return tl::unexpected(ok.error());
  return std::unique_ptr<FrameSource>(std::move(source));
}

}  // namespace arkiosk::camera

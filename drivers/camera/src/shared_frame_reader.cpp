// The reading end of the shared camera: a FrameSource that copies the newest frame out
// of its slot into one of its own buffers, and keeps the copy only if the slot's
// seqlock says the writer did not touch it meanwhile.
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <optional>
#include <thread>
#include <vector>

#include "frame_pool.hpp"
#include "shared_frames_channel.hpp"

namespace arkiosk::camera {
namespace {

constexpr TimeNs kOpenWait = 200'000'000;  // for a writer between shm_open and its magic
constexpr TimeNs kLivenessPoll = 20'000'000;  // how often a waiting reader checks the writer
constexpr TimeNs kRetryPoll = 1'000'000;      // after a copy the writer overwrote (or a writer stuck mid-frame)

class SharedFrameReader final : public FrameSource {
 public:
  static Result<std::unique_ptr<FrameSource>> open(const SharedOptions& o) {
    if (auto ok = check_shared_name(o.name); !ok) return tl::unexpected(ok.error());
    if (o.buffers < 1 || o.buffers > 32) {
      return fail(Errc::invalid_argument, "shared camera '" + o.name + "': " + std::to_string(o.buffers) +
                                              " buffers; give 1 to 32");
    }
    auto s = std::unique_ptr<SharedFrameReader>(new SharedFrameReader(o));
    s->fd_ = ::shm_open(o.name.c_str(), O_RDONLY, 0);
    if (s->fd_ < 0) {
      if (errno == ENOENT) {
        return fail(Errc::not_found, "no shared camera '" + o.name + "': is arkiosk-emulate --camera running?");
      }
      return fail(Errc::io, "cannot open shared camera '" + o.name + "': " + std::strerror(errno));
    }
    if (auto ok = s->map_header(); !ok) return tl::unexpected(ok.error());
    if (auto gone = s->writer_gone()) return tl::unexpected(*gone);
    s->pool_ = std::make_unique<detail::FramePool>(static_cast<std::size_t>(o.buffers),
                                                   8 * detail::frame_words(s->layout_));
    s->status_.state = s->published() > 0 ? "running" : "waiting for the writer";
    return std::unique_ptr<FrameSource>(std::move(s));
  }

  ~SharedFrameReader() override {
    if (base_ != nullptr) ::munmap(base_, mapped_);
    if (fd_ >= 0) ::close(fd_);
  }

  Result<CapturedFrame> next(TimeNs timeout_ns) override {
    if (gone_) return tl::unexpected(*gone_);
    auto buffer = pool_->acquire();  // a buffer first: with none free, no frame is taken
    if (!buffer) return fail(Errc::timeout, describe() + ": every frame buffer is still held by its consumers");
    const TimeNs deadline = monotonic_ns() + std::max<TimeNs>(timeout_ns, 0);
    for (;;) {
      // The wake word before the counter: a frame published after this load changes
      // the word, so the futex below returns at once instead of sleeping through it.
      const std::uint32_t seen = detail::field<std::uint32_t>(base_, detail::at::wake).load(std::memory_order_acquire);
      const std::uint64_t published = this->published();
      const TimeNs now = monotonic_ns();
      bool overwritten = false;
      if (published > wanted_) {
        if (auto frame = copy_newest(published, buffer)) return std::move(*frame);
        ++status_.retried;  // the writer came round to that slot mid-copy: wait for its next frame
        overwritten = true;
      }
      if (auto gone = writer_gone()) {
        gone_ = gone;
        status_.state = "writer gone";
        return tl::unexpected(*gone);
      }
      if (now >= deadline) {
        status_.state = "waiting for the writer";
        return fail(Errc::timeout, describe() + (overwritten ? ": the newest frame was being written over"
                                                             : ": no new frame") +
                                       " within " + std::to_string(timeout_ns / 1'000'000) + " ms (its writer is running)");
      }
      detail::wait_for_wake(base_, seen, std::min(deadline - now, overwritten ? kRetryPoll : kLivenessPoll));
    }
  }

  ImageSize size() const override { return layout_.size; }
  std::string describe() const override {
    return "shm " + options_.name + " (" + std::to_string(layout_.size.width) + "x" +
           std::to_string(layout_.size.height) + " " + format_name(layout_.format) + ", " +
           std::to_string(layout_.slots) + " slots, writer pid " + std::to_string(layout_.writer_pid) + ")";
  }
  SourceStatus status() const override { return status_; }

 private:
  explicit SharedFrameReader(SharedOptions o) : options_(std::move(o)) {}

  std::uint64_t published() const {
    return detail::field<std::uint64_t>(base_, detail::at::published).load(std::memory_order_acquire);
  }

  // Maps the object and checks its header. A writer that has just created the object
  // may not have sized it or written its magic yet, so both get a moment.
  Status map_header() {
    const std::string where = "shared camera '" + options_.name + "'";
    const TimeNs give_up = monotonic_ns() + kOpenWait;
    for (;;) {
      struct stat st {};
      if (::fstat(fd_, &st) != 0) return fail(Errc::io, where + ": " + std::strerror(errno));
      const auto bytes = static_cast<std::size_t>(st.st_size);
      if (bytes >= kSharedFramesHeaderBytes) {
        // Read-only: a reader cannot disturb the writer or another reader.
        void* map = ::mmap(nullptr, bytes, PROT_READ, MAP_SHARED, fd_, 0);
        if (map == MAP_FAILED) return fail(Errc::io, where + ": cannot map it: " + std::strerror(errno));
        base_ = static_cast<std::byte*>(map);
        mapped_ = bytes;
        const std::uint64_t magic =
            detail::field<std::uint64_t>(base_, detail::at::magic).load(std::memory_order_acquire);
        if (magic != 0 || monotonic_ns() >= give_up) break;
        ::munmap(base_, mapped_);
        base_ = nullptr;
      } else if (monotonic_ns() >= give_up) {
        return fail(Errc::parse, where + " is " + std::to_string(bytes) + " bytes, less than the " +
                                     std::to_string(kSharedFramesHeaderBytes) +
                                     "-byte header: not an arkiosk camera, or its writer died creating it");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    std::array<std::byte, kSharedFramesDescriptionBytes> header{};
    std::memcpy(header.data(), base_, header.size());  // written once, before the magic we saw
    auto layout = parse_shared_frames_header(header, mapped_);
    if (!layout) return fail(layout.error().code, where + ": " + layout.error().message);
    layout_ = *layout;
    return {};
  }

  std::optional<Error> writer_gone() const {
    const auto state = detail::field<std::uint32_t>(base_, detail::at::state).load(std::memory_order_acquire);
    if (state == detail::kWriterClosed) {
      return Error{Errc::device, "shared camera '" + options_.name + "': its writer (pid " +
                                     std::to_string(layout_.writer_pid) + ") closed it"};
    }
    if (!detail::process_alive(layout_.writer_pid)) {
      return Error{Errc::device, "shared camera '" + options_.name + "': its writer (pid " +
                                     std::to_string(layout_.writer_pid) +
                                     ") is gone; start arkiosk-emulate --camera again"};
    }
    return std::nullopt;
  }

  // The newest frame, if its slot held still while it was copied (the seqlock).
  std::optional<CapturedFrame> copy_newest(std::uint64_t published,
                                           const std::shared_ptr<std::vector<std::uint8_t>>& buffer) {
    std::byte* slot = detail::slot_at(base_, layout_, published - 1);
    auto seq = detail::field<std::uint64_t>(slot, detail::at::slot_seq);
    const std::uint64_t before = seq.load(std::memory_order_acquire);
    if (before == 0 || before % 2 != 0) return std::nullopt;  // never written, or being written
    const TimeNs t_ns = detail::field<TimeNs>(slot, detail::at::slot_t_ns).load(std::memory_order_acquire);
    const std::uint64_t sequence =
        detail::field<std::uint64_t>(slot, detail::at::slot_sequence).load(std::memory_order_acquire);
    detail::load_words(buffer->data(), slot + kSharedSlotHeaderBytes, detail::frame_words(layout_));
    if (seq.load(std::memory_order_acquire) != before || sequence < wanted_) return std::nullopt;

    CapturedFrame f;
    f.image = detail::packed_frame(layout_, buffer->data());
    f.t_ns = t_ns;
    f.sequence = sequence;
    f.buffer = buffer;
    status_.skipped += sequence - wanted_;
    wanted_ = sequence + 1;
    ++status_.frames;
    status_.state = "running";
    return f;
  }

  SharedOptions options_;
  int fd_ = -1;
  std::byte* base_ = nullptr;  // mapped read-only; only ever loaded from
  std::size_t mapped_ = 0;
  SharedFramesLayout layout_;
  std::unique_ptr<detail::FramePool> pool_;
  std::uint64_t wanted_ = 0;  // the first sequence not yet given out
  std::optional<Error> gone_;
  SourceStatus status_;
};

}  // namespace

Result<std::unique_ptr<FrameSource>> open_shared(const SharedOptions& options) {
  return SharedFrameReader::open(options);
}

}  // namespace arkiosk::camera

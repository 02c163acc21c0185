#pragma once
// A frame channel in POSIX shared memory: one process writes camera frames into a
// shm object, another reads them as a FrameSource. This is how the emulated camera
// (hil/, `arkiosk-emulate --camera`) feeds the real `arkiosk` binary, which must not
// link hil code.
//
// One object holds a 128-byte header and N slots (docs/camera.md, "Shared-memory
// source"). The header's first 64 bytes describe the channel and never change once the
// magic is in; the next 64 hold the live counters. Each slot is guarded by a seqlock:
// the writer makes its counter odd, writes, makes it even again; the reader copies the
// slot into one of its own buffers and keeps the copy only if the counter was the same
// even value before and after. So a reader never holds a pointer into the channel and
// never hands out a torn frame, and the writer never waits for a reader.
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "arkiosk/camera/frame_source.hpp"

namespace arkiosk::camera {

// The variable the emulator sets for its child: the name of its shared camera, which
// `--source emulated` opens.
inline constexpr const char* kEmulatedCameraEnv = "ARKIOSK_EMULATED_CAMERA";

inline constexpr std::uint32_t kSharedFramesVersion = 1;
inline constexpr std::size_t kSharedFramesDescriptionBytes = 64;  // the immutable part
inline constexpr std::size_t kSharedFramesHeaderBytes = 128;      // slot 0 starts here
inline constexpr std::size_t kSharedSlotHeaderBytes = 64;         // a slot's pixels start here
inline constexpr std::uint32_t kSharedFramesMaxSlots = 64;

// What the header describes, and where everything lies.
struct SharedFramesLayout {
  std::uint32_t version = kSharedFramesVersion;
  ImageSize size;
  PixelFormat format = PixelFormat::rgb24;
  std::uint32_t slots = 0;
  std::uint64_t frame_bytes = 0;  // the pixels of one frame, planes packed one after another
  std::uint64_t slot_bytes = 0;   // from one slot to the next: slot header + pixels, 64-aligned
  std::int32_t writer_pid = 0;

  std::uint64_t object_bytes() const { return kSharedFramesHeaderBytes + slots * slot_bytes; }
};

// The layout of a channel for frames of `size` and `format` in `slots` slots. Fails
// naming the value that is out of range (a YUV size must be even; 1 to 64 slots).
Result<SharedFramesLayout> shared_frames_layout(ImageSize size, PixelFormat format, std::uint32_t slots,
                                                std::int32_t writer_pid);

// The header's description, as the writer puts it (magic included).
std::array<std::byte, kSharedFramesDescriptionBytes> pack_shared_frames_header(const SharedFramesLayout& layout);

// Checks the description (at least its first 64 bytes) of an object of `object_bytes`:
// the magic, the version, the size and format, that a slot holds a frame of that format,
// and that the object is large enough for every slot. Pure; the message says what is
// wrong and what would be right.
Result<SharedFramesLayout> parse_shared_frames_header(std::span<const std::byte> header,
                                                      std::uint64_t object_bytes);

// Checks a shm object name: "/" then 1 to 254 characters, none of them '/'.
Status check_shared_name(const std::string& name);

// "/arkiosk-cam-<pid>" of this process.
std::string default_shared_camera_name();

// --- writer ----------------------------------------------------------------------

class SharedFrameWriter {
 public:
  // Creates the object `name`, sizes it and writes its header; the object is unlinked
  // when the writer goes. A leftover object whose writer is dead is replaced; one whose
  // writer is alive is refused.
  static Result<SharedFrameWriter> create(const std::string& name, ImageSize size, PixelFormat format,
                                          std::uint32_t slots = 4);

  SharedFrameWriter(SharedFrameWriter&& other) noexcept;
  SharedFrameWriter& operator=(SharedFrameWriter&& other) noexcept;
  SharedFrameWriter(const SharedFrameWriter&) = delete;
  SharedFrameWriter& operator=(const SharedFrameWriter&) = delete;
  ~SharedFrameWriter();  // readers see "writer gone"

  // Copies `frame` (CPU planes, the channel's size and format, any strides) into the
  // next slot, stamped `t_ns`, with the sequence published() had before the call.
  Status publish(const VideoFrame& frame, TimeNs t_ns);

  const std::string& name() const { return name_; }
  const SharedFramesLayout& layout() const { return layout_; }
  std::uint64_t published() const { return published_; }

 private:
  SharedFrameWriter() = default;
  void close();

  std::string name_;
  int fd_ = -1;
  std::byte* base_ = nullptr;
  SharedFramesLayout layout_;
  std::uint64_t published_ = 0;
  std::unique_ptr<std::uint64_t[]> staging_;  // one frame packed, in whole words
};

// --- reader ----------------------------------------------------------------------

struct SharedOptions {
  std::string name;  // "/arkiosk-cam-1234"
  int buffers = 4;   // frames the reader's consumers may hold at once (1 to 32)
};

// Opens the channel `name` as a FrameSource. next() waits for a frame newer than the
// last it gave (skipping to the newest), copies it into one of the source's buffers and
// returns it; Errc::device once the writer is gone. Fails clearly when no object has
// that name or when the object is not an arkiosk camera of a version this build reads.
Result<std::unique_ptr<FrameSource>> open_shared(const SharedOptions& options);

}  // namespace arkiosk::camera

#pragma once
// Inside the shared-memory channel: where each field lies, and the word-by-word atomic
// access that the writer and the reader share. The byte layout is the one that
// parse_shared_frames_header() checks; docs/camera.md draws it.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "arkiosk/camera/shared_frames.hpp"

namespace arkiosk::camera::detail {

inline constexpr char kSharedMagic[8] = {'A', 'K', 'C', 'A', 'M', 'S', 'H', 'M'};

// Byte offsets in the header: the description (written once, before the magic) ...
namespace at {
inline constexpr std::size_t magic = 0, version = 8, header_bytes = 12, width = 16, height = 20, fourcc = 24,
                             slots = 28, frame_bytes = 32, slot_bytes = 40, writer_pid = 48,
                             slot_header_bytes = 52;
// ... the live counters, on their own cache line ...
inline constexpr std::size_t published = 64, wake = 72, state = 76;
// ... and in each slot.
inline constexpr std::size_t slot_seq = 0, slot_t_ns = 8, slot_sequence = 16;
}  // namespace at

enum : std::uint32_t { kWriterOpen = 1, kWriterClosed = 2 };

// The DRM fourcc of a format, as the header stores it; 0 for none.
std::uint32_t fourcc_of(PixelFormat format);

// Where plane `plane` starts in a frame's packed pixels.
std::size_t plane_offset(const SharedFramesLayout& layout, int plane);
// A frame's pixels are copied in whole 64-bit words.
inline std::size_t frame_words(const SharedFramesLayout& layout) { return (layout.frame_bytes + 7) / 8; }
// The packed pixels at `pixels` as a frame.
VideoFrame packed_frame(const SharedFramesLayout& layout, const std::uint8_t* pixels);

// Two processes share these atomics through the mapping, which only works where they
// are lock-free (no lock lives in the mapping).
static_assert(std::atomic_ref<std::uint64_t>::is_always_lock_free &&
              std::atomic_ref<std::uint32_t>::is_always_lock_free);

// A field of the mapping as an atomic. The reader's mapping is read-only: it only loads.
template <class T>
std::atomic_ref<T> field(std::byte* base, std::size_t offset) {
  return std::atomic_ref<T>(*reinterpret_cast<T*>(base + offset));
}
inline std::byte* slot_at(std::byte* base, const SharedFramesLayout& layout, std::uint64_t index) {
  return base + kSharedFramesHeaderBytes + (index % layout.slots) * layout.slot_bytes;
}

// The pixels are atomics too, so that the seqlock is race-free in the C++ memory model.
// Release stores and acquire loads order them against the slot's counter without a
// fence (ThreadSanitizer does not model fences); on x86 they are plain moves.
inline void store_words(std::byte* to, const std::uint64_t* from, std::size_t words) {
  for (std::size_t i = 0; i < words; ++i) field<std::uint64_t>(to, 8 * i).store(from[i], std::memory_order_release);
}
inline void load_words(std::uint8_t* to, std::byte* from, std::size_t words) {
  for (std::size_t i = 0; i < words; ++i) {
    const std::uint64_t word = field<std::uint64_t>(from, 8 * i).load(std::memory_order_acquire);
    std::memcpy(to + 8 * i, &word, 8);
  }
}

// futex(2) on the header's wake word; shared, not private: the waiter is another process.
void wait_for_wake(std::byte* base, std::uint32_t seen, TimeNs timeout_ns);
void wake_all(std::byte* base);

// Whether a process exists and has not exited (a zombie has).
bool process_alive(std::int32_t pid);

}  // namespace arkiosk::camera::detail

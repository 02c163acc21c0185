// Fuzz target: the shared camera's header parser over arbitrary bytes (what a foreign,
// truncated or hostile shm object could hold). The first 8 bytes, when there are that
// many, give the object's size; the rest is the header. Properties: never crashes; an
// accepted header describes slots that fit the object, frames that fit a slot, and packs
// back to a header that parses to the same layout; a rejected one says why.
#include <cstdint>
#include <cstring>
#include <span>

#include "fuzz_require.hpp"

#include "arkiosk/camera/shared_frames.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace arkiosk::camera;
  std::uint64_t object_bytes = size;
  if (size >= 8) {
    std::memcpy(&object_bytes, data, 8);
    data += 8;
    size -= 8;
  }
  const std::span<const std::byte> header(reinterpret_cast<const std::byte*>(data), size);
  for (const std::uint64_t bytes : {object_bytes, std::uint64_t{size}}) {
    const auto layout = parse_shared_frames_header(header, bytes);
    if (!layout) {
      fuzz_require(!layout.error().message.empty(), "a rejected header says why");
      continue;
    }
    fuzz_require(layout->object_bytes() <= bytes, "the object holds every slot");
    fuzz_require(layout->slots >= 1 && layout->slots <= kSharedFramesMaxSlots, "a slot count in range");
    fuzz_require(kSharedSlotHeaderBytes + layout->frame_bytes <= layout->slot_bytes, "a frame fits its slot");
    const auto again = parse_shared_frames_header(pack_shared_frames_header(*layout), layout->object_bytes());
    fuzz_require(again.has_value(), "a packed header parses");
    fuzz_require(again->size.width == layout->size.width && again->size.height == layout->size.height &&
                     again->format == layout->format && again->slots == layout->slots &&
                     again->slot_bytes == layout->slot_bytes && again->writer_pid == layout->writer_pid,
                 "a packed header keeps its layout");
  }
  return 0;
}

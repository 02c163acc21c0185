// The shared camera's header: computing a layout, packing it, and the pure parser that
// checks one before anything is read from the slots.
#include <cstdio>
#include <cstring>
#include <string>

#include "shared_frames_channel.hpp"

namespace arkiosk::camera {
namespace {

// As a scene allows: a reader allocates its buffers up front, so a hostile header must not
// be able to ask for gigabytes (8192 x 8192 RGB is 201 MB a frame).
constexpr std::uint32_t kMaxSide = 8192;

template <class T>
T read_at(std::span<const std::byte> bytes, std::size_t offset) {  // native order: the object stays on the machine
  T value;
  std::memcpy(&value, bytes.data() + offset, sizeof value);
  return value;
}
template <class T>
void write_at(std::span<std::byte> bytes, std::size_t offset, T value) {
  std::memcpy(bytes.data() + offset, &value, sizeof value);
}

constexpr std::uint32_t fourcc(char a, char b, char c, char d) {
  return static_cast<std::uint32_t>(a) | static_cast<std::uint32_t>(b) << 8 | static_cast<std::uint32_t>(c) << 16 |
         static_cast<std::uint32_t>(d) << 24;
}
// DRM's names: BG24 is R,G,B in memory (our rgb24), YU12 is I420.
constexpr std::uint32_t kRgb24 = fourcc('B', 'G', '2', '4'), kNv12 = fourcc('N', 'V', '1', '2'),
                        kI420 = fourcc('Y', 'U', '1', '2'), kYuyv = fourcc('Y', 'U', 'Y', 'V');

std::string printable(const void* data, std::size_t n) {
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(static_cast<const char*>(data)[i]);
    if (c >= 0x20 && c < 0x7f && c != '"' && c != '\\') {
      s += static_cast<char>(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      s += hex;
    }
  }
  return s;
}

std::uint64_t packed_bytes(ImageSize size, PixelFormat format) {
  std::uint64_t bytes = 0;
  for (int p = 0; p < plane_count(format); ++p) {
    const ImageSize ps = plane_size(format, size, p);
    bytes += static_cast<std::uint64_t>(ps.width) * static_cast<std::uint64_t>(ps.height) *
             static_cast<std::uint64_t>(bytes_per_pixel(format, p));
  }
  return bytes;
}

std::uint64_t slot_bytes_for(std::uint64_t frame_bytes) {
  return (kSharedSlotHeaderBytes + frame_bytes + 63) / 64 * 64;
}

// The checks that the layout and the parser share: a size the format allows, a slot count.
Status check_shape(std::uint64_t width, std::uint64_t height, PixelFormat format, std::uint64_t slots) {
  const std::string what = std::to_string(width) + "x" + std::to_string(height) + " " + format_name(format);
  if (width == 0 || height == 0 || width > kMaxSide || height > kMaxSide) {
    return fail(Errc::invalid_argument,
                "shared camera frames of " + what + ": width and height must be 1 to " + std::to_string(kMaxSide));
  }
  if (format == PixelFormat::yuyv && width % 2 != 0) {
    return fail(Errc::invalid_argument, "shared camera frames of " + what + ": YUYV needs an even width");
  }
  if ((format == PixelFormat::nv12 || format == PixelFormat::i420) && (width % 2 != 0 || height % 2 != 0)) {
    return fail(Errc::invalid_argument, "shared camera frames of " + what + ": YUV 4:2:0 needs an even width and height");
  }
  if (slots == 0 || slots > kSharedFramesMaxSlots) {
    return fail(Errc::invalid_argument, "shared camera with " + std::to_string(slots) + " slots: give 1 to " +
                                            std::to_string(kSharedFramesMaxSlots) + " (3 or more lets a slow reader keep up)");
  }
  return {};
}

}  // namespace

namespace detail {

std::uint32_t fourcc_of(PixelFormat format) {
  switch (format) {
    case PixelFormat::rgb24: return kRgb24;
    case PixelFormat::nv12: return kNv12;
    case PixelFormat::i420: return kI420;
    case PixelFormat::yuyv: return kYuyv;
  }
  return 0;
}

std::size_t plane_offset(const SharedFramesLayout& layout, int plane) {
  std::size_t offset = 0;
  for (int p = 0; p < plane; ++p) {
    const ImageSize ps = plane_size(layout.format, layout.size, p);
    offset += static_cast<std::size_t>(ps.width) * static_cast<std::size_t>(ps.height) *
              static_cast<std::size_t>(bytes_per_pixel(layout.format, p));
  }
  return offset;
}

VideoFrame packed_frame(const SharedFramesLayout& layout, const std::uint8_t* pixels) {
  VideoFrame f;
  f.format = layout.format;
  f.size = layout.size;
  for (int p = 0; p < plane_count(layout.format); ++p) {
    f.planes[p] = {pixels + plane_offset(layout, p),
                   plane_size(layout.format, layout.size, p).width * bytes_per_pixel(layout.format, p)};
  }
  return f;
}

}  // namespace detail

Result<SharedFramesLayout> shared_frames_layout(ImageSize size, PixelFormat format, std::uint32_t slots,
                                                std::int32_t writer_pid) {
  if (plane_count(format) == 0) return fail(Errc::invalid_argument, "shared camera: unknown pixel format");
  if (size.width < 0 || size.height < 0) {
    return fail(Errc::invalid_argument, "shared camera frames of " + std::to_string(size.width) + "x" +
                                            std::to_string(size.height) + ": the size must be positive");
  }
  if (auto ok = check_shape(static_cast<std::uint64_t>(size.width), static_cast<std::uint64_t>(size.height), format,
                            slots);
      !ok) {
    return tl::unexpected(ok.error());
  }
  if (writer_pid <= 0) {
    return fail(Errc::invalid_argument, "shared camera writer pid " + std::to_string(writer_pid) + ": must be > 0");
  }
  SharedFramesLayout l;
  l.size = size;
  l.format = format;
  l.slots = slots;
  l.frame_bytes = packed_bytes(size, format);
  l.slot_bytes = slot_bytes_for(l.frame_bytes);
  l.writer_pid = writer_pid;
  return l;
}

std::array<std::byte, kSharedFramesDescriptionBytes> pack_shared_frames_header(const SharedFramesLayout& l) {
  std::array<std::byte, kSharedFramesDescriptionBytes> h{};
  std::memcpy(h.data(), detail::kSharedMagic, sizeof detail::kSharedMagic);
  write_at<std::uint32_t>(h, detail::at::version, l.version);
  write_at<std::uint32_t>(h, detail::at::header_bytes, kSharedFramesHeaderBytes);
  write_at<std::uint32_t>(h, detail::at::width, static_cast<std::uint32_t>(l.size.width));
  write_at<std::uint32_t>(h, detail::at::height, static_cast<std::uint32_t>(l.size.height));
  write_at<std::uint32_t>(h, detail::at::fourcc, detail::fourcc_of(l.format));
  write_at<std::uint32_t>(h, detail::at::slots, l.slots);
  write_at<std::uint64_t>(h, detail::at::frame_bytes, l.frame_bytes);
  write_at<std::uint64_t>(h, detail::at::slot_bytes, l.slot_bytes);
  write_at<std::int32_t>(h, detail::at::writer_pid, l.writer_pid);
  write_at<std::uint32_t>(h, detail::at::slot_header_bytes, kSharedSlotHeaderBytes);
  return h;
}

Result<SharedFramesLayout> parse_shared_frames_header(std::span<const std::byte> h, std::uint64_t object_bytes) {
  namespace at = detail::at;
  const std::string where = "shared camera header: ";
  if (h.size() < kSharedFramesDescriptionBytes) {
    return fail(Errc::parse, where + "only " + std::to_string(h.size()) + " bytes; it needs " +
                                 std::to_string(kSharedFramesDescriptionBytes) + " (an object cut short?)");
  }
  if (std::memcmp(h.data(), detail::kSharedMagic, sizeof detail::kSharedMagic) != 0) {
    return fail(Errc::parse, where + "magic \"" + printable(h.data(), 8) + "\" is not \"" +
                                 printable(detail::kSharedMagic, 8) + "\": not an arkiosk shared camera");
  }
  SharedFramesLayout l;
  l.version = read_at<std::uint32_t>(h, at::version);
  if (l.version != kSharedFramesVersion) {
    return fail(Errc::version, where + "layout version " + std::to_string(l.version) + "; this build reads version " +
                                   std::to_string(kSharedFramesVersion) +
                                   " (build the writer and the reader from the same tree)");
  }
  const auto header_bytes = read_at<std::uint32_t>(h, at::header_bytes);
  const auto slot_header_bytes = read_at<std::uint32_t>(h, at::slot_header_bytes);
  if (header_bytes != kSharedFramesHeaderBytes || slot_header_bytes != kSharedSlotHeaderBytes) {
    return fail(Errc::parse, where + "header of " + std::to_string(header_bytes) + " bytes and slot headers of " +
                                 std::to_string(slot_header_bytes) + "; version 1 has " +
                                 std::to_string(kSharedFramesHeaderBytes) + " and " +
                                 std::to_string(kSharedSlotHeaderBytes));
  }
  const auto code = read_at<std::uint32_t>(h, at::fourcc);
  if (code == kRgb24) l.format = PixelFormat::rgb24;
  else if (code == kNv12) l.format = PixelFormat::nv12;
  else if (code == kI420) l.format = PixelFormat::i420;
  else if (code == kYuyv) l.format = PixelFormat::yuyv;
  else {
    return fail(Errc::parse, where + "pixel format \"" + printable(h.data() + at::fourcc, 4) +
                                 "\" is none of BG24 (RGB24), NV12, YU12 (I420) or YUYV");
  }
  const auto width = read_at<std::uint32_t>(h, at::width), height = read_at<std::uint32_t>(h, at::height);
  l.slots = read_at<std::uint32_t>(h, at::slots);
  if (auto ok = check_shape(width, height, l.format, l.slots); !ok) {
    return fail(Errc::parse, where + ok.error().message);
  }
  l.size = {static_cast<int>(width), static_cast<int>(height)};
  l.frame_bytes = read_at<std::uint64_t>(h, at::frame_bytes);
  const std::uint64_t expected = packed_bytes(l.size, l.format);
  if (l.frame_bytes != expected) {
    return fail(Errc::parse, where + std::to_string(l.frame_bytes) + " bytes a frame, but a " + std::to_string(width) +
                                 "x" + std::to_string(height) + " " + format_name(l.format) + " frame is " +
                                 std::to_string(expected));
  }
  l.slot_bytes = read_at<std::uint64_t>(h, at::slot_bytes);
  const std::uint64_t least = slot_bytes_for(l.frame_bytes);
  if (l.slot_bytes < least || l.slot_bytes % 64 != 0 || l.slot_bytes > least + (1u << 20)) {
    return fail(Errc::parse, where + "slots of " + std::to_string(l.slot_bytes) +
                                 " bytes; a slot of this frame is a multiple of 64 from " + std::to_string(least) +
                                 " to " + std::to_string(least + (1u << 20)));
  }
  l.writer_pid = read_at<std::int32_t>(h, at::writer_pid);
  if (l.writer_pid <= 0) {
    return fail(Errc::parse, where + "writer pid " + std::to_string(l.writer_pid) + "; a process id is > 0");
  }
  if (object_bytes < l.object_bytes()) {
    return fail(Errc::parse, where + "the object is " + std::to_string(object_bytes) + " bytes, but its " +
                                 std::to_string(l.slots) + " slots of " + std::to_string(l.slot_bytes) +
                                 " bytes after the header need " + std::to_string(l.object_bytes()) +
                                 " (truncated?)");
  }
  return l;
}

Status check_shared_name(const std::string& name) {
  if (name.size() < 2 || name.size() > 255 || name[0] != '/' || name.find('/', 1) != std::string::npos ||
      name.find('\0') != std::string::npos) {
    return fail(Errc::invalid_argument, "shared camera name '" + name +
                                            "': give '/' then 1 to 254 characters without '/', such as /arkiosk-cam-1234");
  }
  return {};
}

}  // namespace arkiosk::camera

// The shared-memory camera: the header parser, frames round-tripping between a writer
// and a reader (in one process, across a fork, and with the writer flat out against a
// slow reader), the buffer pool, the writer going away, and objects that are not a
// camera this build reads.
#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <iostream>
#include <optional>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "arkiosk/camera/shared_frames.hpp"

namespace arkiosk::camera {
namespace {

using namespace std::chrono_literals;
constexpr TimeNs kSecond = 1'000'000'000;

std::string test_name(const std::string& what) {
  return "/arkiosk-test-" + std::to_string(::getpid()) + "-" + what;
}

// An image whose every byte is a function of the frame's number and the byte's place.
struct Image {
  // pad: pixels past the end of each row
  Image(PixelFormat f, ImageSize s, int pad) : format(f), size(s) {
    for (int p = 0; p < plane_count(format); ++p) {
      const ImageSize ps = plane_size(format, size, p);
      strides[p] = (ps.width + pad) * bytes_per_pixel(format, p);  // rows not packed: the writer packs them
      planes[p].assign(static_cast<std::size_t>(strides[p] * ps.height), 0);
    }
  }
  static std::uint8_t value(std::uint64_t frame, int plane, int row, int col) {
    return static_cast<std::uint8_t>(frame * 7 + static_cast<std::uint64_t>(plane * 101 + row * 31 + col * 3));
  }
  VideoFrame draw(std::uint64_t frame) {
    VideoFrame f;
    f.format = format;
    f.size = size;
    for (int p = 0; p < plane_count(format); ++p) {
      const ImageSize ps = plane_size(format, size, p);
      for (int r = 0; r < ps.height; ++r)
        for (int c = 0; c < ps.width * bytes_per_pixel(format, p); ++c)
          planes[p][static_cast<std::size_t>(r * strides[p] + c)] = value(frame, p, r, c);
      f.planes[p] = {planes[p].data(), strides[p]};
    }
    return f;
  }
  // Whether `f` is frame `frame`, every byte of it.
  bool is(const VideoFrame& f, std::uint64_t frame) const {
    if (f.format != format || f.size.width != size.width || f.size.height != size.height) return false;
    for (int p = 0; p < plane_count(format); ++p) {
      const ImageSize ps = plane_size(format, size, p);
      for (int r = 0; r < ps.height; ++r)
        for (int c = 0; c < ps.width * bytes_per_pixel(format, p); ++c)
          if (f.planes[p].data[r * f.planes[p].stride + c] != value(frame, p, r, c)) return false;
    }
    return true;
  }
  PixelFormat format;
  ImageSize size;
  std::array<int, 3> strides{};
  std::array<std::vector<std::uint8_t>, 3> planes;
};

// --- the header ------------------------------------------------------------------

SharedFramesLayout layout_of(ImageSize size, PixelFormat format, std::uint32_t slots) {
  auto l = shared_frames_layout(size, format, slots, 1234);
  EXPECT_TRUE(l) << l.error().message;
  return *l;
}

// A packed header with one field changed.
template <class T>
std::array<std::byte, kSharedFramesDescriptionBytes> with(const SharedFramesLayout& l, std::size_t offset, T value) {
  auto h = pack_shared_frames_header(l);
  std::memcpy(h.data() + offset, &value, sizeof value);
  return h;
}

std::string refusal(std::span<const std::byte> header, std::uint64_t object_bytes, Errc code = Errc::parse) {
  auto parsed = parse_shared_frames_header(header, object_bytes);
  EXPECT_FALSE(parsed);
  if (parsed) return "";
  EXPECT_EQ(parsed.error().code, code) << parsed.error().message;
  return parsed.error().message;
}

TEST(SharedFramesHeader, PackedHeadersParseBackForEveryFormat) {
  for (PixelFormat format : {PixelFormat::rgb24, PixelFormat::nv12, PixelFormat::i420}) {
    const SharedFramesLayout l = layout_of({640, 480}, format, 3);
    EXPECT_EQ(l.frame_bytes, format == PixelFormat::rgb24 ? 640u * 480 * 3 : 640u * 480 * 3 / 2);
    EXPECT_EQ(l.slot_bytes % 64, 0u);
    EXPECT_GE(l.slot_bytes, kSharedSlotHeaderBytes + l.frame_bytes);
    auto parsed = parse_shared_frames_header(pack_shared_frames_header(l), l.object_bytes());
    ASSERT_TRUE(parsed) << parsed.error().message;
    EXPECT_EQ(parsed->format, format);
    EXPECT_EQ(parsed->size.width, 640);
    EXPECT_EQ(parsed->size.height, 480);
    EXPECT_EQ(parsed->slots, 3u);
    EXPECT_EQ(parsed->frame_bytes, l.frame_bytes);
    EXPECT_EQ(parsed->slot_bytes, l.slot_bytes);
    EXPECT_EQ(parsed->writer_pid, 1234);
    EXPECT_EQ(parsed->object_bytes(), kSharedFramesHeaderBytes + 3 * l.slot_bytes);
  }
}

TEST(SharedFramesHeader, EachBadFieldIsNamedWithWhatWouldBeRight) {
  const SharedFramesLayout l = layout_of({64, 48}, PixelFormat::nv12, 4);
  const auto good = pack_shared_frames_header(l);
  const std::uint64_t size = l.object_bytes();
  EXPECT_NE(refusal(std::span(good).first(40), size).find("only 40 bytes; it needs 64"), std::string::npos);
  auto foreign = good;
  std::memcpy(foreign.data(), "PNG\r\n\x1a\n\0", 8);
  EXPECT_NE(refusal(foreign, size).find("not an arkiosk shared camera"), std::string::npos);
  EXPECT_NE(refusal(with<std::uint32_t>(l, 8, 2), size, Errc::version).find("layout version 2; this build reads version 1"),
            std::string::npos);
  EXPECT_NE(refusal(with<std::uint32_t>(l, 12, 96), size).find("header of 96 bytes"), std::string::npos);
  EXPECT_NE(refusal(with<std::uint32_t>(l, 24, 0x59565955), size).find("\"UYVY\" is none of BG24 (RGB24), NV12"),
            std::string::npos);
  EXPECT_NE(refusal(with<std::uint32_t>(l, 16, 63), size).find("needs an even width and height"), std::string::npos);
  EXPECT_NE(refusal(with<std::uint32_t>(l, 20, 0), size).find("must be 1 to 8192"), std::string::npos);
  EXPECT_NE(refusal(with<std::uint32_t>(l, 28, 0), size).find("0 slots: give 1 to 64"), std::string::npos);
  EXPECT_NE(refusal(with<std::uint64_t>(l, 32, 64 * 48 * 3), size).find("but a 64x48 NV12 frame is 4608"),
            std::string::npos);
  EXPECT_NE(refusal(with<std::uint64_t>(l, 40, 4608), size).find("slots of 4608 bytes; a slot of this frame is a multiple of 64 from 4672"),
            std::string::npos);
  EXPECT_NE(refusal(with<std::int32_t>(l, 48, -1), size).find("writer pid -1"), std::string::npos);
  const std::string cut = refusal(good, size - 1);
  EXPECT_NE(cut.find("the object is " + std::to_string(size - 1) + " bytes, but its 4 slots"), std::string::npos) << cut;
  EXPECT_NE(cut.find("need " + std::to_string(size)), std::string::npos) << cut;
}

TEST(SharedFramesHeader, LayoutsAndNamesOutOfRangeAreRefused) {
  EXPECT_FALSE(shared_frames_layout({0, 48}, PixelFormat::rgb24, 4, 1));
  EXPECT_FALSE(shared_frames_layout({-64, 48}, PixelFormat::rgb24, 4, 1));
  EXPECT_FALSE(shared_frames_layout({63, 48}, PixelFormat::i420, 4, 1));
  EXPECT_TRUE(shared_frames_layout({63, 47}, PixelFormat::rgb24, 1, 1));
  EXPECT_FALSE(shared_frames_layout({64, 48}, PixelFormat::rgb24, 65, 1));
  EXPECT_FALSE(shared_frames_layout({64, 48}, PixelFormat::rgb24, 4, 0));
  EXPECT_TRUE(check_shared_name("/arkiosk-cam-12"));
  for (const char* bad : {"", "/", "arkiosk-cam", "/a/b"}) {
    auto ok = check_shared_name(bad);
    ASSERT_FALSE(ok) << bad;
    EXPECT_NE(ok.error().message.find("such as /arkiosk-cam-1234"), std::string::npos);
  }
  EXPECT_EQ(default_shared_camera_name(), "/arkiosk-cam-" + std::to_string(::getpid()));
}

// --- writer and reader in one process -----------------------------------------------

TEST(SharedCamera, FramesRoundTripByteExactWithTimesAndSequences) {
  for (PixelFormat format : {PixelFormat::rgb24, PixelFormat::nv12, PixelFormat::i420}) {
    const ImageSize size = format == PixelFormat::rgb24 ? ImageSize{37, 23} : ImageSize{38, 24};
    const std::string name = test_name(std::string("roundtrip-") + format_name(format));
    auto writer = SharedFrameWriter::create(name, size, format, 3);
    ASSERT_TRUE(writer) << writer.error().message;
    auto reader = open_shared({name});
    ASSERT_TRUE(reader) << reader.error().message;
    EXPECT_EQ((*reader)->size().width, size.width);
    EXPECT_EQ((*reader)->status().state, "waiting for the writer");
    EXPECT_NE((*reader)->describe().find(name), std::string::npos);
    Image image(format, size, 5);
    for (std::uint64_t i = 0; i < 7; ++i) {  // more frames than slots: the ring wraps
      const TimeNs t = 1'000'000 * static_cast<TimeNs>(i) + 17;
      auto published = writer->publish(image.draw(i), t);
      ASSERT_TRUE(published) << published.error().message;
      auto f = (*reader)->next(kSecond);
      ASSERT_TRUE(f) << f.error().message;
      EXPECT_TRUE(image.is(f->image, i)) << format_name(format) << " frame " << i;
      EXPECT_EQ(f->t_ns, t);
      EXPECT_EQ(f->sequence, i);
      EXPECT_TRUE(check_video_frame(f->image));
    }
    EXPECT_EQ((*reader)->status().state, "running");
    EXPECT_EQ((*reader)->status().frames, 7u);
    EXPECT_EQ((*reader)->status().skipped, 0u);
  }
}

TEST(SharedCamera, TheReaderSkipsToTheNewestAndWaitsForANewerOne) {
  const std::string name = test_name("newest");
  auto writer = SharedFrameWriter::create(name, {16, 8}, PixelFormat::rgb24, 4);
  ASSERT_TRUE(writer) << writer.error().message;
  Image image(PixelFormat::rgb24, {16, 8}, 0);
  for (std::uint64_t i = 0; i < 5; ++i) ASSERT_TRUE(writer->publish(image.draw(i), static_cast<TimeNs>(i)));
  auto reader = open_shared({name});  // opened after the frames: it still gets the newest
  ASSERT_TRUE(reader) << reader.error().message;
  EXPECT_EQ((*reader)->status().state, "running");
  auto f = (*reader)->next(kSecond);
  ASSERT_TRUE(f) << f.error().message;
  EXPECT_EQ(f->sequence, 4u);
  EXPECT_TRUE(image.is(f->image, 4));
  EXPECT_EQ((*reader)->status().skipped, 4u);

  const TimeNs before = monotonic_ns();
  auto none = (*reader)->next(30'000'000);  // the same frame is never given twice
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, Errc::timeout);
  EXPECT_GE(monotonic_ns() - before, 30'000'000);
  EXPECT_EQ((*reader)->status().state, "waiting for the writer");

  // A reader asleep in next() wakes for the frame, not at its timeout.
  std::thread later([&] {
    std::this_thread::sleep_for(50ms);
    (void)writer->publish(image.draw(5), monotonic_ns());
  });
  const TimeNs asked = monotonic_ns();
  auto woken = (*reader)->next(10 * kSecond);
  const TimeNs waited = monotonic_ns() - asked;
  later.join();
  ASSERT_TRUE(woken) << woken.error().message;
  EXPECT_EQ(woken->sequence, 5u);
  EXPECT_LT(waited, 2 * kSecond);
  EXPECT_GE(monotonic_ns() - woken->t_ns, 0);
  std::cout << "woken " << (monotonic_ns() - woken->t_ns) / 1000 << " us after the frame was stamped\n";
}

TEST(SharedCamera, PoolBuffersRecycleAndAFrameOutlivesItsSource) {
  const std::string name = test_name("pool");
  auto writer = SharedFrameWriter::create(name, {16, 8}, PixelFormat::rgb24, 2);
  ASSERT_TRUE(writer) << writer.error().message;
  auto reader = open_shared({name, 2});
  ASSERT_TRUE(reader) << reader.error().message;
  Image image(PixelFormat::rgb24, {16, 8}, 0);
  ASSERT_TRUE(writer->publish(image.draw(0), 0));
  auto a = (*reader)->next(kSecond);
  ASSERT_TRUE(writer->publish(image.draw(1), 1));
  auto b = (*reader)->next(kSecond);
  ASSERT_TRUE(a && b);
  EXPECT_NE(a->image.planes[0].data, b->image.planes[0].data);
  ASSERT_TRUE(writer->publish(image.draw(2), 2));
  auto held = (*reader)->next(kSecond);  // both buffers are held: no frame is taken
  ASSERT_FALSE(held);
  EXPECT_EQ(held.error().code, Errc::timeout);
  EXPECT_NE(held.error().message.find("every frame buffer is still held"), std::string::npos);
  const std::uint8_t* recycled = a->image.planes[0].data;
  a = fail(Errc::timeout, "dropped");  // its buffer goes back to the pool
  auto c = (*reader)->next(kSecond);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->sequence, 2u);  // frame 2 was not lost by the refusal
  EXPECT_EQ(c->image.planes[0].data, recycled);
  EXPECT_TRUE(image.is(c->image, 2));
  EXPECT_TRUE(image.is(b->image, 1));  // a held frame is untouched by later ones
  reader->reset();
  writer = fail(Errc::io, "gone");
  EXPECT_TRUE(image.is(c->image, 2));  // its pixels live on without the source
}

TEST(SharedCamera, AClosedWriterIsReportedAndItsNameIsGone) {
  const std::string name = test_name("closed");
  std::optional<SharedFrameWriter> writer;
  {
    auto created = SharedFrameWriter::create(name, {16, 8}, PixelFormat::rgb24, 2);
    ASSERT_TRUE(created) << created.error().message;
    writer.emplace(std::move(*created));
  }
  auto taken = SharedFrameWriter::create(name, {16, 8}, PixelFormat::rgb24, 2);
  ASSERT_FALSE(taken);
  EXPECT_NE(taken.error().message.find("already exists and its writer (pid " + std::to_string(::getpid()) +
                                       ") is running: give another name"),
            std::string::npos)
      << taken.error().message;
  auto reader = open_shared({name});
  ASSERT_TRUE(reader) << reader.error().message;
  Image image(PixelFormat::rgb24, {16, 8}, 0);
  ASSERT_TRUE(writer->publish(image.draw(0), 0));
  writer.reset();
  auto last = (*reader)->next(kSecond);  // a frame published before the close is still given
  ASSERT_TRUE(last) << last.error().message;
  EXPECT_TRUE(image.is(last->image, 0));
  const TimeNs before = monotonic_ns();
  auto gone = (*reader)->next(10 * kSecond);
  ASSERT_FALSE(gone);
  EXPECT_LT(monotonic_ns() - before, kSecond);  // no waiting for the timeout
  EXPECT_EQ(gone.error().code, Errc::device);
  EXPECT_NE(gone.error().message.find("its writer (pid " + std::to_string(::getpid()) + ") closed it"),
            std::string::npos);
  EXPECT_EQ((*reader)->status().state, "writer gone");
  auto again = open_shared({name});
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().code, Errc::not_found);
  EXPECT_EQ(again.error().message, "no shared camera '" + name + "': is arkiosk-emulate --camera running?");
}

TEST(SharedCamera, TheWriterRefusesFramesThatAreNotTheChannels) {
  auto writer = SharedFrameWriter::create(test_name("refuse"), {16, 8}, PixelFormat::nv12, 2);
  ASSERT_TRUE(writer) << writer.error().message;
  Image rgb(PixelFormat::rgb24, {16, 8}, 0);
  auto wrong = writer->publish(rgb.draw(0), 0);
  ASSERT_FALSE(wrong);
  EXPECT_NE(wrong.error().message.find("a 16x8 RGB24 frame, but the channel carries 16x8 NV12"), std::string::npos);
  Image nv12(PixelFormat::nv12, {16, 8}, 0);
  VideoFrame missing = nv12.draw(0);
  missing.planes[1].data = nullptr;
  EXPECT_FALSE(writer->publish(missing, 0));
  EXPECT_EQ(writer->published(), 0u);
  EXPECT_FALSE(SharedFrameWriter::create("no-slash", {16, 8}, PixelFormat::rgb24, 2));
  EXPECT_FALSE(SharedFrameWriter::create(test_name("zero"), {16, 8}, PixelFormat::rgb24, 0));
}

// A slot that the writer is in the middle of is never handed out: here a test plays a
// writer stopped half way, with the slot's seqlock counter left odd.
TEST(SharedCamera, ASlotBeingWrittenIsNeverHandedOut) {
  const std::string name = test_name("odd");
  auto writer = SharedFrameWriter::create(name, {16, 8}, PixelFormat::rgb24, 1);
  ASSERT_TRUE(writer) << writer.error().message;
  Image image(PixelFormat::rgb24, {16, 8}, 0);
  ASSERT_TRUE(writer->publish(image.draw(0), 0));
  const int fd = ::shm_open(name.c_str(), O_RDWR, 0);
  ASSERT_GE(fd, 0);
  const std::size_t bytes = writer->layout().object_bytes();
  void* map = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  ::close(fd);
  ASSERT_NE(map, MAP_FAILED);
  std::atomic_ref<std::uint64_t> seq(*reinterpret_cast<std::uint64_t*>(static_cast<std::byte*>(map) + 128));
  ASSERT_EQ(seq.load(), 2u);  // written once
  seq.store(3);
  auto reader = open_shared({name});
  ASSERT_TRUE(reader) << reader.error().message;
  auto torn = (*reader)->next(50'000'000);
  ASSERT_FALSE(torn);
  EXPECT_EQ(torn.error().code, Errc::timeout);
  EXPECT_GT((*reader)->status().retried, 0u);
  seq.store(4);
  auto whole = (*reader)->next(kSecond);
  ASSERT_TRUE(whole) << whole.error().message;
  EXPECT_TRUE(image.is(whole->image, 0));
  ::munmap(map, bytes);
}

// --- objects that are not a camera ----------------------------------------------------

// Creates a shm object holding `bytes` (and sized to at least `size`).
struct RawObject {
  RawObject(const std::string& n, const std::vector<std::byte>& bytes, std::size_t size) : name(n) {
    const int fd = ::shm_open(name.c_str(), O_RDWR | O_CREAT | O_TRUNC, 0600);
    EXPECT_GE(fd, 0);
    EXPECT_EQ(::ftruncate(fd, static_cast<off_t>(size)), 0);
    EXPECT_EQ(::pwrite(fd, bytes.data(), bytes.size(), 0), std::ssize(bytes));
    ::close(fd);
  }
  ~RawObject() { ::shm_unlink(name.c_str()); }
  std::string name;
};

std::vector<std::byte> header_bytes(const SharedFramesLayout& l) {
  auto h = pack_shared_frames_header(l);
  std::vector<std::byte> bytes(h.begin(), h.end());
  bytes.resize(kSharedFramesHeaderBytes);
  return bytes;
}

Error refused(const std::string& name) {
  auto r = open_shared({name});
  EXPECT_FALSE(r);
  return r ? Error{Errc::io, ""} : r.error();
}

TEST(SharedCamera, ObjectsThatAreNotACameraOfThisBuildAreRefused) {
  std::vector<std::byte> junk(4096);
  for (std::size_t i = 0; i < junk.size(); ++i) junk[i] = static_cast<std::byte>(i * 37 + 1);
  {
    RawObject foreign(test_name("foreign"), junk, junk.size());
    const Error e = refused(foreign.name);
    EXPECT_EQ(e.code, Errc::parse);
    EXPECT_NE(e.message.find("shared camera '" + foreign.name + "': shared camera header: magic"), std::string::npos);
    EXPECT_NE(e.message.find("not an arkiosk shared camera"), std::string::npos) << e.message;
  }
  {
    RawObject empty(test_name("empty"), {}, 0);
    const Error e = refused(empty.name);
    EXPECT_EQ(e.code, Errc::parse);
    EXPECT_NE(e.message.find("is 0 bytes, less than the 128-byte header"), std::string::npos) << e.message;
  }
  SharedFramesLayout l = layout_of({64, 48}, PixelFormat::rgb24, 4);
  l.writer_pid = static_cast<std::int32_t>(::getpid());
  {
    RawObject cut(test_name("cut"), header_bytes(l), l.object_bytes() - 4096);
    const Error e = refused(cut.name);
    EXPECT_EQ(e.code, Errc::parse);
    EXPECT_NE(e.message.find("truncated"), std::string::npos) << e.message;
  }
  {
    SharedFramesLayout future = l;
    future.version = 2;
    RawObject later(test_name("future"), header_bytes(future), future.object_bytes());
    const Error e = refused(later.name);
    EXPECT_EQ(e.code, Errc::version);
    EXPECT_NE(e.message.find("layout version 2; this build reads version 1"), std::string::npos) << e.message;
  }
  {
    SharedFramesLayout dead = l;
    dead.writer_pid = 0x3ffffff0;  // above any pid_max
    RawObject left(test_name("dead"), header_bytes(dead), dead.object_bytes());
    const Error e = refused(left.name);
    EXPECT_EQ(e.code, Errc::device);
    EXPECT_NE(e.message.find("its writer (pid 1073741808) is gone"), std::string::npos) << e.message;
    // A new writer takes the dead one's name over.
    auto writer = SharedFrameWriter::create(left.name, {16, 8}, PixelFormat::rgb24, 2);
    ASSERT_TRUE(writer) << writer.error().message;
    EXPECT_TRUE(open_shared({left.name}));
  }
  {
    RawObject foreign(test_name("foreign-kept"), junk, junk.size());
    auto writer = SharedFrameWriter::create(foreign.name, {16, 8}, PixelFormat::rgb24, 2);
    ASSERT_FALSE(writer);  // another program's object is not ours to delete
    EXPECT_NE(writer.error().message.find("already exists and is not a camera this build reads"), std::string::npos);
  }
  const Error missing = refused("/arkiosk-test-none");
  EXPECT_EQ(missing.code, Errc::not_found);
  EXPECT_EQ(missing.message, "no shared camera '/arkiosk-test-none': is arkiosk-emulate --camera running?");
  EXPECT_EQ(refused("none").code, Errc::invalid_argument);
  auto no_buffers = open_shared({"/arkiosk-test-none", 0});
  ASSERT_FALSE(no_buffers);
  EXPECT_NE(no_buffers.error().message.find("0 buffers; give 1 to 32"), std::string::npos);
}

// --- across processes, and flat out -----------------------------------------------

TEST(SharedCameraProcesses, AChildWritesAt100HzAndTheParentReads50FramesInOrder) {
  const std::string name = test_name("fork");
  const ImageSize size{64, 48};
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  // Whatever fails below, the child does not outlive the test, nor its object.
  struct Reap {
    pid_t pid;
    std::string name;
    bool reaped = false;
    ~Reap() {
      if (pid > 0 && !reaped && ::kill(pid, SIGKILL) == 0) ::waitpid(pid, nullptr, 0);
      ::shm_unlink(name.c_str());
    }
  } reap{child, name};
  if (child == 0) {  // the writer, until it is killed; _exit: no gtest teardown here
    auto writer = SharedFrameWriter::create(name, size, PixelFormat::nv12, 4);
    if (!writer) ::_exit(3);
    Image image(PixelFormat::nv12, size, 3);
    for (std::uint64_t i = 0;; ++i) {
      if (!writer->publish(image.draw(i), monotonic_ns())) ::_exit(4);
      std::this_thread::sleep_for(10ms);
    }
  }
  Result<std::unique_ptr<FrameSource>> reader = fail(Errc::not_found, "not yet");
  for (int tries = 0; tries < 500 && !reader && reader.error().code == Errc::not_found; ++tries) {
    std::this_thread::sleep_for(10ms);
    reader = open_shared({name});
  }
  ASSERT_TRUE(reader) << reader.error().message;
  EXPECT_NE((*reader)->describe().find("writer pid " + std::to_string(child)), std::string::npos);
  Image image(PixelFormat::nv12, size, 0);
  std::uint64_t last = 0;
  TimeNs last_t = 0;
  for (int n = 0; n < 50; ++n) {
    auto f = (*reader)->next(kSecond);
    ASSERT_TRUE(f) << f.error().message;
    EXPECT_TRUE(image.is(f->image, f->sequence)) << "frame " << f->sequence;
    if (n > 0) {
      EXPECT_GT(f->sequence, last);
      EXPECT_GT(f->t_ns, last_t);
    }
    EXPECT_LE(f->t_ns, monotonic_ns());  // one CLOCK_MONOTONIC across the processes
    last = f->sequence;
    last_t = f->t_ns;
  }
  EXPECT_LE((*reader)->status().skipped, 5u) << "a reader that keeps up sees nearly every frame";

  ASSERT_EQ(::kill(child, SIGKILL), 0);
  const TimeNs killed = monotonic_ns();
  Result<CapturedFrame> f = fail(Errc::timeout, "");
  while (f || f.error().code == Errc::timeout) {  // perhaps one more frame, then the end
    f = (*reader)->next(kSecond);
    ASSERT_LT(monotonic_ns() - killed, 3 * kSecond);
  }
  EXPECT_EQ(f.error().code, Errc::device);  // found as a zombie: not reaped yet
  EXPECT_NE(f.error().message.find("its writer (pid " + std::to_string(child) + ") is gone"), std::string::npos)
      << f.error().message;
  EXPECT_EQ((*reader)->status().state, "writer gone");
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  reap.reaped = true;
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "the writer failed on its own: " << status;
  auto after = open_shared({name});  // the killed writer's object is left, and refused
  ASSERT_FALSE(after);
  EXPECT_EQ(after.error().code, Errc::device);
}

TEST(SharedCameraProcesses, ASlowReaderNeverSeesATornFrameWhileTheWriterRunsFlatOut) {
  const std::string name = test_name("flat-out");
  const ImageSize size{320, 240};
  auto writer = SharedFrameWriter::create(name, size, PixelFormat::rgb24, 4);
  ASSERT_TRUE(writer) << writer.error().message;
  auto reader = open_shared({name});
  ASSERT_TRUE(reader) << reader.error().message;
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> written{0};  // the writer's count, for this thread to read
  std::thread writing([&] {
    std::vector<std::uint8_t> pixels(static_cast<std::size_t>(size.width * size.height * 3));
    VideoFrame f;
    f.size = size;
    f.planes[0] = {pixels.data(), 3 * size.width};
    for (std::uint64_t i = 0; !stop.load(); ++i) {
      std::memset(pixels.data(), static_cast<int>(i % 256), pixels.size());  // self-consistent: all bytes = i
      (void)writer->publish(f, monotonic_ns());
      ++written;
    }
  });
  int torn = 0;
  std::uint64_t last = 0;
  for (int n = 0; n < 200; ++n) {
    auto f = (*reader)->next(5 * kSecond);
    ASSERT_TRUE(f) << f.error().message;
    const std::uint8_t* p = f->image.planes[0].data;
    const auto expected = static_cast<std::uint8_t>(f->sequence % 256);
    const std::size_t bytes = static_cast<std::size_t>(size.width * size.height * 3);
    if (std::count(p, p + bytes, expected) != static_cast<std::ptrdiff_t>(bytes)) ++torn;
    if (n > 0) {
      EXPECT_GT(f->sequence, last);
    }
    last = f->sequence;
    // Slow: the reader waits until the writer has published two more frames, so the
    // writer laps it every time. (A fixed 1 ms sleep lapped nothing once under TSan,
    // where the writer's own frame took as long: 201 written, 200 read, 0 skipped.)
    const std::uint64_t lapped = written.load() + 2;
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    while (written.load() < lapped && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(100us);
  }
  stop = true;
  writing.join();
  EXPECT_EQ(torn, 0);
  const SourceStatus st = (*reader)->status();
  EXPECT_EQ(st.frames, 200u);
  EXPECT_GT(st.skipped, 0u);
  std::cout << writer->published() << " frames written, 200 read, " << st.skipped << " skipped, " << st.retried
            << " copies retried\n";
}

}  // namespace
}  // namespace arkiosk::camera

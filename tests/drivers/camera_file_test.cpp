// The file camera: image sequences (pattern, directory), videos, looping and pacing, the
// buffer pool (a consumer that holds every frame stalls the source; a frame outlives its
// source), bad input named, and a recorded sequence replayed into the real compositor.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <unistd.h>

#include "arkiosk/camera/frame_source.hpp"
#include "arkiosk/render/compositor.hpp"
#include "arkiosk/render/gl_context.hpp"

namespace arkiosk::camera {
namespace {

namespace fs = std::filesystem;
constexpr int kW = 64, kH = 48;

// Frame i: a gradient whose channels encode i, so order and channel order both show.
cv::Mat frame_bgr(int i) {
  cv::Mat m(kH, kW, CV_8UC3);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) m.at<cv::Vec3b>(v, u) = {static_cast<std::uint8_t>(10 * i), static_cast<std::uint8_t>(u),
                                                          static_cast<std::uint8_t>(v + 100)};
  return m;
}

// Which frame a captured RGB frame is, checking every pixel; -1 if it is none.
int which(const CapturedFrame& f) {
  const std::uint8_t* p = f.image.planes[0].data;
  const int i = p[2] / 10;  // B, in RGB order the third byte
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const std::uint8_t* px = p + v * f.image.planes[0].stride + 3 * u;
      if (px[0] != v + 100 || px[1] != u || px[2] != 10 * i) return -1;
    }
  return i;
}

class FileCamera : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("arkiosk-camera-" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "seq");
    for (int i = 0; i < 5; ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "f-%03d.png", i + 1);  // numbered from 1
      ASSERT_TRUE(cv::imwrite((dir_ / "seq" / name).string(), frame_bgr(i)));
    }
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& p) const { return (dir_ / p).string(); }
  fs::path dir_;
};

TEST_F(FileCamera, APatternPlaysOnceInOrderThenEnds) {
  auto s = open_file({path("seq/f-%03d.png"), false, 0.0});
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ((*s)->size().width, kW);
  TimeNs last = 0;
  for (int i = 0; i < 5; ++i) {
    auto f = (*s)->next(1'000'000'000);
    ASSERT_TRUE(f) << f.error().message;
    EXPECT_EQ(which(*f), i);
    EXPECT_EQ(f->sequence, static_cast<std::uint64_t>(i));
    EXPECT_GT(f->t_ns, last);
    last = f->t_ns;
  }
  auto end = (*s)->next(1'000'000'000);
  ASSERT_FALSE(end);
  EXPECT_EQ(end.error().code, Errc::not_found);
  EXPECT_EQ((*s)->status().state, "ended");
  EXPECT_EQ((*s)->status().frames, 5u);
}

TEST_F(FileCamera, ADirectoryLoopsInNameOrder) {
  auto s = open_file({path("seq"), true, 0.0});
  ASSERT_TRUE(s) << s.error().message;
  for (int i = 0; i < 12; ++i) {
    auto f = (*s)->next(1'000'000'000);
    ASSERT_TRUE(f) << f.error().message;
    EXPECT_EQ(which(*f), i % 5) << "frame " << i;
  }
}

TEST_F(FileCamera, FramesArePacedAtTheRate) {
  auto s = open_file({path("seq"), true, 50.0});
  ASSERT_TRUE(s);
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 10; ++i) ASSERT_TRUE((*s)->next(1'000'000'000));
  // Frame 9 is due 180 ms after frame 0: never sooner (a lower bound, so no flakiness).
  EXPECT_GE(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(175));
  // A timeout shorter than the wait for the next frame returns without one.
  auto s2 = open_file({path("seq"), true, 2.0});
  ASSERT_TRUE(s2);
  ASSERT_TRUE((*s2)->next(1'000'000'000));
  auto early = (*s2)->next(10'000'000);
  ASSERT_FALSE(early);
  EXPECT_EQ(early.error().code, Errc::timeout);
}

TEST_F(FileCamera, ALosslessVideoReplaysEveryPixel) {
  {
    cv::VideoWriter w(path("clip.mkv"), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('F', 'F', 'V', '1'), 30,
                      cv::Size(kW, kH));
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 6; ++i) w.write(frame_bgr(i));
  }
  auto s = open_file({path("clip.mkv"), true, 0.0});
  ASSERT_TRUE(s) << s.error().message;
  for (int i = 0; i < 8; ++i) {
    auto f = (*s)->next(1'000'000'000);
    ASSERT_TRUE(f) << f.error().message;
    EXPECT_EQ(which(*f), i % 6) << "frame " << i;  // and round again
  }
}

TEST_F(FileCamera, AConsumerHoldingEveryBufferStallsTheSourceAndFramesOutliveIt) {
  auto s = open_file({path("seq"), true, 0.0});
  ASSERT_TRUE(s);
  std::vector<CapturedFrame> held;
  for (int i = 0; i < 4; ++i) {
    auto f = (*s)->next(1'000'000'000);
    ASSERT_TRUE(f);
    held.push_back(*f);
  }
  auto stalled = (*s)->next(1'000'000'000);
  ASSERT_FALSE(stalled);
  EXPECT_NE(stalled.error().message.find("held by its consumers"), std::string::npos);
  held.erase(held.begin());  // one buffer goes back
  auto again = (*s)->next(1'000'000'000);
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_EQ(which(*again), 4);
  s->reset();  // the source goes; its frames stay readable (ASan checks the memory)
  EXPECT_EQ(which(held.back()), 3);
}

TEST_F(FileCamera, BadInputIsNamed) {
  auto expect_error = [](const FileOptions& o, const std::string& part) {
    auto s = open_file(o);
    ASSERT_FALSE(s) << o.path;
    EXPECT_NE(s.error().message.find(part), std::string::npos) << s.error().message;
  };
  expect_error({path("absent.mkv"), true, 30}, "absent.mkv: no such file");
  expect_error({path("seq/g-%03d.png"), true, 30}, "no file matches the pattern");
  fs::create_directories(dir_ / "empty");
  expect_error({path("empty"), true, 30}, "holds no .png or .jpg images");
  { std::ofstream(path("junk.png")) << "not a png"; }
  expect_error({path("junk.png"), true, 30}, "junk.png: cannot read it as an image");
  { std::ofstream(path("junk.mkv")) << "not a video"; }
  expect_error({path("junk.mkv"), true, 30}, "junk.mkv: OpenCV cannot open it as a video");
  expect_error({path("seq"), true, -1}, "allowed 0 to 1000");
  // A frame of another size in the middle of a sequence.
  ASSERT_TRUE(cv::imwrite(path("seq/f-003.png"), cv::Mat(10, 10, CV_8UC3, cv::Scalar(1, 2, 3))));
  auto s = open_file({path("seq/f-%03d.png"), false, 0});
  ASSERT_TRUE(s);
  ASSERT_TRUE((*s)->next(1'000'000'000));
  ASSERT_TRUE((*s)->next(1'000'000'000));
  auto bad = (*s)->next(1'000'000'000);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("is 10x10, not 64x48"), std::string::npos) << bad.error().message;
}

// A recorded sequence through the real compositor: each frame, as the background of a
// composite with nothing virtual, comes back exactly.
TEST_F(FileCamera, ARecordedSequenceReplaysIntoTheRenderer) {
  auto gl = render::HeadlessGl::create();
  ASSERT_TRUE(gl) << gl.error().message;
  auto s = open_file({path("seq/f-%03d.png"), false, 0.0});
  ASSERT_TRUE(s);
  Intrinsics k;
  k.fx = k.fy = 60;
  k.cx = kW / 2.0;
  k.cy = kH / 2.0;
  auto c = render::Compositor::create(k, (*s)->size(), {0.1, 10.0});
  ASSERT_TRUE(c) << c.error().message;
  int replayed = 0;
  for (auto f = (*s)->next(1'000'000'000); f; f = (*s)->next(1'000'000'000)) {
    render::Frame frame;
    frame.occlusion = render::Occlusion::none;
    frame.video = f->image;  // the camera's buffer itself, no copy
    ASSERT_TRUE((*c)->render(frame));
    const auto rgba = (*c)->read_rgba();
    for (int i = 0; i < kW * kH; ++i)
      for (int ch = 0; ch < 3; ++ch)
        ASSERT_EQ(rgba[4 * static_cast<std::size_t>(i) + ch], f->image.planes[0].data[3 * i + ch])
            << "frame " << replayed << " pixel " << i;
    ++replayed;
  }
  EXPECT_EQ(replayed, 5);
}

}  // namespace
}  // namespace arkiosk::camera

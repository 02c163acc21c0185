// The headless display on llvmpipe: frames to PNGs (exact) and to videos (frame count
// exact, pixels within the codec's tolerance), letterboxing, and the clear errors.
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "arkiosk/display/display.hpp"
#include "display_test_gl.hpp"

namespace arkiosk::display {
namespace {

namespace fs = std::filesystem;
using test::Quadrants;
using test::QuadrantFrame;
using test::Rgb;

// Frame i's quadrants: distinct per frame, so a lost or repeated frame shows.
Quadrants frame_colours(int i) {
  const auto v = static_cast<std::uint8_t>(20 * i);
  return Quadrants{{255, v, 0}, {v, 200, 40}, {30, 60, static_cast<std::uint8_t>(250 - v)}, {240, 240, v}};
}

class DisplayHeadless : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(gl_.ok()) << "no surfaceless GLES 3 context (is Mesa's EGL installed?)";
    dir_ = fs::temp_directory_path() / ("arkiosk-display-test-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  test::SurfacelessGl gl_;
  fs::path dir_;
};

cv::Vec3b bgr(const Rgb& c) { return {c[2], c[1], c[0]}; }

// Largest channel difference between `image` and the quadrants drawn into `r`, with
// black around it; pixels within `margin` of an edge are skipped (filters blur them).
int worst_difference(const cv::Mat& image, const Quadrants& q, Rect r, int margin) {
  int worst = 0;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const int lx = x - r.x, ly = y - r.y;
      const bool inside = lx >= 0 && ly >= 0 && lx < r.width && ly < r.height;
      if (margin > 0) {
        const auto near = [&](int v, int edge) { return std::abs(v - edge) < margin; };
        if (near(lx, 0) || near(ly, 0) || near(lx, r.width) || near(ly, r.height) ||
            near(lx, r.width / 2) || near(ly, r.height / 2))
          continue;
      }
      const cv::Vec3b want = inside ? bgr(q.at(lx, ly, r.width, r.height)) : cv::Vec3b(0, 0, 0);
      const cv::Vec3b got = image.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(int(got[c]) - int(want[c])));
    }
  }
  return worst;
}

TEST_F(DisplayHeadless, WritesEveryFrameAsAnExactPng) {
  const ImageSize size{64, 48};
  auto display = open_headless({size, path("png/frame-%06d.png"), "", 30});
  ASSERT_TRUE(display) << display.error().message;
  EXPECT_EQ((*display)->describe(), "headless 64x48 " + path("png/frame-%06d.png"));
  QuadrantFrame frame(size);
  for (int i = 0; i < 3; ++i) {
    frame.paint(frame_colours(i));
    ASSERT_TRUE((*display)->present(frame.fbo(), size));
  }
  EXPECT_EQ((*display)->stats().frames, 3u);
  for (int i = 0; i < 3; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "frame-%06d.png", i);
    const cv::Mat png = cv::imread(path("png/") + name, cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(png.empty()) << name;
    ASSERT_EQ(png.type(), CV_8UC3);
    ASSERT_EQ(png.cols, 64);
    ASSERT_EQ(png.rows, 48);
    EXPECT_EQ(worst_difference(png, frame_colours(i), {0, 0, 64, 48}, 0), 0) << name;
  }
  for (const auto& entry : fs::directory_iterator(dir_ / "png"))  // the temp files were renamed
    EXPECT_EQ(entry.path().extension(), ".png") << entry.path();
  EXPECT_FALSE(fs::exists(path("png/frame-000003.png")));
}

TEST_F(DisplayHeadless, LetterboxesAFrameOfAnotherAspect) {
  // 64x48 (4:3) on 128x48: pillarboxed, no scaling, so exact.
  auto wide = open_headless({{128, 48}, path("wide-%d.png"), "", 30});
  ASSERT_TRUE(wide) << wide.error().message;
  QuadrantFrame frame({64, 48});
  frame.paint(Quadrants{});
  ASSERT_TRUE((*wide)->present(frame.fbo(), frame.size()));
  const cv::Mat pillar = cv::imread(path("wide-0.png"));
  ASSERT_FALSE(pillar.empty());
  EXPECT_EQ(worst_difference(pillar, Quadrants{}, {32, 0, 64, 48}, 0), 0);

  // 64x48 on 100x160: scaled up to 100x75 with bars above and below; linear filtering
  // blurs only the edges.
  auto tall = open_headless({{100, 160}, path("tall-%03d.png"), "", 30});
  ASSERT_TRUE(tall) << tall.error().message;
  ASSERT_TRUE((*tall)->present(frame.fbo(), frame.size()));
  const cv::Mat letter = cv::imread(path("tall-000.png"));
  ASSERT_FALSE(letter.empty());
  const Rect r = fit_rect({64, 48}, {100, 160});
  EXPECT_EQ(r.y, 42);
  EXPECT_EQ(r.height, 75);
  EXPECT_EQ(worst_difference(letter, Quadrants{}, r, 2), 0);
}

TEST_F(DisplayHeadless, LeavesTheCallersGlStateAsItWas) {
  auto display = open_headless({{32, 32}, "", "", 30});
  ASSERT_TRUE(display) << display.error().message;
  QuadrantFrame frame({16, 16});
  frame.paint(Quadrants{});
  glBindFramebuffer(GL_FRAMEBUFFER, frame.fbo());
  glEnable(GL_SCISSOR_TEST);
  glClearColor(0.25f, 0.5f, 0.75f, 1.0f);
  ASSERT_TRUE((*display)->present(frame.fbo(), frame.size()));
  GLint read = 0, draw = 0;
  glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read);
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &draw);
  EXPECT_EQ(GLuint(read), frame.fbo());
  EXPECT_EQ(GLuint(draw), frame.fbo());
  EXPECT_TRUE(glIsEnabled(GL_SCISSOR_TEST));
  GLfloat clear[4];
  glGetFloatv(GL_COLOR_CLEAR_VALUE, clear);
  EXPECT_FLOAT_EQ(clear[1], 0.5f);
  glDisable(GL_SCISSOR_TEST);
  EXPECT_EQ((*display)->describe(), "headless 32x32");
}

struct VideoCase {
  const char* file;
  int tolerance;  // largest channel error away from edges
};
void PrintTo(const VideoCase& c, std::ostream* out) { *out << c.file; }  // names the ctest entry

class DisplayHeadlessVideo : public DisplayHeadless, public ::testing::WithParamInterface<VideoCase> {};

TEST_P(DisplayHeadlessVideo, HoldsEveryFrameInOrder) {
  const ImageSize size{64, 48};
  const std::string file = path(GetParam().file);
  {
    auto display = open_headless({size, "", file, 25});
    ASSERT_TRUE(display) << display.error().message;
    QuadrantFrame frame(size);
    for (int i = 0; i < 10; ++i) {
      frame.paint(frame_colours(i));
      ASSERT_TRUE((*display)->present(frame.fbo(), size));
    }
  }  // closing the display finishes the file
  cv::VideoCapture video(file, cv::CAP_FFMPEG);
  ASSERT_TRUE(video.isOpened()) << file;
  int frames = 0;
  for (cv::Mat image; video.read(image); ++frames) {
    ASSERT_EQ(image.cols, 64);
    ASSERT_EQ(image.rows, 48);
    if (frames < 10) {
      EXPECT_LE(worst_difference(image, frame_colours(frames), {0, 0, 64, 48}, 4), GetParam().tolerance)
          << file << " frame " << frames;
    }
  }
  EXPECT_EQ(frames, 10) << file;
}

// FFV1 is lossless; MPEG-4 part 2 and Motion JPEG lose a little, most at the edges.
INSTANTIATE_TEST_SUITE_P(Codecs, DisplayHeadlessVideo,
                         ::testing::Values(VideoCase{"run.mkv", 0}, VideoCase{"run.mp4", 12},
                                           VideoCase{"run.avi", 12}, VideoCase{"RUN.MKV", 0}),
                         [](const auto& test_info) {
                           std::string n = test_info.param.file;
                           for (char& c : n) c = c == '.' ? '_' : c;
                           return n;
                         });

TEST_F(DisplayHeadless, PngsAndAVideoTogether) {
  const ImageSize size{32, 32};
  {
    auto display = open_headless({size, path("both/f%d.png"), path("both/run.mkv"), 30});
    ASSERT_TRUE(display) << display.error().message;
    EXPECT_EQ((*display)->describe(), "headless 32x32 " + path("both/f%d.png") + " " +
                                          path("both/run.mkv") + " (FFV1, lossless)");
    QuadrantFrame frame(size);
    frame.paint(Quadrants{});
    for (int i = 0; i < 4; ++i) ASSERT_TRUE((*display)->present(frame.fbo(), size));
  }
  EXPECT_TRUE(fs::exists(path("both/f3.png")));
  cv::VideoCapture video(path("both/run.mkv"), cv::CAP_FFMPEG);
  int frames = 0;  // counted by decoding: a container's frame count is an estimate
  for (cv::Mat image; video.read(image);) ++frames;
  EXPECT_EQ(frames, 4);
}

std::string open_error(const HeadlessOptions& options) {
  auto display = open_headless(options);
  EXPECT_FALSE(display);
  return display ? std::string() : display.error().message;
}

TEST_F(DisplayHeadless, BadPatternsAreRefusedWithAnExample) {
  EXPECT_EQ(open_error({{8, 8}, path("frame.png"), "", 30}),
            "PNG pattern '" + path("frame.png") + "': has no %d for the frame index (e.g. out/frame-%06d.png)");
  EXPECT_NE(open_error({{8, 8}, path("%d-%d.png"), "", 30}).find("more than one %d"), std::string::npos);
  EXPECT_NE(open_error({{8, 8}, path("%s.png"), "", 30}).find("only %d"), std::string::npos);
  EXPECT_NE(open_error({{8, 8}, path("%d/frame.png"), "", 30}).find("not a directory"), std::string::npos);
  // %% is a literal percent sign, not a conversion.
  auto ok = open_headless({{8, 8}, path("100%%-%02d.png"), "", 30});
  ASSERT_TRUE(ok) << ok.error().message;
  QuadrantFrame frame({8, 8});
  frame.paint(Quadrants{});
  ASSERT_TRUE((*ok)->present(frame.fbo(), frame.size()));
  EXPECT_TRUE(fs::exists(path("100%-00.png")));
}

TEST_F(DisplayHeadless, AnUnwritableDirectoryIsNamed) {
  fs::create_directories(dir_);
  std::ofstream(dir_ / "file") << "in the way";
  const std::string e = open_error({{8, 8}, path("file/frames/f-%d.png"), "", 30});
  EXPECT_NE(e.find("cannot create the directory " + path("file/frames") + " for the PNG frames"),
            std::string::npos) << e;
  const std::string v = open_error({{8, 8}, "", path("file/run.mkv"), 30});
  EXPECT_NE(v.find("directory " + path("file") + " for the video"), std::string::npos) << v;
}

TEST_F(DisplayHeadless, VideoErrorsNameThePathAndTheCodec) {
  EXPECT_EQ(open_error({{8, 8}, "", path("run.mov"), 30}),
            "video '" + path("run.mov") + "': unknown extension '.mov'; use .mp4 (mp4v), .mkv (FFV1) or .avi (MJPG)");
  EXPECT_NE(open_error({{8, 8}, "", path("run"), 30}).find("unknown extension ''"), std::string::npos);
  EXPECT_NE(open_error({{8, 8}, "", path("run.mkv"), 0}).find("fps"), std::string::npos);
  // A directory where the file belongs: FFmpeg cannot open it for writing.
  fs::create_directories(dir_ / "taken.mp4");
  EXPECT_EQ(open_error({{8, 8}, "", path("taken.mp4"), 30}),
            "cannot open the video writer for " + path("taken.mp4") +
                " (codec mp4v, MPEG-4 part 2, OpenCV's FFmpeg backend): is OpenCV built with FFmpeg?");
}

TEST_F(DisplayHeadless, NeedsACurrentContextAndARealFramebuffer) {
  auto display = open_headless({{8, 8}, "", "", 30});
  ASSERT_TRUE(display) << display.error().message;
  EXPECT_EQ((*display)->present(0, {8, 8}).error().message,
            "present: GL framebuffer 0 is not a framebuffer object on the current context");
  EXPECT_EQ((*display)->present(4242, {8, 8}).error().message,
            "present: GL framebuffer 4242 is not a framebuffer object on the current context");
  QuadrantFrame frame({8, 8});
  EXPECT_FALSE((*display)->present(frame.fbo(), {0, 8}));
  EXPECT_EQ((*display)->stats().frames, 0u);

  EXPECT_NE(open_error({{0, 8}, "", "", 30}).find("must be 1 to 16384"), std::string::npos);
  gl_.release_current();
  EXPECT_NE(open_error({{8, 8}, "", "", 30}).find("needs a current GLES 3 context"), std::string::npos);
  gl_.make_current();
}

}  // namespace
}  // namespace arkiosk::display

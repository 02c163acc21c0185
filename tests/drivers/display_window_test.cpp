// The window display under Xvfb (ctest runs this binary through xvfb-run): the
// letterboxed frame reaches the window's back buffer and, after the swap, the X server's
// picture of the window; and without a display the error says what to do.
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <optional>
#include <thread>

#include <gtest/gtest.h>

#include "arkiosk/display/display.hpp"
#include "display_test_gl.hpp"

// Last, and its macros that clash with C++ names undone (Xlib defines Status and None).
#include <X11/Xlib.h>
#include <X11/Xutil.h>
#undef Status
#undef None

namespace arkiosk::display {
namespace {

using test::Quadrants;
using test::QuadrantFrame;
using test::Rgb;

constexpr ImageSize kWindow{200, 100};
constexpr ImageSize kFrame{64, 48};  // 4:3 in a 2:1 window: bars left and right

// The colour the letterboxed frame should show at window pixel (x, y), or none near an
// edge, where linear filtering mixes neighbours.
std::optional<Rgb> expected_at(int x, int y, const Quadrants& q) {
  const Rect r = fit_rect(kFrame, kWindow);
  const int lx = x - r.x, ly = y - r.y;
  const auto near = [](int v, int edge) { return std::abs(v - edge) < 2; };
  if (near(lx, 0) || near(lx, r.width) || near(lx, r.width / 2) || near(ly, r.height / 2)) return std::nullopt;
  if (lx < 0 || lx >= r.width) return Rgb{0, 0, 0};
  return q.at(lx, ly, r.width, r.height);
}

// Largest channel error over the window, pixels given by get(x, y).
template <class Get>
int worst_difference(const Quadrants& q, Get get) {
  int worst = 0;
  for (int y = 0; y < kWindow.height; ++y)
    for (int x = 0; x < kWindow.width; ++x)
      if (auto want = expected_at(x, y, q)) {
        const Rgb got = get(x, y);
        for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(int(got[c]) - int((*want)[c])));
      }
  return worst;
}

bool has_display() {
  const char* d = std::getenv("DISPLAY");
  return d != nullptr && *d != '\0';
}

// What the X server shows in the window titled `title`: the pixels after the swap.
class XWindowReader {
 public:
  explicit XWindowReader(const std::string& title) : x_(XOpenDisplay(nullptr)) {
    if (x_ == nullptr) return;
    XSetErrorHandler([](::Display*, XErrorEvent*) { return 0; });  // a BadMatch reads as "not yet"
    Window root = 0, parent = 0, *children = nullptr;
    unsigned count = 0;
    XQueryTree(x_, DefaultRootWindow(x_), &root, &parent, &children, &count);
    for (unsigned i = 0; i < count && window_ == 0; ++i) {
      char* name = nullptr;
      if (XFetchName(x_, children[i], &name) && name != nullptr) {
        if (title == name) window_ = children[i];
        XFree(name);
      }
    }
    if (children != nullptr) XFree(children);
  }
  ~XWindowReader() {
    if (x_ != nullptr) XCloseDisplay(x_);
  }
  bool found() const { return window_ != 0; }

  // The window's pixels as RGB, or empty.
  std::vector<Rgb> read() {
    XSync(x_, False);
    XImage* image = XGetImage(x_, window_, 0, 0, kWindow.width, kWindow.height, AllPlanes, ZPixmap);
    if (image == nullptr) return {};
    std::vector<Rgb> out;
    const auto channel = [](unsigned long pixel, unsigned long mask) {
      int shift = 0;
      for (; mask != 0 && !(mask & 1); mask >>= 1) ++shift;
      return static_cast<std::uint8_t>(((pixel >> shift) & mask) * 255 / (mask ? mask : 1));
    };
    for (int y = 0; y < kWindow.height; ++y)
      for (int x = 0; x < kWindow.width; ++x) {
        const unsigned long p = XGetPixel(image, x, y);
        out.push_back({channel(p, image->red_mask), channel(p, image->green_mask), channel(p, image->blue_mask)});
      }
    XDestroyImage(image);
    return out;
  }

 private:
  ::Display* x_;
  Window window_ = 0;
};

TEST(DisplayWindow, ThePresentedFrameReachesTheWindowLetterboxed) {
  if (!has_display()) GTEST_SKIP() << "no DISPLAY: ctest runs this under xvfb-run";
  std::vector<std::uint8_t> captured;
  ImageSize captured_size;
  WindowOptions options;
  options.size = kWindow;
  options.title = "arkiosk display test " + std::to_string(::getpid());
  options.vsync = false;
  options.on_present = [&](ImageSize s, std::span<const std::uint8_t> rgba) {
    captured_size = s;
    captured.assign(rgba.begin(), rgba.end());
  };
  auto window = open_window(options);
  ASSERT_TRUE(window) << window.error().message;
  EXPECT_EQ((*window)->size().width, kWindow.width);
  EXPECT_EQ((*window)->size().height, kWindow.height);
  EXPECT_EQ((*window)->describe(), "window 200x100");
  EXPECT_FALSE((*window)->close_requested());

  QuadrantFrame frame(kFrame);  // on the window's context, which open_window made current
  const Quadrants q;
  frame.paint(q);
  ASSERT_TRUE((*window)->present(frame.fbo(), kFrame));

  // The back buffer, just before the swap.
  ASSERT_EQ(captured_size.width, kWindow.width);
  ASSERT_EQ(captured_size.height, kWindow.height);
  ASSERT_EQ(captured.size(), std::size_t(kWindow.width * kWindow.height * 4));
  EXPECT_EQ(worst_difference(q, [&](int x, int y) {
              const std::uint8_t* p = &captured[(std::size_t(y) * kWindow.width + x) * 4];
              return Rgb{p[0], p[1], p[2]};
            }),
            0);

  // The X server's copy of the window, after the swap (it may take a moment to land).
  XWindowReader reader(options.title);
  ASSERT_TRUE(reader.found()) << "no X window titled '" << options.title << "'";
  int worst = 255;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);  // busy CI, ASan
  for (int attempt = 0; worst != 0 && std::chrono::steady_clock::now() < deadline; ++attempt) {
    if (attempt > 0) {
      ASSERT_TRUE((*window)->present(frame.fbo(), kFrame));
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    const std::vector<Rgb> shown = reader.read();
    if (shown.size() == std::size_t(kWindow.width * kWindow.height))
      worst = worst_difference(q, [&](int x, int y) { return shown[std::size_t(y) * kWindow.width + x]; });
  }
  EXPECT_EQ(worst, 0) << "the X server's picture of the window differs from the frame";
  EXPECT_GE((*window)->stats().frames, 1u);
}

TEST(DisplayWindow, WindowsOpenOneAfterAnotherAndSideBySide) {
  if (!has_display()) GTEST_SKIP() << "no DISPLAY: ctest runs this under xvfb-run";
  for (int round = 0; round < 2; ++round) {  // GLFW terminated with the last window, then again
    auto first = open_window({{64, 64}, "first", false, {}});
    ASSERT_TRUE(first) << first.error().message;
    auto second = open_window({{32, 32}, "second", false, {}});  // its context is current now
    ASSERT_TRUE(second) << second.error().message;
    first->reset();
    QuadrantFrame frame({16, 16});
    frame.paint(Quadrants{});
    EXPECT_TRUE((*second)->present(frame.fbo(), frame.size()));
  }
}

TEST(DisplayWindow, WithoutADisplayTheErrorSaysWhatToDo) {
  // Unset here too, so the check holds under xvfb-run as well.
  const char* saved = std::getenv("DISPLAY");
  const std::string display = saved != nullptr ? saved : "";
  unsetenv("DISPLAY");
  unsetenv("WAYLAND_DISPLAY");
  auto window = open_window({});
  if (!display.empty()) setenv("DISPLAY", display.c_str(), 1);
  ASSERT_FALSE(window);
  EXPECT_EQ(window.error().message, "no X/Wayland display: set DISPLAY or run under xvfb-run");
  EXPECT_EQ(window.error().code, Errc::not_found);
}

TEST(DisplayWindow, ABadSizeIsRefused) {
  auto window = open_window({{0, 480}, "arkiosk", true, {}});
  ASSERT_FALSE(window);
  EXPECT_EQ(window.error().message, "window size 0x480 must be positive");
}

}  // namespace
}  // namespace arkiosk::display

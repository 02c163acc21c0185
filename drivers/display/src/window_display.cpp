// The window display: GLFW 3.3 with a GLES 3.0 context made through EGL, the same API
// as on the box, so what runs in the window runs on KMS. For development and tests.
#include <GLES3/gl3.h>
#include <GLFW/glfw3.h>

#include <cstdlib>
#include <mutex>

#include "arkiosk/display/display.hpp"
#include "gl_blit.hpp"
#include "present_stats.hpp"

namespace arkiosk::display {
namespace {

// GLFW is process-global: initialised with the first window, terminated with the last.
std::mutex glfw_mutex;
int glfw_windows = 0;

std::string glfw_error() {
  const char* text = nullptr;
  glfwGetError(&text);
  return text != nullptr ? text : "no detail from GLFW";
}

bool env_set(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0';
}

Status acquire_glfw() {
  std::lock_guard lock(glfw_mutex);
  if (glfw_windows == 0) {
    if (!env_set("DISPLAY") && !env_set("WAYLAND_DISPLAY")) {
      return fail(Errc::not_found, "no X/Wayland display: set DISPLAY or run under xvfb-run");
    }
    if (glfwInit() != GLFW_TRUE) return fail(Errc::device, "GLFW cannot start: " + glfw_error());
  }
  ++glfw_windows;
  return {};
}

void release_glfw() {
  std::lock_guard lock(glfw_mutex);
  if (--glfw_windows == 0) glfwTerminate();
}

class WindowDisplay final : public Display {
 public:
  explicit WindowDisplay(WindowOptions o) : options_(std::move(o)) {}
  ~WindowDisplay() override {
    if (window_ != nullptr) glfwDestroyWindow(window_);
    if (glfw_held_) release_glfw();
  }

  Status init() {
    const ImageSize s = options_.size;
    if (s.width <= 0 || s.height <= 0) {
      return fail(Errc::invalid_argument, "window size " + std::to_string(s.width) + "x" +
                                              std::to_string(s.height) + " must be positive");
    }
    if (auto ok = acquire_glfw(); !ok) return ok;
    glfw_held_ = true;
    glfwDefaultWindowHints();  // hints are global: start from a known state
    glfwWindowHint(GLFW_CLIENT_API, GLFW_OPENGL_ES_API);
    glfwWindowHint(GLFW_CONTEXT_CREATION_API, GLFW_EGL_CONTEXT_API);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 0);
    glfwWindowHint(GLFW_ALPHA_BITS, 0);  // an alpha-key frame must not make the window see-through
    window_ = glfwCreateWindow(s.width, s.height, options_.title.c_str(), nullptr, nullptr);
    if (window_ == nullptr) {
      return fail(Errc::device, "cannot open a " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                                    " window with a GLES 3.0 context through EGL: " + glfw_error());
    }
    glfwMakeContextCurrent(window_);
    glfwSwapInterval(options_.vsync ? 1 : 0);
    glfwSetKeyCallback(window_, [](GLFWwindow* w, int key, int, int action, int) {
      if (key == GLFW_KEY_ESCAPE && action == GLFW_PRESS) glfwSetWindowShouldClose(w, GLFW_TRUE);
    });
    return {};
  }

  ImageSize size() const override {
    ImageSize s;
    glfwGetFramebufferSize(window_, &s.width, &s.height);
    return s;
  }

  Status present(unsigned gl_framebuffer, ImageSize frame) override {
    if (glfwGetCurrentContext() != window_) glfwMakeContextCurrent(window_);
    const ImageSize out = size();
    if (out.width > 0 && out.height > 0) {  // 0x0 while minimised: nothing to draw into
      if (auto ok = detail::blit_letterboxed(gl_framebuffer, frame, 0, out); !ok) return ok;
      if (options_.on_present) {
        detail::read_rgba_top_down(0, out, capture_);
        options_.on_present(out, capture_);
      }
    }
    glfwSwapBuffers(window_);
    glfwPollEvents();
    stats_.presented(monotonic_ns());
    return {};
  }

  bool close_requested() const override { return glfwWindowShouldClose(window_) == GLFW_TRUE; }

  std::string describe() const override {
    const ImageSize s = size();
    return "window " + std::to_string(s.width) + "x" + std::to_string(s.height);
  }

  PresentStats stats() const override { return stats_.stats(); }

 private:
  WindowOptions options_;
  GLFWwindow* window_ = nullptr;
  bool glfw_held_ = false;
  std::vector<std::uint8_t> capture_;
  detail::StatsRecorder stats_;
};

}  // namespace

Result<std::unique_ptr<Display>> open_window(const WindowOptions& options) {
  auto display = std::make_unique<WindowDisplay>(options);
  if (auto ok = display->init(); !ok) return tl::unexpected(ok.error());
  return display;
}

}  // namespace arkiosk::display

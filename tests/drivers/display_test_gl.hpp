#pragma once
// What the display tests share: a surfaceless GLES 3 context (the headless display uses
// the caller's) and a framebuffer filled with four coloured quadrants, the "frame".
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES3/gl3.h>

#include <array>
#include <cstdint>

#include <gtest/gtest.h>

#include "arkiosk/core/camera.hpp"

namespace arkiosk::display::test {

using Rgb = std::array<std::uint8_t, 3>;

// Quadrants as seen on screen (row 0 at the top).
struct Quadrants {
  Rgb top_left{255, 0, 0};
  Rgb top_right{0, 255, 0};
  Rgb bottom_left{0, 0, 255};
  Rgb bottom_right{255, 255, 255};

  // The colour at pixel (x, y) of a w x h image of these quadrants.
  Rgb at(int x, int y, int w, int h) const {
    const bool right = 2 * x >= w, bottom = 2 * y >= h;
    return bottom ? (right ? bottom_right : bottom_left) : (right ? top_right : top_left);
  }
};

// EGL on Mesa's surfaceless platform, as render::HeadlessGl makes it (kept here so the
// display tests depend on no other module).
class SurfacelessGl {
 public:
  SurfacelessGl() {
    auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (get_display == nullptr) return;
    display_ = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (display_ == EGL_NO_DISPLAY || !eglInitialize(display_, nullptr, nullptr)) return;
    eglBindAPI(EGL_OPENGL_ES_API);
    const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                                     EGL_OPENGL_ES3_BIT, EGL_NONE};
    EGLConfig config{};
    EGLint count = 0;
    if (!eglChooseConfig(display_, config_attribs, &config, 1, &count) || count < 1) return;
    const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_NONE};
    context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, context_attribs);
    make_current();
  }
  ~SurfacelessGl() {
    if (display_ == EGL_NO_DISPLAY) return;
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context_ != EGL_NO_CONTEXT) eglDestroyContext(display_, context_);
    eglTerminate(display_);
  }
  SurfacelessGl(const SurfacelessGl&) = delete;
  SurfacelessGl& operator=(const SurfacelessGl&) = delete;

  bool ok() const { return context_ != EGL_NO_CONTEXT && eglGetCurrentContext() == context_; }
  bool make_current() { return eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_); }
  void release_current() { eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT); }

 private:
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
};

// An RGBA8 framebuffer of `size` on the current context, painted with quadrants by
// scissored clears (exact colours, no shader).
class QuadrantFrame {
 public:
  explicit QuadrantFrame(ImageSize size) : size_(size) {
    glGenTextures(1, &texture_);
    glBindTexture(GL_TEXTURE_2D, texture_);
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA8, size.width, size.height);
    glGenFramebuffers(1, &fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, texture_, 0);
    EXPECT_EQ(glCheckFramebufferStatus(GL_FRAMEBUFFER), GLenum(GL_FRAMEBUFFER_COMPLETE));
  }
  ~QuadrantFrame() {
    glDeleteFramebuffers(1, &fbo_);
    glDeleteTextures(1, &texture_);
  }
  QuadrantFrame(const QuadrantFrame&) = delete;
  QuadrantFrame& operator=(const QuadrantFrame&) = delete;

  void paint(const Quadrants& q) {
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glEnable(GL_SCISSOR_TEST);
    const int w = size_.width, h = size_.height, hw = (w + 1) / 2, hh = (h + 1) / 2;
    // GL's rows run bottom-up: the top of the picture is the high y.
    const auto fill = [](int x, int y, int fw, int fh, const Rgb& c) {
      glScissor(x, y, fw, fh);
      glClearColor(c[0] / 255.0f, c[1] / 255.0f, c[2] / 255.0f, 1.0f);
      glClear(GL_COLOR_BUFFER_BIT);
    };
    fill(0, h - hh, hw, hh, q.top_left);
    fill(hw, h - hh, w - hw, hh, q.top_right);
    fill(0, 0, hw, h - hh, q.bottom_left);
    fill(hw, 0, w - hw, h - hh, q.bottom_right);
    glDisable(GL_SCISSOR_TEST);
  }

  unsigned fbo() const { return fbo_; }
  ImageSize size() const { return size_; }

 private:
  ImageSize size_;
  GLuint texture_ = 0, fbo_ = 0;
};

}  // namespace arkiosk::display::test

// The GL projection through a real rasteriser (Mesa llvmpipe here, the board's GPU on
// the box, EGL surfaceless): points land on the pixel Eq. 1 gives, rows run down, and
// the window depth the hardware computes converts back to the true camera Z.
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES3/gl3.h>

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "arkiosk/core/depth.hpp"
#include "arkiosk/core/gl_projection.hpp"

namespace arkiosk {
namespace {

constexpr ImageSize kSize{320, 240};

// A headless GLES 3 context with an offscreen framebuffer of kSize.
class GlesOffscreen : public ::testing::Test {
 protected:
  void SetUp() override {
    auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    ASSERT_NE(get_platform_display, nullptr) << "EGL_EXT_platform_base is missing";
    display_ = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    ASSERT_NE(display_, EGL_NO_DISPLAY) << "no surfaceless EGL display (is Mesa installed?)";
    ASSERT_TRUE(eglInitialize(display_, nullptr, nullptr)) << "eglInitialize failed";
    ASSERT_TRUE(eglBindAPI(EGL_OPENGL_ES_API));
    const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                                     EGL_OPENGL_ES3_BIT, EGL_NONE};
    EGLConfig config{};
    EGLint count = 0;
    ASSERT_TRUE(eglChooseConfig(display_, config_attribs, &config, 1, &count) && count == 1);
    const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_NONE};
    context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, context_attribs);
    ASSERT_NE(context_, EGL_NO_CONTEXT);
    ASSERT_TRUE(eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_));

    glGenRenderbuffers(2, renderbuffers_);
    glBindRenderbuffer(GL_RENDERBUFFER, renderbuffers_[0]);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA32F, kSize.width, kSize.height);
    glBindRenderbuffer(GL_RENDERBUFFER, renderbuffers_[1]);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, kSize.width, kSize.height);
    glGenFramebuffers(1, &framebuffer_);
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                              renderbuffers_[0]);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                              renderbuffers_[1]);
    ASSERT_EQ(glCheckFramebufferStatus(GL_FRAMEBUFFER), static_cast<GLenum>(GL_FRAMEBUFFER_COMPLETE))
        << "RGBA32F is not renderable (EXT_color_buffer_float missing?)";
    glViewport(0, 0, kSize.width, kSize.height);
    glDepthRangef(0.0f, 1.0f);
    program_ = link_program();
    ASSERT_NE(program_, 0u);
  }

  void TearDown() override {
    if (display_ == EGL_NO_DISPLAY) return;
    glDeleteProgram(program_);
    glDeleteFramebuffers(1, &framebuffer_);
    glDeleteRenderbuffers(2, renderbuffers_);
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
    eglTerminate(display_);
  }

  // Draws camera-frame vertices; each fragment writes (tag, window depth, 0, 1).
  void draw(GLenum mode, const std::vector<float>& xyz, const std::vector<float>& tags,
            const Mat4& projection) {
    glClearColor(0, 0, 0, 0);
    glClearDepthf(1.0f);
    glEnable(GL_DEPTH_TEST);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glUseProgram(program_);
    const Eigen::Matrix4f p = projection.cast<float>();  // column-major, as GL wants
    glUniformMatrix4fv(glGetUniformLocation(program_, "projection"), 1, GL_FALSE, p.data());
    GLuint buffers[2];
    glGenBuffers(2, buffers);
    glBindBuffer(GL_ARRAY_BUFFER, buffers[0]);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(xyz.size() * sizeof(float)), xyz.data(),
                 GL_STATIC_DRAW);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    glEnableVertexAttribArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, buffers[1]);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(tags.size() * sizeof(float)),
                 tags.data(), GL_STATIC_DRAW);
    glVertexAttribPointer(1, 1, GL_FLOAT, GL_FALSE, 0, nullptr);
    glEnableVertexAttribArray(1);
    glDrawArrays(mode, 0, static_cast<GLsizei>(xyz.size() / 3));
    glDeleteBuffers(2, buffers);
    ASSERT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
  }

  // The framebuffer as RGBA floats, rows bottom-up as GL stores them.
  std::vector<float> read_back() {
    std::vector<float> rgba(4u * kSize.width * kSize.height);
    glReadPixels(0, 0, kSize.width, kSize.height, GL_RGBA, GL_FLOAT, rgba.data());
    EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
    return rgba;
  }

 private:
  static GLuint compile(GLenum type, const char* source) {
    const GLuint shader = glCreateShader(type);
    glShaderSource(shader, 1, &source, nullptr);
    glCompileShader(shader);
    GLint ok = 0;
    glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (!ok) {
      char log[1024];
      glGetShaderInfoLog(shader, sizeof log, nullptr, log);
      ADD_FAILURE() << "shader: " << log;
    }
    return shader;
  }

  static GLuint link_program() {
    const GLuint vs = compile(GL_VERTEX_SHADER, R"(#version 300 es
      layout(location = 0) in vec3 p_camera;
      layout(location = 1) in float tag;
      uniform mat4 projection;
      flat out float v_tag;
      void main() {
        gl_Position = projection * vec4(p_camera, 1.0);
        gl_PointSize = 1.0;
        v_tag = tag;
      })");
    const GLuint fs = compile(GL_FRAGMENT_SHADER, R"(#version 300 es
      precision highp float;
      flat in float v_tag;
      out vec4 colour;
      void main() { colour = vec4(v_tag, gl_FragCoord.z, 0.0, 1.0); })");
    const GLuint program = glCreateProgram();
    glAttachShader(program, vs);
    glAttachShader(program, fs);
    glLinkProgram(program);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(program, GL_LINK_STATUS, &ok);
    return ok ? program : 0;
  }

  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  GLuint renderbuffers_[2] = {0, 0};
  GLuint framebuffer_ = 0;
  GLuint program_ = 0;
};

Intrinsics off_centre_camera() {
  Intrinsics k;
  k.fx = 301.0;
  k.fy = 287.5;
  k.cx = 171.3;  // deliberately not the image centre, so a flipped axis shows
  k.cy = 104.8;
  return k;
}

TEST_F(GlesOffscreen, PointsLandOnTheEquationOnePixelWithRowsDown) {
  const Intrinsics k = off_centre_camera();
  const CameraModel camera = *CameraModel::create(k, kSize);
  const ClipRange clip{0.1, 30.0};
  const Mat4 projection = *gl_projection(k, kSize, clip);

  // One point per 8x8 cell, up to 0.4 px from its pixel centre: a half-pixel or a
  // row-order mistake puts many of them on a neighbour.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> jitter(-0.4, 0.4), depth(0.5, 20.0);
  std::vector<float> xyz, tags;
  std::vector<std::pair<int, int>> expected;  // (column, row) per tag
  for (int row = 3; row < kSize.height; row += 8) {
    for (int col = 3; col < kSize.width; col += 8) {
      const Vec2 pixel(col + jitter(rng), row + jitter(rng));
      const Vec3 p = *camera.unproject(pixel, depth(rng));
      xyz.insert(xyz.end(), {float(p.x()), float(p.y()), float(p.z())});
      expected.emplace_back(col, row);
      tags.push_back(float(expected.size()));
    }
  }
  draw(GL_POINTS, xyz, tags, projection);
  const std::vector<float> rgba = read_back();

  std::size_t found = 0, misplaced = 0;
  for (int y = 0; y < kSize.height; ++y) {
    for (int x = 0; x < kSize.width; ++x) {
      const float tag = rgba[4u * (static_cast<std::size_t>(y) * kSize.width + x)];
      if (tag == 0.0f) continue;
      ++found;
      const auto [col, row] = expected.at(static_cast<std::size_t>(tag) - 1);
      // GL row y counts from the bottom: image row = height - 1 - y.
      if (x != col || kSize.height - 1 - y != row) ++misplaced;
    }
  }
  EXPECT_EQ(found, expected.size());
  EXPECT_EQ(misplaced, 0u);
}

TEST_F(GlesOffscreen, HardwareWindowDepthConvertsBackToTrueZ) {
  const Intrinsics k = off_centre_camera();
  const CameraModel camera = *CameraModel::create(k, kSize);
  const ClipRange clip{0.1, 25.0};
  const Mat4 projection = *gl_projection(k, kSize, clip);

  // A tilted plane n . p = d that fills the view: Z at each pixel is d / (n . ray).
  const Vec3 n = Vec3(0.25, -0.4, 1.0).normalized();
  const double d = 3.0;
  const auto on_plane = [&](double u, double v) {
    const Vec3 ray = *camera.pixel_to_ray(Vec2(u, v));
    return Vec3(ray * (d / n.dot(ray)));
  };
  const Vec3 c00 = on_plane(-50, -50), c10 = on_plane(kSize.width + 50, -50),
             c01 = on_plane(-50, kSize.height + 50),
             c11 = on_plane(kSize.width + 50, kSize.height + 50);
  std::vector<float> xyz;
  for (const Vec3* v : {&c00, &c10, &c11, &c00, &c11, &c01})
    xyz.insert(xyz.end(), {float(v->x()), float(v->y()), float(v->z())});
  draw(GL_TRIANGLES, xyz, std::vector<float>(6, 1.0f), projection);
  const std::vector<float> rgba = read_back();

  std::vector<float> window_depth(static_cast<std::size_t>(kSize.width) * kSize.height);
  for (std::size_t i = 0; i < window_depth.size(); ++i) window_depth[i] = rgba[4 * i + 1];
  std::vector<float> depth_map(window_depth.size());
  ASSERT_TRUE(window_depths_to_depth_map(window_depth, clip, depth_map));

  double worst_relative = 0.0;
  for (int y = 0; y < kSize.height; ++y) {
    for (int x = 0; x < kSize.width; ++x) {
      const int row = kSize.height - 1 - y;
      const double truth = on_plane(x, row).z();
      const double measured = depth_map[static_cast<std::size_t>(y) * kSize.width + x];
      ASSERT_GT(measured, 0.0) << "pixel (" << x << ", " << row << ") was not drawn";
      worst_relative = std::max(worst_relative, std::abs(measured - truth) / truth);
    }
  }
  // float32 window depth limits this to about 1e-4 at these distances.
  EXPECT_LT(worst_relative, 1e-3);
  std::printf("hardware depth vs analytic plane: worst relative error %.2e\n", worst_relative);
}

}  // namespace
}  // namespace arkiosk

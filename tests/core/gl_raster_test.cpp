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

    glGenRenderbuffers(1, &colour_);
    glBindRenderbuffer(GL_RENDERBUFFER, colour_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA32F, kSize.width, kSize.height);
    // The depth buffer is a texture, so a second pass can read the stored 24-bit values
    // (GLES cannot glReadPixels depth).
    glGenTextures(1, &depth_);
    glBindTexture(GL_TEXTURE_2D, depth_);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, kSize.width, kSize.height, 0,
                 GL_DEPTH_COMPONENT, GL_UNSIGNED_INT, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glGenFramebuffers(1, &framebuffer_);
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour_);
    attach_depth(true);
    ASSERT_EQ(glCheckFramebufferStatus(GL_FRAMEBUFFER), static_cast<GLenum>(GL_FRAMEBUFFER_COMPLETE))
        << "RGBA32F is not renderable (EXT_color_buffer_float missing?)";
    glViewport(0, 0, kSize.width, kSize.height);
    glDepthRangef(0.0f, 1.0f);
    program_ = link_program(kDrawVertex, kDrawFragment);
    copy_depth_program_ = link_program(kFullScreenVertex, kCopyDepthFragment);
    ASSERT_NE(program_, 0u);
    ASSERT_NE(copy_depth_program_, 0u);
  }

  void TearDown() override {
    if (display_ == EGL_NO_DISPLAY) return;
    glDeleteProgram(program_);
    glDeleteProgram(copy_depth_program_);
    glDeleteFramebuffers(1, &framebuffer_);
    glDeleteRenderbuffers(1, &colour_);
    glDeleteTextures(1, &depth_);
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

  // Replaces the colour buffer's red channel with the depth buffer's stored values
  // (window depth, quantised to 24 bits), sampled texel by texel.
  void copy_depth_to_red() {
    attach_depth(false);  // sampling an attached depth texture would be a feedback loop
    glDisable(GL_DEPTH_TEST);
    glUseProgram(copy_depth_program_);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, depth_);
    glUniform1i(glGetUniformLocation(copy_depth_program_, "depth"), 0);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    attach_depth(true);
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

  void attach_depth(bool attached) {
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D,
                           attached ? depth_ : 0, 0);
  }

  static constexpr const char* kDrawVertex = R"(#version 300 es
      layout(location = 0) in vec3 p_camera;
      layout(location = 1) in float tag;
      uniform mat4 projection;
      flat out float v_tag;
      void main() {
        gl_Position = projection * vec4(p_camera, 1.0);
        gl_PointSize = 1.0;
        v_tag = tag;
      })";
  static constexpr const char* kDrawFragment = R"(#version 300 es
      precision highp float;
      flat in float v_tag;
      out vec4 colour;
      void main() { colour = vec4(v_tag, gl_FragCoord.z, 0.0, 1.0); })";
  static constexpr const char* kFullScreenVertex = R"(#version 300 es
      void main() {
        vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
        gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
      })";
  static constexpr const char* kCopyDepthFragment = R"(#version 300 es
      precision highp float;
      uniform highp sampler2D depth;
      out vec4 colour;
      void main() {
        colour = vec4(texelFetch(depth, ivec2(gl_FragCoord.xy), 0).r, 0.0, 0.0, 1.0);
      })";

  static GLuint link_program(const char* vertex, const char* fragment) {
    const GLuint vs = compile(GL_VERTEX_SHADER, vertex);
    const GLuint fs = compile(GL_FRAGMENT_SHADER, fragment);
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
  GLuint colour_ = 0;
  GLuint depth_ = 0;
  GLuint framebuffer_ = 0;
  GLuint program_ = 0;
  GLuint copy_depth_program_ = 0;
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
  const std::vector<float> fragment = read_back();  // green: gl_FragCoord.z as a float
  copy_depth_to_red();
  const std::vector<float> stored = read_back();    // red: the 24-bit depth buffer

  const std::size_t pixels = static_cast<std::size_t>(kSize.width) * kSize.height;
  std::vector<float> window_depth(pixels);
  for (std::size_t i = 0; i < pixels; ++i) window_depth[i] = fragment[4 * i + 1];
  std::vector<float> depth_map(pixels);
  ASSERT_TRUE(window_depths_to_depth_map(window_depth, clip, depth_map));

  const double unorm24 = std::ldexp(1.0, 24) - 1.0;
  double worst_fragment = 0.0, worst_buffer_steps = 0.0;
  for (int y = 0; y < kSize.height; ++y) {
    for (int x = 0; x < kSize.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * kSize.width + x;
      const double truth = on_plane(x, kSize.height - 1 - y).z();
      ASSERT_GT(depth_map[i], 0.0) << "pixel (" << x << ", " << y << ") was not drawn";
      worst_fragment = std::max(worst_fragment, std::abs(depth_map[i] - truth) / truth);
      // The stored fixed-point value, converted with depth.hpp, against the truth, in
      // units of one 24-bit step at that depth (dz/dd over 2^24 - 1).
      const auto value = static_cast<std::uint32_t>(std::lround(stored[4 * i] * unorm24));
      const double z = depth_buffer_to_z(value, DepthBits::b24, clip);
      const double step = truth * truth * (clip.far_m - clip.near_m) /
                          (clip.far_m * clip.near_m) / unorm24;
      worst_buffer_steps = std::max(worst_buffer_steps, std::abs(z - truth) / step);
    }
  }
  // Measured: 5e-6 relative from float32 window depth, and within 2 steps of the buffer.
  EXPECT_LT(worst_fragment, 2e-5);
  EXPECT_LT(worst_buffer_steps, 4.0);
  std::printf("hardware depth vs analytic plane: fragment depth worst relative error %.2e; "
              "24-bit buffer worst error %.2f steps\n",
              worst_fragment, worst_buffer_steps);
}

}  // namespace
}  // namespace arkiosk

#include "arkiosk/render/compositor.hpp"

#include <GLES3/gl3.h>

#include <cmath>
#include <string>

#include "arkiosk/core/depth.hpp"
#include "arkiosk_render_shaders.hpp"
#include "gl_program.hpp"

namespace arkiosk::render {

struct GpuMesh {
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLsizei count = 0;
};

struct Compositor::Gl {
  GLuint framebuffer = 0, colour = 0, depth = 0;  // the frame; depth is a texture to read back
  GLuint readback_framebuffer = 0, readback = 0;   // R32F copy of the depth buffer
  GLuint video = 0, depth_map = 0;                 // per-frame uploads
  ImageSize video_size, depth_map_size;
  GLuint lit = 0, depth_only = 0, background = 0, depth_write = 0, copy_depth = 0;
  GLuint empty_vao = 0;
  std::vector<GpuMesh> meshes;
};

namespace {

void set_matrix(GLuint program, const char* name, const Mat4& m) {
  const Eigen::Matrix4f f = m.cast<float>();  // column-major, as GL expects
  glUniformMatrix4fv(glGetUniformLocation(program, name), 1, GL_FALSE, f.data());
}

GLuint make_texture(GLint internal, ImageSize size, GLenum format, GLenum type) {
  GLuint t = 0;
  glGenTextures(1, &t);
  glBindTexture(GL_TEXTURE_2D, t);
  glTexImage2D(GL_TEXTURE_2D, 0, internal, size.width, size.height, 0, format, type, nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  return t;
}

// Uploads into `texture`, (re)allocating it when the size changed.
void upload(GLuint texture, ImageSize& held, ImageSize size, GLint internal, GLenum format,
            GLenum type, const void* data) {
  glBindTexture(GL_TEXTURE_2D, texture);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  if (held.width != size.width || held.height != size.height) {
    glTexImage2D(GL_TEXTURE_2D, 0, internal, size.width, size.height, 0, format, type, data);
    held = size;
  } else {
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, size.width, size.height, format, type, data);
  }
}

void draw_instances(GLuint program, const std::vector<GpuMesh>& meshes,
                    const std::vector<Instance>& instances, bool colour) {
  for (const Instance& instance : instances) {
    const GpuMesh& m = meshes[instance.mesh];
    set_matrix(program, "u_model_view", instance.T_camera_object.matrix());
    if (colour) {
      const Eigen::Vector3f c = instance.colour.cast<float>();
      glUniform3f(glGetUniformLocation(program, "u_colour"), c.x(), c.y(), c.z());
    }
    glBindVertexArray(m.vao);
    glDrawElements(GL_TRIANGLES, m.count, GL_UNSIGNED_INT, nullptr);
  }
}

}  // namespace

Result<std::unique_ptr<Compositor>> Compositor::create(const Intrinsics& intrinsics, ImageSize size,
                                                       ClipRange clip) {
  auto projection = gl_projection(intrinsics, size, clip);
  if (!projection) return tl::unexpected(projection.error());
  std::unique_ptr<Compositor> c(new Compositor);
  c->size_ = size;
  c->clip_ = clip;
  c->projection_ = *projection;
  c->gl_ = std::make_unique<Gl>();
  Gl& gl = *c->gl_;

  struct ProgramSource {
    GLuint* out;
    const char* name;
    const char* vertex;
    const char* fragment;
  };
  namespace s = shaders;
  for (const ProgramSource& p : {ProgramSource{&gl.lit, "lit", s::mesh_vert, s::lit_frag},
                                 ProgramSource{&gl.depth_only, "depth-only", s::mesh_vert, s::depth_only_frag},
                                 ProgramSource{&gl.background, "background", s::fullscreen_vert, s::background_frag},
                                 ProgramSource{&gl.depth_write, "depth-map", s::fullscreen_vert, s::depth_map_frag},
                                 ProgramSource{&gl.copy_depth, "copy-depth", s::fullscreen_vert, s::copy_depth_frag}}) {
    auto program = detail::link_program(p.name, p.vertex, p.fragment);
    if (!program) return tl::unexpected(program.error());
    *p.out = *program;
  }

  gl.colour = make_texture(GL_RGBA8, size, GL_RGBA, GL_UNSIGNED_BYTE);
  gl.depth = make_texture(GL_DEPTH_COMPONENT24, size, GL_DEPTH_COMPONENT, GL_UNSIGNED_INT);
  glGenFramebuffers(1, &gl.framebuffer);
  glBindFramebuffer(GL_FRAMEBUFFER, gl.framebuffer);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, gl.colour, 0);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, gl.depth, 0);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    return fail(Errc::device, "the RGBA8 + DEPTH24 framebuffer is not complete on this GPU");
  }
  gl.readback = make_texture(GL_R32F, size, GL_RED, GL_FLOAT);
  glGenFramebuffers(1, &gl.readback_framebuffer);
  glBindFramebuffer(GL_FRAMEBUFFER, gl.readback_framebuffer);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, gl.readback, 0);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    return fail(Errc::device, "R32F is not renderable here (EXT_color_buffer_float); depth cannot be read back");
  }
  glGenTextures(1, &gl.video);
  glGenTextures(1, &gl.depth_map);
  for (GLuint t : {gl.video, gl.depth_map}) {
    glBindTexture(GL_TEXTURE_2D, t);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  }
  glGenVertexArrays(1, &gl.empty_vao);
  if (glGetError() != GL_NO_ERROR) return fail(Errc::device, "GL error while creating the compositor");
  return c;
}

Compositor::~Compositor() {
  if (!gl_) return;
  Gl& gl = *gl_;
  for (GpuMesh& m : gl.meshes) {
    glDeleteVertexArrays(1, &m.vao);
    glDeleteBuffers(1, &m.vbo);
    glDeleteBuffers(1, &m.ibo);
  }
  for (GLuint p : {gl.lit, gl.depth_only, gl.background, gl.depth_write, gl.copy_depth}) glDeleteProgram(p);
  for (GLuint t : {gl.colour, gl.depth, gl.readback, gl.video, gl.depth_map}) glDeleteTextures(1, &t);
  for (GLuint f : {gl.framebuffer, gl.readback_framebuffer}) glDeleteFramebuffers(1, &f);
  glDeleteVertexArrays(1, &gl.empty_vao);
}

std::size_t Compositor::add_mesh(const Mesh& mesh) {
  GpuMesh m;
  std::vector<float> interleaved;
  interleaved.reserve(mesh.positions.size() * 6);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    for (int k = 0; k < 3; ++k) interleaved.push_back(mesh.positions[i][k]);
    for (int k = 0; k < 3; ++k) interleaved.push_back(i < mesh.normals.size() ? mesh.normals[i][k] : 0.f);
  }
  glGenVertexArrays(1, &m.vao);
  glBindVertexArray(m.vao);
  glGenBuffers(1, &m.vbo);
  glBindBuffer(GL_ARRAY_BUFFER, m.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(interleaved.size() * sizeof(float)),
               interleaved.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                        reinterpret_cast<const void*>(3 * sizeof(float)));
  glGenBuffers(1, &m.ibo);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.ibo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh.indices.size() * sizeof(std::uint32_t)),
               mesh.indices.data(), GL_STATIC_DRAW);
  glBindVertexArray(0);
  m.count = static_cast<GLsizei>(mesh.indices.size());
  gl_->meshes.push_back(m);
  return gl_->meshes.size() - 1;
}

Status Compositor::render(const Frame& frame) {
  Gl& gl = *gl_;
  for (const auto* list : {&frame.real, &frame.virtual_objects})
    for (const Instance& i : *list)
      if (i.mesh >= gl.meshes.size()) {
        return fail(Errc::invalid_argument, "frame names mesh " + std::to_string(i.mesh) + " of " +
                                                std::to_string(gl.meshes.size()));
      }
  if (frame.occlusion == Occlusion::depth) {
    if (frame.depth == nullptr) return fail(Errc::invalid_argument, "depth-based occlusion needs a depth map");
    if (frame.depth->z_m.size() != static_cast<std::size_t>(frame.depth->size.width) * frame.depth->size.height ||
        frame.depth->size.width <= 0) {
      return fail(Errc::invalid_argument, "the depth map's values do not match its size");
    }
  }
  if (frame.video != nullptr &&
      frame.video->rgb.size() != 3u * static_cast<std::size_t>(frame.video->size.width) * frame.video->size.height) {
    return fail(Errc::invalid_argument, "the video frame's bytes do not match its size");
  }

  glBindFramebuffer(GL_FRAMEBUFFER, gl.framebuffer);
  glViewport(0, 0, size_.width, size_.height);
  glDepthRangef(0.0f, 1.0f);
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glDepthMask(GL_TRUE);
  glClearColor(0.f, 0.f, 0.f, frame.mode == OutputMode::composite ? 1.f : 0.f);
  glClearDepthf(1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  const GLfloat viewport[2] = {static_cast<GLfloat>(size_.width), static_cast<GLfloat>(size_.height)};

  // 1. The camera image, behind everything (composite only: a keyer gets black).
  if (frame.mode == OutputMode::composite && frame.video != nullptr) {
    upload(gl.video, gl.video_size, frame.video->size, GL_RGB8, GL_RGB, GL_UNSIGNED_BYTE, frame.video->rgb.data());
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);
    glUseProgram(gl.background);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, gl.video);
    glUniform1i(glGetUniformLocation(gl.background, "u_video"), 0);
    glUniform2fv(glGetUniformLocation(gl.background, "u_viewport"), 1, viewport);
    glUniform1f(glGetUniformLocation(gl.background, "u_alpha"), 1.0f);
    glBindVertexArray(gl.empty_vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glDepthMask(GL_TRUE);
  }

  // 2. The real world into the depth buffer only.
  glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
  if (frame.occlusion == Occlusion::model && !frame.real.empty()) {
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glUseProgram(gl.depth_only);
    set_matrix(gl.depth_only, "u_projection", projection_);
    draw_instances(gl.depth_only, gl.meshes, frame.real, false);
  } else if (frame.occlusion == Occlusion::depth) {
    upload(gl.depth_map, gl.depth_map_size, frame.depth->size, GL_R32F, GL_RED, GL_FLOAT, frame.depth->z_m.data());
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_ALWAYS);
    glUseProgram(gl.depth_write);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, gl.depth_map);
    glUniform1i(glGetUniformLocation(gl.depth_write, "u_depth"), 0);
    glUniform2fv(glGetUniformLocation(gl.depth_write, "u_viewport"), 1, viewport);
    const Mat4& p = projection_;
    glUniform4f(glGetUniformLocation(gl.depth_write, "u_projection_zw"), static_cast<float>(p(2, 2)),
                static_cast<float>(p(2, 3)), static_cast<float>(p(3, 2)), static_cast<float>(p(3, 3)));
    glUniform1f(glGetUniformLocation(gl.depth_write, "u_bias_per_m"), static_cast<float>(frame.depth_bias_per_m));
    glBindVertexArray(gl.empty_vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
  }
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);

  // 3. The virtual objects, depth-tested against the real world.
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glUseProgram(gl.lit);
  set_matrix(gl.lit, "u_projection", projection_);
  glUniform1i(glGetUniformLocation(gl.lit, "u_unlit"), frame.unlit ? 1 : 0);
  draw_instances(gl.lit, gl.meshes, frame.virtual_objects, true);
  glBindVertexArray(0);
  if (const GLenum e = glGetError(); e != GL_NO_ERROR) {
    return fail(Errc::device, "GL error " + std::to_string(e) + " while rendering the frame");
  }
  return {};
}

std::vector<std::uint8_t> Compositor::read_rgba() {
  const auto w = static_cast<std::size_t>(size_.width), h = static_cast<std::size_t>(size_.height);
  std::vector<std::uint8_t> bottom_up(w * h * 4), out(w * h * 4);
  glBindFramebuffer(GL_FRAMEBUFFER, gl_->framebuffer);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, size_.width, size_.height, GL_RGBA, GL_UNSIGNED_BYTE, bottom_up.data());
  for (std::size_t row = 0; row < h; ++row)
    std::copy_n(&bottom_up[(h - 1 - row) * w * 4], w * 4, &out[row * w * 4]);
  return out;
}

std::vector<float> Compositor::read_camera_z() {
  Gl& gl = *gl_;
  glBindFramebuffer(GL_FRAMEBUFFER, gl.readback_framebuffer);
  glViewport(0, 0, size_.width, size_.height);
  glDisable(GL_DEPTH_TEST);
  glUseProgram(gl.copy_depth);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, gl.depth);
  glUniform1i(glGetUniformLocation(gl.copy_depth, "u_depth_buffer"), 0);
  glBindVertexArray(gl.empty_vao);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  const auto w = static_cast<std::size_t>(size_.width), h = static_cast<std::size_t>(size_.height);
  std::vector<float> rgba(w * h * 4);  // RGBA/FLOAT: the read every GLES 3 must accept
  glReadPixels(0, 0, size_.width, size_.height, GL_RGBA, GL_FLOAT, rgba.data());
  std::vector<float> window(w * h), out(w * h);
  for (std::size_t row = 0; row < h; ++row)
    for (std::size_t col = 0; col < w; ++col) window[row * w + col] = rgba[((h - 1 - row) * w + col) * 4];
  window_depths_to_depth_map(window, clip_, out);  // sizes match by construction
  return out;
}

}  // namespace arkiosk::render

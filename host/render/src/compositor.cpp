#include "arkiosk/render/compositor.hpp"

#include <GLES3/gl3.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include "arkiosk/core/depth.hpp"
#include "arkiosk_render_shaders.hpp"
#include "gl_program.hpp"
#include "gl_util.hpp"
#include "video_textures.hpp"

namespace arkiosk::render {

using detail::set_matrix;
using detail::set_vec3;

struct GpuMesh {
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLsizei count = 0;
  GLuint edge_vao = 0, edge_ibo = 0;  // feature edges, over the same vertices
  GLsizei edge_count = 0;
  GLuint bounds_vao = 0, bounds_vbo = 0, bounds_ibo = 0;  // the 12 edges of the bounds
  Eigen::AlignedBox3f bounds;
  bool closed = false;
};

struct Compositor::Gl {
  GLuint framebuffer = 0, colour = 0, depth = 0;  // the frame; depth is a texture to read back
  GLuint colour_only_framebuffer = 0;              // the frame's colour alone: draws that sample depth
  GLuint readback_framebuffer = 0, readback = 0;   // R32F copy of the depth buffer
  GLuint real_z_framebuffer = 0, real_z = 0, real_z_depth = 0;  // soft edges, model-based
  GLuint depth_map = 0;
  ImageSize depth_map_size;
  std::unique_ptr<detail::VideoTextures> video;
  std::array<GLuint, 4> lit{};  // [2 * soft + textured]
  GLuint depth_only = 0, background_external = 0, depth_write = 0, copy_depth = 0,
         real_z_program = 0, flat = 0, depth_view = 0;
  std::array<GLuint, 4> background{};  // one per PixelFormat
  GLuint empty_vao = 0;
  std::vector<GpuMesh> meshes;

  std::vector<GLuint*> programs() {
    return {&lit[0], &lit[1], &lit[2], &lit[3], &depth_only, &background[0], &background[1], &background[2], &background[3], &background_external, &depth_write, &copy_depth, &real_z_program, &flat,
            &depth_view};
  }
};

namespace {

struct Rect {
  int x = 0, y = 0, width = 0, height = 0;  // GL window coordinates
  bool empty() const { return width <= 0 || height <= 0; }
};

void draw_fullscreen(GLuint vao) {
  glBindVertexArray(vao);
  glDrawArrays(GL_TRIANGLES, 0, 3);
}

// Back faces of a closed mesh are never visible from outside it: culling them halves the
// triangles a software rasteriser sets up. From inside (a room around the camera) its
// inner faces are what shows, so then nothing is culled.
bool cull(const GpuMesh& m, const Transform& T_camera_object, double near_m) {
  if (!m.closed) return false;
  const Eigen::Vector3f eye = T_camera_object.inverse().translation().cast<float>();
  const float margin = static_cast<float>(near_m);
  const Eigen::AlignedBox3f around(m.bounds.min().array() - margin, m.bounds.max().array() + margin);
  return !around.contains(eye);
}

void draw_instances(GLuint program, const std::vector<GpuMesh>& meshes, const std::vector<Instance>& instances,
                    bool colour, double near_m) {
  for (const Instance& instance : instances) {
    const GpuMesh& m = meshes[instance.mesh];
    set_matrix(program, "u_model_view", instance.T_camera_object.matrix());
    if (colour) {
      set_vec3(program, "u_colour", instance.colour);
      glUniform1i(glGetUniformLocation(program, "u_material"), static_cast<GLint>(instance.material));
    }
    if (cull(m, instance.T_camera_object, near_m)) {
      glEnable(GL_CULL_FACE);
      glCullFace(GL_BACK);
    } else {
      glDisable(GL_CULL_FACE);
    }
    glBindVertexArray(m.vao);
    glDrawElements(GL_TRIANGLES, m.count, GL_UNSIGNED_INT, nullptr);
  }
  glDisable(GL_CULL_FACE);
}

// The window rectangle that holds every virtual object: the union of their projected
// bounding boxes (a box in front of the eye projects inside its corners' hull), grown by
// `margin` pixels. The whole frame if a box reaches behind the near plane.
Rect virtual_footprint(const Mat4& projection, ImageSize size, ClipRange clip, const std::vector<GpuMesh>& meshes,
                       const std::vector<Instance>& instances, int margin) {
  const Rect whole{0, 0, size.width, size.height};
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const Instance& instance : instances) {
    const Eigen::AlignedBox3f& b = meshes[instance.mesh].bounds;
    if (b.isEmpty()) continue;
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3 p = instance.T_camera_object *
                     b.corner(static_cast<Eigen::AlignedBox3f::CornerType>(corner)).cast<double>();
      if (p.z() <= clip.near_m) return whole;
      const auto w = clip_to_window(projection, p, size);
      if (!w) return whole;
      x0 = std::min(x0, w->x());
      y0 = std::min(y0, w->y());
      x1 = std::max(x1, w->x());
      y1 = std::max(y1, w->y());
    }
  }
  if (x1 < x0) return {};
  // Clamped as doubles first: a corner just in front of the near plane projects far out.
  const auto px = [&](double x, int limit) { return static_cast<int>(std::clamp(x, 0.0, static_cast<double>(limit))); };
  const int left = px(std::floor(x0) - margin, size.width), right = px(std::ceil(x1) + margin, size.width);
  const int bottom = px(std::floor(y0) - margin, size.height), top = px(std::ceil(y1) + margin, size.height);
  return {left, bottom, right - left, top - bottom};
}

Status check_frame(const Frame& frame, std::size_t meshes) {
  for (const auto* list : {&frame.real, &frame.virtual_objects})
    for (const Instance& i : *list)
      if (i.mesh >= meshes) {
        return fail(Errc::invalid_argument,
                    "frame names mesh " + std::to_string(i.mesh) + " of " + std::to_string(meshes));
      }
  if (frame.occlusion == Occlusion::depth) {
    if (frame.depth == nullptr) return fail(Errc::invalid_argument, "depth-based occlusion needs a depth map");
    if (frame.depth->z_m.size() != static_cast<std::size_t>(frame.depth->size.width) * frame.depth->size.height ||
        frame.depth->size.width <= 0 || frame.depth->size.height <= 0) {
      return fail(Errc::invalid_argument, "the depth map's values do not match its size");
    }
  }
  if (frame.video) return check_video_frame(*frame.video);
  return {};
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
  for (const ProgramSource& p : {ProgramSource{&gl.depth_only, "depth-only", s::mesh_vert, s::depth_only_frag},
                                 ProgramSource{&gl.depth_write, "depth-map", s::fullscreen_vert, s::depth_map_frag},
                                 ProgramSource{&gl.copy_depth, "copy-depth", s::fullscreen_vert, s::copy_depth_frag},
                                 ProgramSource{&gl.real_z_program, "real-z", s::mesh_vert, s::real_z_frag},
                                 ProgramSource{&gl.flat, "flat", s::mesh_vert, s::flat_frag},
                                 ProgramSource{&gl.depth_view, "depth-view", s::fullscreen_vert, s::depth_view_frag}}) {
    auto program = detail::link_program(p.name, p.vertex, p.fragment);
    if (!program) return tl::unexpected(program.error());
    *p.out = *program;
  }
  // The background per camera layout, and the virtual objects with and without soft edges.
  for (int format = 0; format < 4; ++format) {
    auto program = detail::link_variant("background", s::fullscreen_vert, s::background_frag, {{"ARKIOSK_FORMAT", format}});
    if (!program) return tl::unexpected(program.error());
    gl.background[static_cast<std::size_t>(format)] = *program;
  }
  for (int soft = 0; soft < 2; ++soft)
    for (int textured = 0; textured < 2; ++textured) {
      auto program = detail::link_variant("lit", s::mesh_vert, s::lit_frag,
                                          {{"ARKIOSK_SOFT", soft}, {"ARKIOSK_TEXTURED", textured}});
      if (!program) return tl::unexpected(program.error());
      gl.lit[static_cast<std::size_t>(2 * soft + textured)] = *program;
    }
  gl.video = std::make_unique<detail::VideoTextures>();
  if (gl.video->dmabuf_import()) {
    // Only a driver with external images compiles this shader.
    auto program = detail::link_program("background-external", s::fullscreen_vert, s::background_external_frag);
    if (!program) return tl::unexpected(program.error());
    gl.background_external = *program;
  }

  auto complete = [](const char* what) -> Status {
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE) return {};
    return fail(Errc::device, std::string(what) + " is not complete on this GPU");
  };
  using detail::make_texture;
  gl.colour = make_texture(GL_RGBA8, size, GL_RGBA, GL_UNSIGNED_BYTE);
  gl.depth = make_texture(GL_DEPTH_COMPONENT24, size, GL_DEPTH_COMPONENT, GL_UNSIGNED_INT);
  glGenFramebuffers(1, &gl.framebuffer);
  glBindFramebuffer(GL_FRAMEBUFFER, gl.framebuffer);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, gl.colour, 0);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, gl.depth, 0);
  if (auto ok = complete("the RGBA8 + DEPTH24 framebuffer"); !ok) return tl::unexpected(ok.error());
  glGenFramebuffers(1, &gl.colour_only_framebuffer);
  glBindFramebuffer(GL_FRAMEBUFFER, gl.colour_only_framebuffer);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, gl.colour, 0);
  if (auto ok = complete("the RGBA8 framebuffer"); !ok) return tl::unexpected(ok.error());
  gl.readback = make_texture(GL_R32F, size, GL_RED, GL_FLOAT);
  glGenFramebuffers(1, &gl.readback_framebuffer);
  glBindFramebuffer(GL_FRAMEBUFFER, gl.readback_framebuffer);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, gl.readback, 0);
  if (auto ok = complete("R32F (EXT_color_buffer_float) for the depth read-back"); !ok) {
    return tl::unexpected(ok.error());
  }
  gl.real_z = make_texture(GL_R32F, size, GL_RED, GL_FLOAT);
  glGenRenderbuffers(1, &gl.real_z_depth);
  glBindRenderbuffer(GL_RENDERBUFFER, gl.real_z_depth);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, size.width, size.height);
  glGenFramebuffers(1, &gl.real_z_framebuffer);
  glBindFramebuffer(GL_FRAMEBUFFER, gl.real_z_framebuffer);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, gl.real_z, 0);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, gl.real_z_depth);
  if (auto ok = complete("the R32F + DEPTH24 real-Z framebuffer"); !ok) return tl::unexpected(ok.error());
  glGenTextures(1, &gl.depth_map);
  glBindTexture(GL_TEXTURE_2D, gl.depth_map);
  detail::set_nearest_clamp(GL_TEXTURE_2D);
  glGenVertexArrays(1, &gl.empty_vao);
  if (glGetError() != GL_NO_ERROR) return fail(Errc::device, "GL error while creating the compositor");
  return c;
}

Compositor::~Compositor() {
  if (!gl_) return;
  Gl& gl = *gl_;
  for (GpuMesh& m : gl.meshes) {
    for (GLuint vao : {m.vao, m.edge_vao, m.bounds_vao}) glDeleteVertexArrays(1, &vao);
    for (GLuint b : {m.vbo, m.ibo, m.edge_ibo, m.bounds_vbo, m.bounds_ibo}) glDeleteBuffers(1, &b);
  }
  for (GLuint* p : gl.programs()) glDeleteProgram(*p);
  gl.video.reset();
  for (GLuint t : {gl.colour, gl.depth, gl.readback, gl.real_z, gl.depth_map}) glDeleteTextures(1, &t);
  glDeleteRenderbuffers(1, &gl.real_z_depth);
  for (GLuint f : {gl.framebuffer, gl.colour_only_framebuffer, gl.readback_framebuffer, gl.real_z_framebuffer})
    glDeleteFramebuffers(1, &f);
  glDeleteVertexArrays(1, &gl.empty_vao);
}

namespace {

GLuint element_buffer(const std::vector<std::uint32_t>& indices) {
  GLuint b = 0;
  glGenBuffers(1, &b);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, b);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(indices.size() * sizeof(std::uint32_t)),
               indices.data(), GL_STATIC_DRAW);
  return b;
}

// A VAO over `vbo` (position, normal interleaved; or positions alone) and `ibo`.
GLuint vertex_array(GLuint vbo, GLuint ibo, bool with_normals) {
  GLuint vao = 0;
  glGenVertexArrays(1, &vao);
  glBindVertexArray(vao);
  glBindBuffer(GL_ARRAY_BUFFER, vbo);
  const GLsizei stride = (with_normals ? 6 : 3) * sizeof(float);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, nullptr);
  if (with_normals) {
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(3 * sizeof(float)));
  }
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
  glBindVertexArray(0);
  return vao;
}

}  // namespace

std::size_t Compositor::add_mesh(const Mesh& mesh) {
  GpuMesh m;
  std::vector<float> interleaved;
  interleaved.reserve(mesh.positions.size() * 6);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    for (int k = 0; k < 3; ++k) interleaved.push_back(mesh.positions[i][k]);
    // A mesh without normals is lit as facing the camera rather than as NaN.
    const Eigen::Vector3f n = i < mesh.normals.size() && mesh.normals[i].norm() > 0 ? mesh.normals[i]
                                                                                     : Eigen::Vector3f::UnitZ();
    for (int k = 0; k < 3; ++k) interleaved.push_back(n[k]);
  }
  glBindVertexArray(0);
  glGenBuffers(1, &m.vbo);
  glBindBuffer(GL_ARRAY_BUFFER, m.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(interleaved.size() * sizeof(float)), interleaved.data(),
               GL_STATIC_DRAW);
  m.ibo = element_buffer(mesh.indices);
  m.vao = vertex_array(m.vbo, m.ibo, true);
  m.count = static_cast<GLsizei>(mesh.indices.size());
  m.closed = mesh.closed;

  const std::vector<std::uint32_t> edges = feature_edges(mesh);
  m.edge_ibo = element_buffer(edges);
  m.edge_vao = vertex_array(m.vbo, m.edge_ibo, true);
  m.edge_count = static_cast<GLsizei>(edges.size());

  m.bounds = bounds(mesh);
  std::vector<float> corners;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3f p = m.bounds.isEmpty() ? Eigen::Vector3f::Zero()
                                                 : m.bounds.corner(static_cast<Eigen::AlignedBox3f::CornerType>(c));
    corners.insert(corners.end(), {p.x(), p.y(), p.z()});
  }
  // Eigen numbers corners by bits (x = 1, y = 2, z = 4): an edge joins corners one bit apart.
  std::vector<std::uint32_t> box_edges;
  for (std::uint32_t c = 0; c < 8; ++c)
    for (std::uint32_t bit : {1u, 2u, 4u})
      if ((c & bit) == 0) box_edges.insert(box_edges.end(), {c, c | bit});
  glBindVertexArray(0);
  glGenBuffers(1, &m.bounds_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, m.bounds_vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(corners.size() * sizeof(float)), corners.data(),
               GL_STATIC_DRAW);
  m.bounds_ibo = element_buffer(box_edges);
  m.bounds_vao = vertex_array(m.bounds_vbo, m.bounds_ibo, false);
  gl_->meshes.push_back(m);
  return gl_->meshes.size() - 1;
}

bool Compositor::dmabuf_import() const { return gl_->video->dmabuf_import(); }
const VideoPathStats& Compositor::video_path() const { return gl_->video->stats(); }
void Compositor::forget_dmabufs() { gl_->video->forget_dmabufs(); }
unsigned Compositor::framebuffer() const { return gl_->framebuffer; }

Status Compositor::render(const Frame& frame) {
  Gl& gl = *gl_;
  if (auto ok = check_frame(frame, gl.meshes.size()); !ok) return ok;
  const bool depth_view = frame.mode == OutputMode::depth_view;
  const bool soft = frame.edges == OcclusionEdge::soft && !depth_view && frame.occlusion != Occlusion::none;
  const bool composite = frame.mode == OutputMode::composite;
  if (composite && frame.video) {
    if (auto ok = gl.video->update(*frame.video); !ok) return ok;
  }

  while (glGetError() != GL_NO_ERROR) {
  }  // what earlier code left is not this frame's error
  // Every state the passes rely on, set here: the context is shared with overlays.
  glBindFramebuffer(GL_FRAMEBUFFER, gl.framebuffer);
  glViewport(0, 0, size_.width, size_.height);
  glDepthRangef(0.0f, 1.0f);
  glFrontFace(GL_CCW);
  glBlendEquation(GL_FUNC_ADD);
  for (GLenum off : {GL_STENCIL_TEST, GL_POLYGON_OFFSET_FILL, GL_SAMPLE_ALPHA_TO_COVERAGE, GL_SAMPLE_COVERAGE,
                     GL_DITHER, GL_RASTERIZER_DISCARD})
    glDisable(off);
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);
  glDisable(GL_SCISSOR_TEST);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glDepthMask(GL_TRUE);
  glClearColor(0.f, 0.f, 0.f, composite ? 1.f : 0.f);
  glClearDepthf(1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  const GLfloat viewport[2] = {static_cast<GLfloat>(size_.width), static_cast<GLfloat>(size_.height)};

  // 1. The camera image, behind everything (composite only: a keyer gets black).
  if (composite && frame.video) {
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);
    const VideoFrame& v = *frame.video;
    const GLuint program =
        gl.video->external() ? gl.background_external : gl.background[static_cast<std::size_t>(v.format)];
    glUseProgram(program);
    gl.video->bind();
    if (gl.video->external()) {
      glUniform1i(glGetUniformLocation(program, "u_video"), 0);
      glUniform2fv(glGetUniformLocation(program, "u_viewport"), 1, viewport);
    } else {
      for (int i = 0; i < 3; ++i)
        glUniform1i(glGetUniformLocation(program, ("u_plane" + std::to_string(i)).c_str()), i);
      const YuvToRgb m = yuv_to_rgb(v.matrix, v.range);
      glUniformMatrix3fv(glGetUniformLocation(program, "u_yuv_matrix"), 1, GL_TRUE, m.matrix.data());
      glUniform3fv(glGetUniformLocation(program, "u_yuv_offset"), 1, m.offset.data());
      glUniform2f(glGetUniformLocation(program, "u_scale"), static_cast<float>(v.size.width) / viewport[0],
                  static_cast<float>(v.size.height) / viewport[1]);
      glUniform1f(glGetUniformLocation(program, "u_top"), viewport[1]);
    }
    glUniform1f(glGetUniformLocation(program, "u_alpha"), 1.0f);
    draw_fullscreen(gl.empty_vao);
    glDepthMask(GL_TRUE);
  }

  // 2. The real world: into the depth buffer (hard edges), or as camera Z in a texture
  // the virtual objects sample (soft edges). Only where a virtual object may be drawn.
  const int margin = 2 + static_cast<int>(std::ceil(frame.soft.radius_px));
  const Rect region = depth_view || frame.real_depth_everywhere
                          ? Rect{0, 0, size_.width, size_.height}
                          : virtual_footprint(projection_, size_, clip_, gl.meshes, frame.virtual_objects, margin);
  const bool model = frame.occlusion == Occlusion::model && !frame.real.empty() && !region.empty();
  const bool depth = frame.occlusion == Occlusion::depth && !region.empty();
  if (depth) {
    // Only the texels under the region travel: the map's rows run down, the window's up.
    const ImageSize d = frame.depth->size;
    const double sx = static_cast<double>(d.width) / size_.width, sy = static_cast<double>(d.height) / size_.height;
    const int x0 = std::max(0, static_cast<int>(std::floor(region.x * sx)) - 1);
    const int x1 = std::min(d.width, static_cast<int>(std::ceil((region.x + region.width) * sx)) + 1);
    const int y0 = std::max(0, static_cast<int>(std::floor((size_.height - region.y - region.height) * sy)) - 1);
    const int y1 = std::min(d.height, static_cast<int>(std::ceil((size_.height - region.y) * sy)) + 1);
    detail::upload_region(gl.depth_map, gl.depth_map_size, d, x0, y0, x1, y1, GL_R32F, GL_RED, GL_FLOAT,
                          frame.depth->z_m.data());
  }
  glEnable(GL_SCISSOR_TEST);
  glScissor(region.x, region.y, region.width, region.height);
  if (model && soft) {
    glBindFramebuffer(GL_FRAMEBUFFER, gl.real_z_framebuffer);
    glClearColor(0.f, 0.f, 0.f, 0.f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glUseProgram(gl.real_z_program);
    set_matrix(gl.real_z_program, "u_projection", projection_);
    draw_instances(gl.real_z_program, gl.meshes, frame.real, false, clip_.near_m);
    glBindFramebuffer(GL_FRAMEBUFFER, gl.framebuffer);
  } else if (model) {
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glUseProgram(gl.depth_only);
    set_matrix(gl.depth_only, "u_projection", projection_);
    draw_instances(gl.depth_only, gl.meshes, frame.real, false, clip_.near_m);
  } else if (depth && !soft) {
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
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
    draw_fullscreen(gl.empty_vao);
  }
  glDisable(GL_SCISSOR_TEST);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);

  // 3. The virtual objects, depth-tested against the real world (hard) or blended over
  // the ramp (soft; premultiplied, so one blend serves composite and both keys).
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  const bool blend = soft && (model || depth);
  const bool textured = std::any_of(frame.virtual_objects.begin(), frame.virtual_objects.end(),
                                    [](const Instance& i) { return i.material != Material::plain; });
  const GLuint lit = gl.lit[(blend ? 2 : 0) + (textured ? 1 : 0)];
  glUseProgram(lit);
  set_matrix(lit, "u_projection", projection_);
  glUniform1i(glGetUniformLocation(lit, "u_unlit"), frame.unlit ? 1 : 0);
  if (blend) {
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, model ? gl.real_z : gl.depth_map);
    glUniform1i(glGetUniformLocation(lit, "u_real_z"), 0);
    glUniform1i(glGetUniformLocation(lit, "u_real_z_bottom_up"), model ? 1 : 0);
    glUniform2fv(glGetUniformLocation(lit, "u_viewport"), 1, viewport);
    glUniform1f(glGetUniformLocation(lit, "u_real_scale"),
                static_cast<float>(1.0 + (depth ? frame.depth_bias_per_m : 0.0)));
    glUniform1f(glGetUniformLocation(lit, "u_ramp_fraction"), static_cast<float>(frame.soft.ramp_fraction));
    glUniform1f(glGetUniformLocation(lit, "u_min_ramp_m"), static_cast<float>(frame.soft.min_ramp_m));
    glUniform1f(glGetUniformLocation(lit, "u_radius_px"), static_cast<float>(frame.soft.radius_px));
  }
  draw_instances(lit, gl.meshes, frame.virtual_objects, true, clip_.near_m);
  glDisable(GL_BLEND);

  if (depth_view) {
    // 4a. Debug: the depth buffer as grey. Sampling the depth texture while it is
    // attached would be a feedback loop, so this draws into the colour alone.
    glBindFramebuffer(GL_FRAMEBUFFER, gl.colour_only_framebuffer);
    glDisable(GL_DEPTH_TEST);
    glUseProgram(gl.depth_view);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, gl.depth);
    glUniform1i(glGetUniformLocation(gl.depth_view, "u_depth_buffer"), 0);
    glUniform2f(glGetUniformLocation(gl.depth_view, "u_clip"), static_cast<float>(clip_.near_m),
                static_cast<float>(clip_.far_m));
    glUniform1f(glGetUniformLocation(gl.depth_view, "u_far_view"), static_cast<float>(frame.depth_view_far_m));
    draw_fullscreen(gl.empty_vao);
  } else {
    // 4b. Overlays on top of everything: real models' wireframes, virtual bounds.
    glDisable(GL_DEPTH_TEST);
    glUseProgram(gl.flat);
    set_matrix(gl.flat, "u_projection", projection_);
    if (frame.wireframe_real) {
      set_vec3(gl.flat, "u_colour", frame.wireframe_colour);
      for (const Instance& i : frame.real) {
        const GpuMesh& m = gl.meshes[i.mesh];
        set_matrix(gl.flat, "u_model_view", i.T_camera_object.matrix());
        glBindVertexArray(m.edge_vao);
        glDrawElements(GL_LINES, m.edge_count, GL_UNSIGNED_INT, nullptr);
      }
    }
    set_vec3(gl.flat, "u_colour", frame.bounds_colour);
    for (const Instance& i : frame.virtual_objects) {
      if (!i.show_bounds) continue;
      set_matrix(gl.flat, "u_model_view", i.T_camera_object.matrix());
      glBindVertexArray(gl.meshes[i.mesh].bounds_vao);
      glDrawElements(GL_LINES, 24, GL_UNSIGNED_INT, nullptr);
    }
  }
  glBindVertexArray(0);
  glBindFramebuffer(GL_FRAMEBUFFER, gl.framebuffer);
  if (const GLenum e = glGetError(); e != GL_NO_ERROR) {
    char code[16];
    std::snprintf(code, sizeof code, "0x%04x", e);
    return fail(Errc::device, std::string("GL error ") + code + " while rendering the frame");
  }
  return {};
}

void Compositor::finish() { glFinish(); }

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
  draw_fullscreen(gl.empty_vao);
  const auto w = static_cast<std::size_t>(size_.width), h = static_cast<std::size_t>(size_.height);
  std::vector<float> rgba(w * h * 4);  // RGBA/FLOAT: the read every GLES 3 must accept
  glReadPixels(0, 0, size_.width, size_.height, GL_RGBA, GL_FLOAT, rgba.data());
  std::vector<float> window(w * h), out(w * h);
  for (std::size_t row = 0; row < h; ++row)
    for (std::size_t col = 0; col < w; ++col) window[row * w + col] = rgba[((h - 1 - row) * w + col) * 4];
  window_depths_to_depth_map(window, clip_, out);  // sizes match by construction
  glBindVertexArray(0);
  glBindFramebuffer(GL_FRAMEBUFFER, gl.framebuffer);
  return out;
}

}  // namespace arkiosk::render

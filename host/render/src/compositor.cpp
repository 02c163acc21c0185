#include "arkiosk/render/compositor.hpp"

#include <GLES3/gl3.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "arkiosk/core/depth.hpp"
#include "arkiosk_render_shaders.hpp"
#include "gl_program.hpp"
#include "compositor_gl.hpp"
#include "gl_util.hpp"
#include "shadow_pass.hpp"
#include "video_textures.hpp"

namespace arkiosk::render {

using detail::set_matrix;
using detail::set_vec3;

namespace {

// Each instance's mesh is one the compositor has; `what` begins the error ("frame names mesh").
Status check_meshes(const std::vector<Instance>& instances, std::size_t meshes, const char* what) {
  for (const Instance& i : instances)
    if (i.mesh >= meshes) {
      return fail(Errc::invalid_argument,
                  std::string(what) + " " + std::to_string(i.mesh) + " of " + std::to_string(meshes));
    }
  return {};
}

Status check_frame(const Frame& frame, std::size_t meshes) {
  for (const auto* list : {&frame.real, &frame.virtual_objects})
    if (auto ok = check_meshes(*list, meshes, "frame names mesh"); !ok) return ok;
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

  // The programs, linked by the first frame that draws with each (gl_program.hpp).
  namespace s = shaders;
  using detail::LazyProgram;
  gl.depth_only = LazyProgram("depth-only", s::mesh_vert, s::depth_only_frag);
  gl.depth_write = LazyProgram("depth-map", s::fullscreen_vert, s::depth_map_frag);
  gl.copy_depth = LazyProgram("copy-depth", s::fullscreen_vert, s::copy_depth_frag);
  gl.real_z_program = LazyProgram("real-z", s::mesh_vert, s::real_z_frag);
  gl.flat = LazyProgram("flat", s::mesh_vert, s::flat_frag);
  gl.depth_view = LazyProgram("depth-view", s::fullscreen_vert, s::depth_view_frag);
  gl.shadow_map_program = LazyProgram("shadow-map", s::shadow_map_vert, s::shadow_map_frag);
  gl.shadow_apply = LazyProgram("shadow-apply", s::window_polygon_vert, s::shadow_apply_frag);
  // The background per camera layout, and the virtual objects with and without soft edges.
  for (int format = 0; format < 4; ++format)
    gl.background[static_cast<std::size_t>(format)] =
        LazyProgram("background", s::fullscreen_vert, s::background_frag, {{"ARKIOSK_FORMAT", format}});
  for (int soft = 0; soft < 2; ++soft)
    for (int textured = 0; textured < 2; ++textured)
      gl.lit[static_cast<std::size_t>(2 * soft + textured)] =
          LazyProgram("lit", s::mesh_vert, s::lit_frag, {{"ARKIOSK_SOFT", soft}, {"ARKIOSK_TEXTURED", textured}});
  for (int soft = 0; soft < 2; ++soft)
    gl.pbr[static_cast<std::size_t>(soft)] = LazyProgram("pbr", s::pbr_vert, s::pbr_frag, {{"ARKIOSK_SOFT", soft}});
  // The shadows' receivers: the models' depth buffer, the models' real_z, the depth map.
  for (int receiver = 0; receiver < 3; ++receiver)
    gl.shadow_receive[static_cast<std::size_t>(receiver)] =
        LazyProgram("shadow-receive", s::window_polygon_vert, s::shadow_receive_frag,
                    {{"ARKIOSK_FROM_DEPTH_BUFFER", receiver == 0 ? 1 : 0}, {"ARKIOSK_REAL_MODELS", receiver < 2 ? 1 : 0}});
  gl.video = std::make_unique<detail::VideoTextures>();
  // Only a driver with external images draws (and so compiles) this one.
  gl.background_external = LazyProgram("background-external", s::fullscreen_vert, s::background_external_frag);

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
  if (auto ok = detail::make_shadow_target(gl, 512, size); !ok) return tl::unexpected(ok.error());
  gl.intrinsics = intrinsics;
  glGenVertexArrays(1, &gl.empty_vao);
  if (glGetError() != GL_NO_ERROR) return fail(Errc::device, "GL error while creating the compositor");
  return c;
}

Compositor::~Compositor() {
  if (!gl_) return;
  Gl& gl = *gl_;
  // A worker stops after the level it is on; its future waits for it.
  for (Gl::Refinement& r : gl.refinements) r.stop->store(true);
  gl.refinements.clear();
  for (GpuMesh& m : gl.meshes) {
    for (GLuint vao : {m.vao, m.edge_vao, m.bounds_vao}) glDeleteVertexArrays(1, &vao);
    for (GLuint b : {m.vbo, m.ibo, m.edge_ibo, m.bounds_vbo, m.bounds_ibo}) glDeleteBuffers(1, &b);
    if (m.look) detail::destroy(*m.look);
  }
  detail::destroy(gl.environment);
  for (detail::LazyProgram* p : gl.programs()) p->destroy();
  gl.video.reset();
  for (GLuint t : {gl.colour, gl.depth, gl.readback, gl.real_z, gl.depth_map, gl.shadow_map, gl.shadow_real_map,
                   gl.shadow_mask})
    glDeleteTextures(1, &t);
  glDeleteRenderbuffers(1, &gl.real_z_depth);
  for (GLuint f : {gl.framebuffer, gl.colour_only_framebuffer, gl.readback_framebuffer, gl.real_z_framebuffer,
                   gl.shadow_framebuffer, gl.shadow_real_framebuffer, gl.shadow_mask_framebuffer})
    glDeleteFramebuffers(1, &f);
  for (GLuint vao : {gl.empty_vao, gl.outline_vao}) glDeleteVertexArrays(1, &vao);
  glDeleteBuffers(1, &gl.outline_vbo);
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

std::size_t Compositor::add_mesh(const Mesh& mesh, const PbrLook* look) {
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
  // A large look's levels of detail follow the mesh's own indices in one buffer.
  // A look that does not fit the mesh (a part past its indices, a material it lacks) is
  // not drawn from: the mesh is then lit as any other.
  const bool with_look =
      look && !look->empty() && look->uv.size() == mesh.positions.size() &&
      std::all_of(look->parts.begin(), look->parts.end(), [&](const PbrPart& p) {
        return std::size_t{p.first_index} + p.index_count <= mesh.indices.size() && p.material >= 0 &&
               static_cast<std::size_t>(p.material) < look->materials.size();
      });
  std::vector<std::uint32_t> indices;
  std::vector<detail::LodLevel> levels;
  if (with_look) {
    indices = mesh.indices;
    levels = detail::build_lods(mesh, look->parts, indices);
    if (detail::fast_build_is_sloppy(look->parts)) {
      auto stop = std::make_shared<std::atomic<bool>>(false);
      // The worker has its own copy of the mesh: the caller's may be gone before it ends.
      gl_->refinements.push_back({gl_->meshes.size(), stop,
                                  std::async(std::launch::async, [mesh, parts = look->parts, stop] {
                                    Gl::Refined r;
                                    r.indices = mesh.indices;
                                    r.levels = detail::build_lods(mesh, parts, r.indices,
                                                                  detail::LodBuild::keep_topology, stop.get());
                                    r.complete = !stop->load();
                                    return r;
                                  })});
    }
  }
  m.ibo = element_buffer(with_look ? indices : mesh.indices);
  m.vao = vertex_array(m.vbo, m.ibo, true);
  m.count = static_cast<GLsizei>(mesh.indices.size());
  m.closed = mesh.closed;
  if (with_look) m.look = detail::upload_look(m.vao, *look, std::move(levels));

  // The wireframe is the registered real models' (Fig. 4.1); a look is a virtual
  // object's, which never shows one, and a large model's edges take long to find.
  const std::vector<std::uint32_t> edges = with_look ? std::vector<std::uint32_t>{} : feature_edges(mesh);
  m.edge_ibo = element_buffer(edges);
  m.edge_vao = vertex_array(m.vbo, m.edge_ibo, true);
  m.edge_count = static_cast<GLsizei>(edges.size());

  m.bounds = bounds(mesh);
  const Eigen::Vector3f centre = m.bounds.center();
  for (const Eigen::Vector3f& v : mesh.positions) m.reach = std::max(m.reach, (v - centre).norm());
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

Status Compositor::Gl::programs_linked() {
  for (detail::LazyProgram* p : programs())
    if (p->error()) return tl::unexpected(*p->error());
  return {};
}

void Compositor::Gl::adopt_refined(bool wait) {
  for (auto r = refinements.begin(); r != refinements.end();) {
    if (!wait && r->result.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
      ++r;
      continue;
    }
    Refined done = r->result.get();
    GpuMesh& m = meshes[r->mesh];
    if (m.look && done.complete) {
      glBindVertexArray(0);
      glBindBuffer(GL_ARRAY_BUFFER, 0);
      glBindBuffer(GL_COPY_WRITE_BUFFER, m.ibo);  // not the element binding: that is a VAO's
      glBufferData(GL_COPY_WRITE_BUFFER, static_cast<GLsizeiptr>(done.indices.size() * sizeof(std::uint32_t)),
                   done.indices.data(), GL_STATIC_DRAW);
      glBindBuffer(GL_COPY_WRITE_BUFFER, 0);
      m.look->levels = std::move(done.levels);
    }
    r = refinements.erase(r);
  }
}

bool Compositor::levels_pending() const { return !gl_->refinements.empty(); }
void Compositor::finish_levels() { gl_->adopt_refined(true); }

std::vector<Compositor::LevelOfDetail> Compositor::levels_of_detail(std::size_t mesh) const {
  if (mesh >= gl_->meshes.size()) return {};
  const GpuMesh& m = gl_->meshes[mesh];
  if (!m.look) return {{static_cast<std::size_t>(m.count) / 3, 0.0}};
  std::vector<LevelOfDetail> out;
  for (const detail::LodLevel& l : m.look->levels) out.push_back({l.triangles, l.error_m});
  return out;
}

bool Compositor::dmabuf_import() const { return gl_->video->dmabuf_import(); }
const VideoPathStats& Compositor::video_path() const { return gl_->video->stats(); }
void Compositor::forget_dmabufs() { gl_->video->forget_dmabufs(); }
unsigned Compositor::framebuffer() const { return gl_->framebuffer; }

namespace {

// After a draw: the first program that did not link, or the GL error it left.
Status drawn(Compositor::Gl& gl, const char* what) {
  if (auto linked = gl.programs_linked(); !linked) return linked;
  if (const GLenum e = glGetError(); e != GL_NO_ERROR) {
    char code[16];
    std::snprintf(code, sizeof code, "0x%04x", e);
    return fail(Errc::device, std::string("GL error ") + code + " while rendering " + what);
  }
  return {};
}

}  // namespace

Status Compositor::render(const Frame& frame) {
  Gl& gl = *gl_;
  if (auto ok = check_frame(frame, gl.meshes.size()); !ok) return ok;
  if (!gl.refinements.empty()) gl.adopt_refined(false);
  const bool depth_view = frame.mode == OutputMode::depth_view;
  const bool soft = frame.edges == OcclusionEdge::soft && !depth_view && frame.occlusion != Occlusion::none;
  const bool composite = frame.mode == OutputMode::composite;
  if (composite && frame.video) {
    if (auto ok = gl.video->update(*frame.video); !ok) return ok;
  }
  while (glGetError() != GL_NO_ERROR) {
  }  // what earlier code left is not this frame's error
  std::vector<Instance> late;  // the virtual objects before_virtual moves, if it is set
  if (frame.before_virtual) late = frame.virtual_objects;
  const detail::Pass pass{gl, frame, frame.before_virtual ? late : frame.virtual_objects, size_, projection_, clip_,
                          {static_cast<GLfloat>(size_.width), static_cast<GLfloat>(size_.height)}};
  detail::reset_state(pass, composite);
  if (composite && frame.video) detail::background_pass(pass);
  // The real world is drawn only where a virtual object may be, or its shadow.
  const int margin = 2 + static_cast<int>(std::ceil(frame.soft.radius_px)) +
                     (frame.before_virtual ? std::max(0, frame.late_margin_px) : 0);
  const detail::Rect shadow_region = detail::shadow_region(pass);
  const bool everywhere = depth_view || frame.real_depth_everywhere;
  const detail::Rect footprint =
      everywhere ? detail::Rect{0, 0, size_.width, size_.height}
                 : detail::virtual_footprint(projection_, size_, clip_, gl.meshes, frame.virtual_objects, margin);
  const detail::Rect region = everywhere ? footprint : detail::united(footprint, detail::grown(shadow_region, margin, size_));
  const bool model = frame.occlusion == Occlusion::model && !frame.real.empty() && !region.empty();
  const bool depth = frame.occlusion == Occlusion::depth && !region.empty();
  if (depth) detail::upload_depth_region(pass, region);
  // The shadows read the depth map's Z from its texture, so its depth-buffer pass (a
  // gl_FragDepth write, dear on a software rasteriser) covers the virtual objects alone;
  // the models' depth is what their shadows read, over the whole region.
  detail::real_pass(pass, depth ? footprint : region, model, depth, soft);
  if (frame.before_virtual) {
    glFinish();  // what is drawn so far is done: the pose is sampled as late as it can be
    frame.before_virtual(late);
    if (auto ok = check_meshes(late, gl.meshes.size(), "before_virtual named mesh"); !ok) {
      glBindVertexArray(0);
      glBindFramebuffer(GL_FRAMEBUFFER, gl.framebuffer);
      return ok;
    }
  }
  if (model || depth) detail::shadow_passes(pass, shadow_region, model, soft);
  detail::virtual_pass(pass, model, depth, soft);
  detail::overlay_pass(pass, depth_view);
  glBindVertexArray(0);
  glBindFramebuffer(GL_FRAMEBUFFER, gl.framebuffer);
  return drawn(gl, "the frame");
}

Status Compositor::render_depth(const std::vector<Instance>& objects) {
  Gl& gl = *gl_;
  if (auto ok = check_meshes(objects, gl.meshes.size(), "render_depth names mesh"); !ok) return ok;
  while (glGetError() != GL_NO_ERROR) {
  }
  const Frame frame;
  const detail::Pass pass{gl, frame, objects, size_, projection_, clip_,
                          {static_cast<GLfloat>(size_.width), static_cast<GLfloat>(size_.height)}};
  detail::reset_state(pass, false);
  detail::depth_only_pass(pass);
  glBindVertexArray(0);
  gl.copy_depth.get();  // read_camera_z's, linked here so that a failure is this call's error
  return drawn(gl, "the depth");
}

void Compositor::finish() { glFinish(); }

ImageRect Compositor::footprint(const std::vector<Instance>& virtual_objects, int margin_px) const {
  if (auto ok = check_meshes(virtual_objects, gl_->meshes.size(), "footprint of mesh"); !ok) return {0, 0, size_.width, size_.height};
  const detail::Rect w = detail::virtual_footprint(projection_, size_, clip_, gl_->meshes, virtual_objects, margin_px);
  return {w.x, size_.height - w.y - w.height, w.width, w.height};  // GL's rows run up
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
  const GLuint copy_depth = gl.copy_depth.get();
  glUseProgram(copy_depth);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, gl.depth);
  glUniform1i(glGetUniformLocation(copy_depth, "u_depth_buffer"), 0);
  detail::draw_fullscreen(gl.empty_vao);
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

// The passes of a frame (compositor_gl.hpp has their order).
#include <GLES3/gl3.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "arkiosk/core/depth.hpp"
#include "compositor_gl.hpp"
#include "gl_util.hpp"

namespace arkiosk::render::detail {

void draw_fullscreen(GLuint vao) {
  glBindVertexArray(vao);
  glDrawArrays(GL_TRIANGLES, 0, 3);
}

Rect united(const Rect& a, const Rect& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  const int x0 = std::min(a.x, b.x), y0 = std::min(a.y, b.y);
  const int x1 = std::max(a.x + a.width, b.x + b.width), y1 = std::max(a.y + a.height, b.y + b.height);
  return {x0, y0, x1 - x0, y1 - y0};
}

Rect grown(const Rect& r, int margin, ImageSize size) {
  if (r.empty()) return r;
  const int x0 = std::max(0, r.x - margin), y0 = std::max(0, r.y - margin);
  const int x1 = std::min(size.width, r.x + r.width + margin), y1 = std::min(size.height, r.y + r.height + margin);
  return {x0, y0, x1 - x0, y1 - y0};
}

namespace {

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

// `colour`: the virtual objects, whose glTF looks pbr.frag draws unless `looks_too`.
void draw_instances(GLuint program, const std::vector<GpuMesh>& meshes, const std::vector<Instance>& instances,
                    bool colour, double near_m, bool looks_too = false) {
  for (const Instance& instance : instances) {
    const GpuMesh& m = meshes[instance.mesh];
    if (colour && m.look && !looks_too) continue;  // pbr.frag draws it (draw_looks)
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

}  // namespace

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

void reset_state(const Pass& p, bool composite) {
  glBindFramebuffer(GL_FRAMEBUFFER, p.gl.framebuffer);
  glViewport(0, 0, p.size.width, p.size.height);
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
}

void background_pass(const Pass& p) {
  Compositor::Gl& gl = p.gl;
  const GLfloat* viewport = p.viewport;
  glDisable(GL_DEPTH_TEST);
  glDepthMask(GL_FALSE);
  const VideoFrame& v = *p.frame.video;
  const GLuint program =
      gl.video->external() ? gl.background_external.get() : gl.background[static_cast<std::size_t>(v.format)].get();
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

void upload_depth_region(const Pass& p, const Rect& region) {
  // Only the texels under the region travel: the map's rows run down, the window's up.
  Compositor::Gl& gl = p.gl;
  const ImageSize d = p.frame.depth->size;
  const double sx = static_cast<double>(d.width) / p.size.width, sy = static_cast<double>(d.height) / p.size.height;
  const int x0 = std::max(0, static_cast<int>(std::floor(region.x * sx)) - 1);
  const int x1 = std::min(d.width, static_cast<int>(std::ceil((region.x + region.width) * sx)) + 1);
  const int y0 = std::max(0, static_cast<int>(std::floor((p.size.height - region.y - region.height) * sy)) - 1);
  const int y1 = std::min(d.height, static_cast<int>(std::ceil((p.size.height - region.y) * sy)) + 1);
  upload_region(gl.depth_map, gl.depth_map_size, d, x0, y0, x1, y1, GL_R32F, GL_RED, GL_FLOAT,
                        p.frame.depth->z_m.data());
}

void real_pass(const Pass& p, const Rect& region, bool model, bool depth, bool soft) {
  Compositor::Gl& gl = p.gl;
  const Frame& frame = p.frame;
  const GLfloat* viewport = p.viewport;
  glEnable(GL_SCISSOR_TEST);
  glScissor(region.x, region.y, region.width, region.height);
  if (model && soft) {
    glBindFramebuffer(GL_FRAMEBUFFER, gl.real_z_framebuffer);
    glClearColor(0.f, 0.f, 0.f, 0.f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    const GLuint program = gl.real_z_program.get();
    glUseProgram(program);
    set_matrix(program, "u_projection", p.projection);
    draw_instances(program, gl.meshes, frame.real, false, p.clip.near_m);
    glBindFramebuffer(GL_FRAMEBUFFER, gl.framebuffer);
  } else if (model) {
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    const GLuint program = gl.depth_only.get();
    glUseProgram(program);
    set_matrix(program, "u_projection", p.projection);
    draw_instances(program, gl.meshes, frame.real, false, p.clip.near_m);
  } else if (depth && !soft) {
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_ALWAYS);
    const GLuint program = gl.depth_write.get();
    glUseProgram(program);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, gl.depth_map);
    glUniform1i(glGetUniformLocation(program, "u_depth"), 0);
    glUniform2fv(glGetUniformLocation(program, "u_viewport"), 1, viewport);
    const Mat4& m = p.projection;
    glUniform4f(glGetUniformLocation(program, "u_projection_zw"), static_cast<float>(m(2, 2)),
                static_cast<float>(m(2, 3)), static_cast<float>(m(3, 2)), static_cast<float>(m(3, 3)));
    glUniform1f(glGetUniformLocation(program, "u_bias_per_m"), static_cast<float>(frame.depth_bias_per_m));
    draw_fullscreen(gl.empty_vao);
  }
  glDisable(GL_SCISSOR_TEST);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
}

namespace {

// The real world's Z for the soft edges, as lit.frag and pbr.frag read it.
void set_soft_uniforms(const Pass& p, GLuint program, bool model, bool depth) {
  const Frame& frame = p.frame;
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, model ? p.gl.real_z : p.gl.depth_map);
  glUniform1i(glGetUniformLocation(program, "u_real_z"), 0);
  glUniform1i(glGetUniformLocation(program, "u_real_z_bottom_up"), model ? 1 : 0);
  glUniform2fv(glGetUniformLocation(program, "u_viewport"), 1, p.viewport);
  glUniform1f(glGetUniformLocation(program, "u_real_scale"),
              static_cast<float>(1.0 + (depth ? frame.depth_bias_per_m : 0.0)));
  glUniform1f(glGetUniformLocation(program, "u_ramp_fraction"), static_cast<float>(frame.soft.ramp_fraction));
  glUniform1f(glGetUniformLocation(program, "u_min_ramp_m"), static_cast<float>(frame.soft.min_ramp_m));
  glUniform1f(glGetUniformLocation(program, "u_radius_px"), static_cast<float>(frame.soft.radius_px));
}

}  // namespace

void virtual_pass(const Pass& p, bool model, bool depth, bool soft) {
  Compositor::Gl& gl = p.gl;
  const Frame& frame = p.frame;
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  const bool blend = soft && (model || depth);
  const bool textured = std::any_of(p.virtual_objects.begin(), p.virtual_objects.end(),
                                    [](const Instance& i) { return i.material != Material::plain; });
  const GLuint lit = gl.lit[(blend ? 2 : 0) + (textured ? 1 : 0)].get();
  glUseProgram(lit);
  set_matrix(lit, "u_projection", p.projection);
  glUniform1i(glGetUniformLocation(lit, "u_unlit"), frame.unlit ? 1 : 0);
  if (blend) {
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    set_soft_uniforms(p, lit, model, depth);
  }
  // Unlit (a coverage mask) draws the glTF looks in flat colour with the rest.
  draw_instances(lit, gl.meshes, p.virtual_objects, true, p.clip.near_m, frame.unlit);
  const bool looks = std::any_of(p.virtual_objects.begin(), p.virtual_objects.end(),
                                 [&](const Instance& i) { return gl.meshes[i.mesh].look.has_value(); });
  if (looks && !frame.unlit) {
    const GLuint pbr = gl.pbr[blend ? 1 : 0].get();
    glUseProgram(pbr);
    if (blend) set_soft_uniforms(p, pbr, model, depth);
    draw_looks(p, pbr, blend);
  }
  glDisable(GL_BLEND);
}

void depth_only_pass(const Pass& p) {
  Compositor::Gl& gl = p.gl;
  glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  const GLuint program = gl.depth_only.get();
  glUseProgram(program);
  set_matrix(program, "u_projection", p.projection);
  draw_instances(program, gl.meshes, p.virtual_objects, false, p.clip.near_m);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
}

void overlay_pass(const Pass& p, bool depth_view) {
  Compositor::Gl& gl = p.gl;
  const Frame& frame = p.frame;
  if (depth_view) {
    // 4a. Debug: the depth buffer as grey. Sampling the depth texture while it is
    // attached would be a feedback loop, so this draws into the colour alone.
    glBindFramebuffer(GL_FRAMEBUFFER, gl.colour_only_framebuffer);
    glDisable(GL_DEPTH_TEST);
    const GLuint program = gl.depth_view.get();
    glUseProgram(program);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, gl.depth);
    glUniform1i(glGetUniformLocation(program, "u_depth_buffer"), 0);
    glUniform2f(glGetUniformLocation(program, "u_clip"), static_cast<float>(p.clip.near_m),
                static_cast<float>(p.clip.far_m));
    glUniform1f(glGetUniformLocation(program, "u_far_view"), static_cast<float>(frame.depth_view_far_m));
    draw_fullscreen(gl.empty_vao);
    return;
  }
  // 4b. Overlays on top of everything: real models' wireframes, virtual bounds.
  const bool bounds = std::any_of(p.virtual_objects.begin(), p.virtual_objects.end(),
                                  [](const Instance& i) { return i.show_bounds; });
  if (!bounds && !(frame.wireframe_real && !frame.real.empty())) return;
  glDisable(GL_DEPTH_TEST);
  const GLuint flat = gl.flat.get();
  glUseProgram(flat);
  set_matrix(flat, "u_projection", p.projection);
  if (frame.wireframe_real) {
    set_vec3(flat, "u_colour", frame.wireframe_colour);
    for (const Instance& i : frame.real) {
      const GpuMesh& m = gl.meshes[i.mesh];
      set_matrix(flat, "u_model_view", i.T_camera_object.matrix());
      glBindVertexArray(m.edge_vao);
      glDrawElements(GL_LINES, m.edge_count, GL_UNSIGNED_INT, nullptr);
    }
  }
  set_vec3(flat, "u_colour", frame.bounds_colour);
  for (const Instance& i : p.virtual_objects) {
    if (!i.show_bounds) continue;
    set_matrix(flat, "u_model_view", i.T_camera_object.matrix());
    glBindVertexArray(gl.meshes[i.mesh].bounds_vao);
    glDrawElements(GL_LINES, 24, GL_UNSIGNED_INT, nullptr);
  }
}

}  // namespace arkiosk::render::detail

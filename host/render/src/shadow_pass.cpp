#include <cstdio>
#include "shadow_pass.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "gl_util.hpp"

namespace arkiosk::render::detail {
namespace {

// Rows of the light's frame in the camera's: z along the light's travel.
Eigen::Matrix3d light_axes(const Vec3& to_light) {
  const Vec3 z = -(to_light.norm() > 0 ? to_light.normalized() : Vec3(0, -1, 0));  // none: from above, as pbr.cpp
  const Vec3 helper = std::abs(z.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 x = helper.cross(z).normalized(), y = z.cross(x);
  Eigen::Matrix3d R;
  R.row(0) = x;
  R.row(1) = y;
  R.row(2) = z;
  return R;
}

}  // namespace

ShadowSpace shadow_space(const Pass& p) {
  ShadowSpace s;
  const Eigen::Matrix3d R = light_axes(p.frame.lighting.to_light_camera);
  // Each object's extent in the light's frame: its bounds' corners, cut down to its
  // bounding sphere's (a round model's box turned to an oblique light is up to 1.7
  // times as wide: a map, and receivers' passes, as much larger for nothing).
  Eigen::AlignedBox3d box;
  for (const Instance& i : p.virtual_objects) {
    const GpuMesh& m = p.gl.meshes[i.mesh];
    const Eigen::AlignedBox3f& b = m.bounds;
    if (b.isEmpty()) continue;
    Eigen::AlignedBox3d corners;
    for (int c = 0; c < 8; ++c)
      corners.extend(R * (i.T_camera_object * b.corner(static_cast<Eigen::AlignedBox3f::CornerType>(c)).cast<double>()));
    const Vec3 centre = R * (i.T_camera_object * b.center().cast<double>());
    const Vec3 reach = Vec3::Constant(static_cast<double>(m.reach));
    box.extend(corners.intersection(Eigen::AlignedBox3d(centre - reach, centre + reach)));
  }
  if (box.isEmpty()) return s;
  const double grow = p.frame.shadows.penumbra_m;
  s.light_from_camera.topLeftCorner<3, 3>() = R.cast<float>();
  s.x0 = static_cast<float>(box.min().x() - grow);
  s.y0 = static_cast<float>(box.min().y() - grow);
  s.width = static_cast<float>(box.sizes().x() + 2 * grow);
  s.height = static_cast<float>(box.sizes().y() + 2 * grow);
  s.z0 = static_cast<float>(box.min().z() - 0.01);
  s.z1 = static_cast<float>(box.max().z() + 0.01);
  s.empty = false;
  return s;
}

namespace {

// The light box swept along the light for `reach_m`, its eight corners in window
// coordinates; none if one lies behind the near plane (then the whole frame).
std::vector<Eigen::Vector2d> swept_corners(const Pass& p, const ShadowSpace& s, double reach_m) {
  const Eigen::Matrix3d camera_from_light = s.light_from_camera.topLeftCorner<3, 3>().cast<double>().transpose();
  std::vector<Eigen::Vector2d> corners;
  for (int c = 0; c < 8; ++c) {
    const Vec3 l(s.x0 + ((c & 1) ? s.width : 0.0f), s.y0 + ((c & 2) ? s.height : 0.0f), (c & 4) ? s.z0 + reach_m : s.z0);
    const Vec3 q = camera_from_light * l;
    const auto w = q.z() > p.clip.near_m ? clip_to_window(p.projection, q, p.size) : std::nullopt;
    if (!w) return {};
    corners.push_back(w->head<2>());
  }
  return corners;
}

// The convex hull (Andrew's monotone chain), counter-clockwise.
std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> points) {
  if (points.size() < 3) return {};  // none (a corner behind the camera): the caller takes the rectangle
  std::sort(points.begin(), points.end(), [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  const auto cross = [](const auto& o, const auto& a, const auto& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> hull(2 * points.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (std::size_t i = points.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], points[i - 1]) <= 0) --k;
    hull[k++] = points[i - 1];
  }
  hull.resize(k > 0 ? k - 1 : 0);
  return hull;
}

// The outline grown by `grow` pixels, as a fan of window-coordinate triangles.
std::vector<float> outline_triangles(const std::vector<Eigen::Vector2d>& outline, double grow) {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const auto& w : outline) centre += w / static_cast<double>(outline.size());
  std::vector<float> out;
  for (std::size_t i = 0; i < outline.size(); ++i) {
    for (const Eigen::Vector2d& w : {centre, outline[i], outline[(i + 1) % outline.size()]}) {
      const Eigen::Vector2d g = w == centre ? w : Eigen::Vector2d(w + grow * (w - centre).normalized());
      out.insert(out.end(), {static_cast<float>(g.x()), static_cast<float>(g.y())});
    }
  }
  return out;
}

// Depth-based: the parts of `limit` whose depth-map surface may lie in the swept box,
// as window-coordinate triangles (none: nothing receives a shadow). Each tile's depth
// range is a slab between its corner rays; its eight corners, carried into the light's
// frame, bound it there, and a tile whose bounds miss the box (across the beam, and from
// the objects' near end to the reach) holds no receiver. The receivers' passes cost per
// pixel on a software rasteriser, and the box swept along the light covers far more of
// the frame than the surfaces it meets. The range is of the texels the mask reads (at
// every other pixel a side, shadow_receive.frag), and the tiles' edges fall on even
// pixels, so a tile left out holds no mask texel that would not be 0.
std::vector<float> receiving_tiles(const Pass& p, const ShadowSpace& s, const Rect& limit) {
  constexpr int kTile = 16;
  const DepthMap& d = *p.frame.depth;
  const int W = p.size.width, H = p.size.height, dw = d.size.width, dh = d.size.height;
  const Intrinsics& k = p.gl.intrinsics;
  const Eigen::Matrix3d R = s.light_from_camera.topLeftCorner<3, 3>().cast<double>();
  const double x1 = s.x0 + s.width, y1 = s.y0 + s.height, z1 = s.z0 + p.frame.shadows.reach_m;
  // The texel the shader reads for the mask's pixel 2i, as it computes it (a margin
  // either side, so a rounding in its float arithmetic cannot pick one not looked at).
  const auto texels = [](int i, int frame, int map) {
    const double centre = (std::min(2 * i, frame - 1) + 0.5) / frame * map;
    return std::pair{std::clamp(static_cast<int>(std::floor(centre - 1e-3)), 0, map - 1),
                     std::clamp(static_cast<int>(std::floor(centre + 1e-3)), 0, map - 1)};
  };
  const auto even_down = [](int v) { return v & ~1; };
  const int x_begin = even_down(limit.x), x_end = even_down(limit.x + limit.width + 1);
  const int y_begin = even_down(limit.y), y_end = even_down(limit.y + limit.height + 1);
  std::vector<std::pair<int, int>> columns, rows;  // by mask texel
  for (int i = x_begin / 2; i < x_end / 2; ++i) columns.push_back(texels(i, W, dw));
  for (int j = y_begin / 2; j < y_end / 2; ++j) {
    const auto [a, b] = texels(j, H, dh);
    rows.push_back({dh - 1 - b, dh - 1 - a});  // the map's rows run down, the window's up
  }
  std::vector<float> out;
  const auto quad = [&out](int xa, int ya, int xb, int yb) {
    const float a = static_cast<float>(xa), b = static_cast<float>(ya), c = static_cast<float>(xb), e = static_cast<float>(yb);
    out.insert(out.end(), {a, b, c, b, c, e, a, b, c, e, a, e});
  };
  for (int ty = y_begin; ty < y_end; ty += kTile) {
    const int ty1 = std::min(ty + kTile, y_end);
    int run = -1;  // the first window column of the run of receiving tiles being gathered
    for (int tx = x_begin; tx < x_end; tx += kTile) {
      const int tx1 = std::min(tx + kTile, x_end);
      float z_near = std::numeric_limits<float>::infinity(), z_far = 0.0f;
      for (int j = (ty - y_begin) / 2; j < (ty1 - y_begin) / 2; ++j)
        for (int r = rows[static_cast<std::size_t>(j)].first; r <= rows[static_cast<std::size_t>(j)].second; ++r) {
          const float* row = d.z_m.data() + static_cast<std::size_t>(r) * static_cast<std::size_t>(dw);
          for (int i = (tx - x_begin) / 2; i < (tx1 - x_begin) / 2; ++i)
            for (int c = columns[static_cast<std::size_t>(i)].first; c <= columns[static_cast<std::size_t>(i)].second; ++c) {
              const float z = row[c];
              if (z > 0.0f && z < std::numeric_limits<float>::infinity()) {  // NaN compares false
                z_near = std::min(z_near, z);
                z_far = std::max(z_far, z);
              }
            }
        }
      bool receives = false;
      if (z_far > 0.0f) {
        Eigen::AlignedBox3d slab;
        for (const int wx : {tx, tx1})
          for (const int wy : {ty, ty1})
            for (const double z : {static_cast<double>(z_near), static_cast<double>(z_far)}) {
              const double u = wx - 0.5, v = H - wy - 0.5;  // Eq. 1's pixel: centres on integers
              slab.extend(R * Vec3((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z));
            }
        receives = slab.max().x() >= s.x0 && slab.min().x() <= x1 && slab.max().y() >= s.y0 && slab.min().y() <= y1 &&
                   slab.max().z() >= s.z0 && slab.min().z() <= z1;
      }
      if (receives && run < 0) run = tx;
      if (!receives && run >= 0) {
        quad(run, ty, tx, ty1);
        run = -1;
      }
    }
    if (run >= 0) quad(run, ty, x_end, ty1);
  }
  return out;
}

}  // namespace

Rect shadow_region(const Pass& p) {
  const Frame& f = p.frame;
  const bool shown = f.shadows.enabled && f.occlusion != Occlusion::none && !f.virtual_objects.empty() &&
                     (f.mode == OutputMode::composite || f.mode == OutputMode::alpha_key);
  if (!shown) return {};
  const ShadowSpace s = shadow_space(p);
  if (s.empty) return {};
  const std::vector<Eigen::Vector2d> corners = swept_corners(p, s, f.shadows.reach_m);
  if (corners.empty()) return {0, 0, p.size.width, p.size.height};
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const auto& w : corners) {
    x0 = std::min(x0, w.x());
    y0 = std::min(y0, w.y());
    x1 = std::max(x1, w.x());
    y1 = std::max(y1, w.y());
  }
  const auto px = [](double v, int limit) { return static_cast<int>(std::clamp(v, 0.0, static_cast<double>(limit))); };
  const int left = px(std::floor(x0) - 2, p.size.width), right = px(std::ceil(x1) + 2, p.size.width);
  const int bottom = px(std::floor(y0) - 2, p.size.height), top = px(std::ceil(y1) + 2, p.size.height);
  return {left, bottom, right - left, top - bottom};
}

Status make_shadow_target(Compositor::Gl& gl, int size, ImageSize frame) {
  glGenVertexArrays(1, &gl.outline_vao);
  glGenBuffers(1, &gl.outline_vbo);
  glBindVertexArray(gl.outline_vao);
  glBindBuffer(GL_ARRAY_BUFFER, gl.outline_vbo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
  glBindVertexArray(0);
  // Depth textures the receivers sample with comparison: each tap is a bilinear
  // percentage-closer test in the sampler. One holds the virtual objects, one the real
  // models (what already shades a surface in the camera's own image).
  gl.shadow_size = size;
  for (auto [map, framebuffer] : {std::pair{&gl.shadow_map, &gl.shadow_framebuffer},
                                  std::pair{&gl.shadow_real_map, &gl.shadow_real_framebuffer}}) {
    *map = make_texture(GL_DEPTH_COMPONENT24, {size, size}, GL_DEPTH_COMPONENT, GL_UNSIGNED_INT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
    glGenFramebuffers(1, framebuffer);
    glBindFramebuffer(GL_FRAMEBUFFER, *framebuffer);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, *map, 0);
    const GLenum none = GL_NONE;
    glDrawBuffers(1, &none);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
      return fail(Errc::device, "the DEPTH24 shadow-map framebuffer is not complete on this GPU");
    }
  }
  gl.shadow_mask_size = {(frame.width + 1) / 2, (frame.height + 1) / 2};
  gl.shadow_mask = make_texture(GL_R8, gl.shadow_mask_size, GL_RED, GL_UNSIGNED_BYTE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glGenFramebuffers(1, &gl.shadow_mask_framebuffer);
  glBindFramebuffer(GL_FRAMEBUFFER, gl.shadow_mask_framebuffer);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, gl.shadow_mask, 0);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    return fail(Errc::device, "the R8 shadow-mask framebuffer is not complete on this GPU");
  }
  return {};
}

namespace {

void draw_into_map(const Pass& p, const ShadowSpace& s, const std::vector<Instance>& instances, double allowed_m) {
  const GLuint program = p.gl.shadow_map_program.get();
  for (const Instance& i : instances) {
    const GpuMesh& m = p.gl.meshes[i.mesh];
    const Eigen::Matrix4f M = s.light_from_camera * i.T_camera_object.matrix().cast<float>();
    glUniformMatrix4fv(glGetUniformLocation(program, "u_light_from_object"), 1, GL_FALSE, M.data());
    glBindVertexArray(m.vao);
    if (const LodLevel* level = level_for(m, allowed_m)) {
      for (const PbrPart& part : level->parts)
        glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(part.index_count), GL_UNSIGNED_INT,
                       reinterpret_cast<const void*>(static_cast<std::uintptr_t>(part.first_index) * sizeof(std::uint32_t)));
    } else {
      glDrawElements(GL_TRIANGLES, m.count, GL_UNSIGNED_INT, nullptr);
    }
  }
}

}  // namespace

void shadow_map_pass(const Pass& p, const ShadowSpace& s, bool model) {
  Compositor::Gl& gl = p.gl;
  glViewport(0, 0, gl.shadow_size, gl.shadow_size);
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);  // thin or open models cast from either side
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  const GLuint program = gl.shadow_map_program.get();
  glUseProgram(program);
  glUniform4f(glGetUniformLocation(program, "u_light_box"), s.x0, s.y0, 2.0f / s.width, 2.0f / s.height);
  // A level whose error stays under a texel, or under a quarter of the soft edge, which
  // blurs anything finer.
  const double texel_m = std::max(s.width, s.height) / static_cast<double>(gl.shadow_size);
  const double allowed_m = std::max(texel_m, 0.25 * p.frame.shadows.penumbra_m);
  glBindFramebuffer(GL_FRAMEBUFFER, gl.shadow_framebuffer);
  glClear(GL_DEPTH_BUFFER_BIT);  // 1: no occluder, the far end of the map
  glUniform2f(glGetUniformLocation(program, "u_light_depth"), s.z0, 1.0f / (s.z1 - s.z0));
  draw_into_map(p, s, p.virtual_objects, allowed_m);
  // The real models from the virtual objects' nearest point on, as far as shadows reach:
  // what lies nearer the light (a ceiling) cannot stand between them and a receiver.
  if (model) {
    glBindFramebuffer(GL_FRAMEBUFFER, gl.shadow_real_framebuffer);
    glClear(GL_DEPTH_BUFFER_BIT);
    glUniform2f(glGetUniformLocation(program, "u_light_depth"), s.z0, static_cast<float>(1.0 / p.frame.shadows.reach_m));
    draw_into_map(p, s, p.frame.real, allowed_m);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, gl.framebuffer);
  glViewport(0, 0, p.size.width, p.size.height);
}

void shadow_passes(const Pass& p, const Rect& region, bool model, bool soft) {
  if (region.empty()) return;
  const ShadowSpace space = shadow_space(p);
  if (space.empty) return;
  shadow_map_pass(p, space, model);
  const int late_margin = p.frame.before_virtual ? std::max(0, p.frame.late_margin_px) : 0;
  const Rect limit = grown(region, late_margin, p.size);
  // The receivers lie inside the swept box's outline on screen: the pass covers that
  // polygon (often half its bounding rectangle), or the rectangle when the box reaches
  // behind the camera.
  std::vector<float> triangles;
  if (!model && p.frame.depth) {
    triangles = receiving_tiles(p, space, limit);
    if (triangles.empty()) return;  // no surface in reach
  } else {
    std::vector<Eigen::Vector2d> outline = convex_hull(swept_corners(p, space, p.frame.shadows.reach_m));
    if (outline.size() < 3) {
      outline = {{limit.x, limit.y}, {limit.x + limit.width, limit.y}, {limit.x + limit.width, limit.y + limit.height},
                 {limit.x, limit.y + limit.height}};
    }
    triangles = outline_triangles(outline, 2.0 + late_margin);
  }
  { double a = 0; for (std::size_t t = 0; t + 5 < triangles.size(); t += 6) a += 0.5 * std::abs((triangles[t+2]-triangles[t])*(triangles[t+5]-triangles[t+1]) - (triangles[t+4]-triangles[t])*(triangles[t+3]-triangles[t+1]));
    static int n = 0; if (n++ < 1) fprintf(stderr, "AREA %.0f px, light box %.3f x %.3f\n", a, space.width, space.height); }
  shadow_receive_pass(p, space, limit, triangles, model, soft);
}

void shadow_receive_pass(const Pass& p, const ShadowSpace& s, const Rect& region, const std::vector<float>& triangles,
                         bool model, bool soft) {
  Compositor::Gl& gl = p.gl;
  const Shadows& shadows = p.frame.shadows;
  glBindVertexArray(gl.outline_vao);
  glBindBuffer(GL_ARRAY_BUFFER, gl.outline_vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(triangles.size() * sizeof(float)), triangles.data(), GL_STREAM_DRAW);
  const auto vertices = static_cast<GLsizei>(triangles.size() / 2);

  // The mask: the region at half size, cleared a texel wider than it is drawn, since
  // the full-size pass interpolates between a texel and its neighbours.
  const ImageSize half = gl.shadow_mask_size;
  const int x0 = std::max(0, region.x / 2 - 1), y0 = std::max(0, region.y / 2 - 1);
  const int x1 = std::min(half.width, (region.x + region.width + 1) / 2 + 1);
  const int y1 = std::min(half.height, (region.y + region.height + 1) / 2 + 1);
  glBindFramebuffer(GL_FRAMEBUFFER, gl.shadow_mask_framebuffer);
  glViewport(0, 0, half.width, half.height);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glEnable(GL_SCISSOR_TEST);
  glScissor(x0, y0, x1 - x0, y1 - y0);
  glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  const bool from_depth_buffer = model && !soft;
  const GLuint program = gl.shadow_receive[from_depth_buffer ? 0 : model ? 1 : 2].get();
  glUseProgram(program);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, gl.depth);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, model ? gl.real_z : gl.depth_map);
  glActiveTexture(GL_TEXTURE2);
  glBindTexture(GL_TEXTURE_2D, gl.shadow_map);
  glActiveTexture(GL_TEXTURE3);
  glBindTexture(GL_TEXTURE_2D, gl.shadow_real_map);
  glUniform1i(glGetUniformLocation(program, "u_depth_buffer"), 0);
  glUniform1i(glGetUniformLocation(program, "u_real_z"), 1);
  glUniform1i(glGetUniformLocation(program, "u_shadow_map"), 2);
  glUniform1i(glGetUniformLocation(program, "u_real_map"), 3);
  glUniform1f(glGetUniformLocation(program, "u_real_reach"), static_cast<float>(1.0 / shadows.reach_m));
  glUniform2f(glGetUniformLocation(program, "u_clip"), static_cast<float>(p.clip.near_m), static_cast<float>(p.clip.far_m));
  glUniform2fv(glGetUniformLocation(program, "u_viewport"), 1, p.viewport);
  const Intrinsics& k = gl.intrinsics;
  glUniform4f(glGetUniformLocation(program, "u_intrinsics"), static_cast<float>(k.fx), static_cast<float>(k.fy),
              static_cast<float>(k.cx), static_cast<float>(k.cy));
  glUniformMatrix4fv(glGetUniformLocation(program, "u_light_from_camera"), 1, GL_FALSE, s.light_from_camera.data());
  glUniform4f(glGetUniformLocation(program, "u_light_box"), s.x0, s.y0, 1.0f / s.width, 1.0f / s.height);
  glUniform2f(glGetUniformLocation(program, "u_light_depth"), s.z0, 1.0f / (s.z1 - s.z0));
  glUniform1f(glGetUniformLocation(program, "u_penumbra_m"), static_cast<float>(shadows.penumbra_m));
  glUniform1f(glGetUniformLocation(program, "u_bias_m"), static_cast<float>(shadows.bias_m));
  glUniform1f(glGetUniformLocation(program, "u_opacity"), static_cast<float>(std::clamp(shadows.opacity, 0.0, 1.0)));
  glDrawArrays(GL_TRIANGLES, 0, vertices);

  // The frame: reads the depth texture above, so drawn into the colour alone (no
  // feedback loop).
  glBindFramebuffer(GL_FRAMEBUFFER, gl.colour_only_framebuffer);
  glViewport(0, 0, p.size.width, p.size.height);
  glScissor(region.x, region.y, region.width, region.height);
  glEnable(GL_BLEND);
  glBlendFuncSeparate(GL_ZERO, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  const GLuint apply = gl.shadow_apply.get();
  glUseProgram(apply);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, gl.shadow_mask);
  glUniform1i(glGetUniformLocation(apply, "u_mask"), 0);
  glUniform2fv(glGetUniformLocation(apply, "u_viewport"), 1, p.viewport);
  glUniform2f(glGetUniformLocation(apply, "u_mask_size"), static_cast<float>(half.width), static_cast<float>(half.height));
  glDrawArrays(GL_TRIANGLES, 0, vertices);
  glDisable(GL_BLEND);
  glDisable(GL_SCISSOR_TEST);
  glBindFramebuffer(GL_FRAMEBUFFER, gl.framebuffer);
}

}  // namespace arkiosk::render::detail

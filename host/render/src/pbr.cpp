// glTF looks on the GPU and the environment their ambient light comes from.
#include "pbr_gl.hpp"

#include <algorithm>
#include <cmath>

#include "arkiosk/render/compositor.hpp"
#include "compositor_gl.hpp"
#include "gl_util.hpp"

namespace arkiosk::render::detail {
namespace {

constexpr int kEnvSize = 16;  // texels a side: the ambient light is smooth, so small is enough

// The room's radiance (linear RGB) seen along unit direction d, +Z up.
Eigen::Vector3f room_radiance(const Eigen::Vector3f& d) {
  const auto smooth = [](float a, float b, float x) {
    const float t = std::clamp((x - a) / (b - a), 0.0f, 1.0f);
    return t * t * (3.0f - 2.0f * t);
  };
  const Eigen::Vector3f floor(0.22f, 0.20f, 0.18f), ceiling(0.62f, 0.60f, 0.56f), panel(4.0f, 3.9f, 3.7f);
  return floor + (ceiling - floor) * smooth(-0.25f, 0.35f, d.z()) + panel * smooth(0.86f, 0.95f, d.z());
}

// GL's cube face `face` (+X, -X, +Y, -Y, +Z, -Z), texel (x, y) of n (row 0 first): its
// direction and solid angle.
Eigen::Vector3f texel_direction(int face, int x, int y, int n, float* solid_angle) {
  const float s = 2.0f * (static_cast<float>(x) + 0.5f) / static_cast<float>(n) - 1.0f;
  const float t = 2.0f * (static_cast<float>(y) + 0.5f) / static_cast<float>(n) - 1.0f;
  const Eigen::Vector3f dirs[6] = {{1, -t, -s}, {-1, -t, s}, {s, 1, t}, {s, -1, -t}, {s, -t, 1}, {-s, -t, -1}};
  if (solid_angle) *solid_angle = 4.0f / static_cast<float>(n * n) / std::pow(1.0f + s * s + t * t, 1.5f);
  return dirs[face].normalized();
}

struct Texel {
  Eigen::Vector3f direction, radiance;
  float solid_angle;
};

std::vector<Texel> sample_room() {
  std::vector<Texel> texels;
  for (int face = 0; face < 6; ++face)
    for (int y = 0; y < kEnvSize; ++y)
      for (int x = 0; x < kEnvSize; ++x) {
        Texel t{};
        t.direction = texel_direction(face, x, y, kEnvSize, &t.solid_angle);
        t.radiance = room_radiance(t.direction);
        texels.push_back(t);
      }
  return texels;
}

// Order-2 spherical harmonics of the irradiance over pi, in the terms pbr.frag sums.
std::array<Eigen::Vector3f, 9> irradiance_sh(const std::vector<Texel>& texels) {
  std::array<Eigen::Vector3f, 9> sh;
  sh.fill(Eigen::Vector3f::Zero());
  for (const Texel& t : texels) {
    const Eigen::Vector3f& d = t.direction;
    const float basis[9] = {0.282095f, 0.488603f * d.y(), 0.488603f * d.z(), 0.488603f * d.x(),
                            1.092548f * d.x() * d.y(), 1.092548f * d.y() * d.z(),
                            0.315392f * (3.0f * d.z() * d.z() - 1.0f), 1.092548f * d.x() * d.z(),
                            0.546274f * (d.x() * d.x() - d.y() * d.y())};
    for (int i = 0; i < 9; ++i) sh[static_cast<std::size_t>(i)] += t.radiance * basis[i] * t.solid_angle;
  }
  // Convolved with the clamped cosine (A0 = pi, A1 = 2pi/3, A2 = pi/4), over pi, with
  // each basis function's constant, so the shader sums plain polynomials of n.
  const float k[9] = {0.282095f, 0.488603f * 2.0f / 3.0f, 0.488603f * 2.0f / 3.0f, 0.488603f * 2.0f / 3.0f,
                      1.092548f / 4.0f, 1.092548f / 4.0f, 0.315392f / 4.0f, 1.092548f / 4.0f, 0.546274f / 4.0f};
  for (int i = 0; i < 9; ++i) sh[static_cast<std::size_t>(i)] *= k[i];
  return sh;
}

// Mip `level` of `levels`: the room blurred by a lobe as wide as roughness level/(levels-1).
std::vector<float> prefiltered_face(const std::vector<Texel>& texels, int face, int size, float roughness) {
  const float alpha = std::max(roughness * roughness, 1e-3f);
  const float power = std::max(2.0f / (alpha * alpha) - 2.0f, 0.0f);
  std::vector<float> rgba;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const Eigen::Vector3f d = texel_direction(face, x, y, size, nullptr);
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      float weight = 0;
      for (const Texel& t : texels) {
        const float c = d.dot(t.direction);
        if (c <= 0) continue;
        const float w = (roughness == 0.0f ? (c > 0.999f ? 1.0f : 0.0f) : std::pow(c, power)) * t.solid_angle;
        sum += w * t.radiance;
        weight += w;
      }
      const Eigen::Vector3f r = weight > 0 ? Eigen::Vector3f(sum / weight) : room_radiance(d);
      rgba.insert(rgba.end(), {r.x(), r.y(), r.z(), 1.0f});
    }
  return rgba;
}

// sRGB when a material reads it as base colour or emissive (a file that also reads the
// same texture as linear data gets it decoded: glTF's samples never share them so).
GLint texture_format(const PbrLook& look, std::size_t index) {
  for (const PbrMaterial& m : look.materials)
    if (m.base_colour_texture == static_cast<int>(index) || m.emissive_texture == static_cast<int>(index)) return GL_SRGB8_ALPHA8;
  return GL_RGBA8;
}

GLuint upload_texture(const TextureImage& image, GLint internal) {
  GLuint t = 0;
  glGenTextures(1, &t);
  glBindTexture(GL_TEXTURE_2D, t);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, internal, image.width, image.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, image.rgba.data());
  const bool mipmapped = image.min_filter >= GL_NEAREST_MIPMAP_NEAREST && image.min_filter <= GL_LINEAR_MIPMAP_LINEAR;
  if (mipmapped) glGenerateMipmap(GL_TEXTURE_2D);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, image.min_filter);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, image.mag_filter);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, image.wrap_s);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, image.wrap_t);
  return t;
}

}  // namespace

namespace {

// The room's cube map, level by level and face by face (RGBA float), and its SH: a few
// million pow()s, so computed once per process (and under emulation, as in the
// kernel-in-the-loop VM, not once per compositor).
struct RoomMaps {
  std::array<Eigen::Vector3f, 9> sh{};
  int levels = 0;
  std::vector<std::array<std::vector<float>, 6>> faces;  // [level][face]
};

const RoomMaps& room_maps() {
  static const RoomMaps maps = [] {
    RoomMaps m;
    const std::vector<Texel> texels = sample_room();
    m.sh = irradiance_sh(texels);
    for (int size = kEnvSize; size >= 1; size /= 2) ++m.levels;
    for (int level = 0, size = kEnvSize; level < m.levels; ++level, size /= 2) {
      const float roughness = static_cast<float>(level) / static_cast<float>(m.levels - 1);
      auto& faces = m.faces.emplace_back();
      for (int face = 0; face < 6; ++face) faces[static_cast<std::size_t>(face)] = prefiltered_face(texels, face, size, roughness);
    }
    return m;
  }();
  return maps;
}

}  // namespace

Environment make_environment() {
  const RoomMaps& maps = room_maps();
  Environment e;
  e.sh = maps.sh;
  e.levels = maps.levels;
  glGenTextures(1, &e.cube);
  glBindTexture(GL_TEXTURE_CUBE_MAP, e.cube);
  for (int level = 0, size = kEnvSize; level < e.levels; ++level, size /= 2)
    for (int face = 0; face < 6; ++face) {
      glTexImage2D(static_cast<GLenum>(GL_TEXTURE_CUBE_MAP_POSITIVE_X + face), level, GL_RGBA16F, size, size, 0, GL_RGBA,
                   GL_FLOAT, maps.faces[static_cast<std::size_t>(level)][static_cast<std::size_t>(face)].data());
    }
  glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAX_LEVEL, e.levels - 1);
  for (GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
    glTexParameteri(GL_TEXTURE_CUBE_MAP, wrap, GL_CLAMP_TO_EDGE);
  return e;
}

void destroy(Environment& e) {
  glDeleteTextures(1, &e.cube);
  e.cube = 0;
}

GpuLook upload_look(GLuint vao, const PbrLook& look, std::vector<LodLevel> levels) {
  GpuLook g;
  g.levels = std::move(levels);
  g.materials = look.materials;
  g.any_blend = std::any_of(look.materials.begin(), look.materials.end(),
                            [](const PbrMaterial& m) { return m.alpha_mode == AlphaMode::blend; });
  std::vector<float> interleaved;
  interleaved.reserve(look.uv.size() * 6);
  for (std::size_t i = 0; i < look.uv.size(); ++i) {
    const Eigen::Vector4f c = i < look.colours.size() ? look.colours[i] : Eigen::Vector4f::Ones();
    interleaved.insert(interleaved.end(), {look.uv[i].x(), look.uv[i].y(), c.x(), c.y(), c.z(), c.w()});
  }
  glBindVertexArray(vao);
  glGenBuffers(1, &g.attributes);
  glBindBuffer(GL_ARRAY_BUFFER, g.attributes);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(interleaved.size() * sizeof(float)), interleaved.data(), GL_STATIC_DRAW);
  constexpr GLsizei stride = 6 * sizeof(float);
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, stride, nullptr);
  glEnableVertexAttribArray(3);
  glVertexAttribPointer(3, 4, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(2 * sizeof(float)));
  glBindVertexArray(0);
  for (std::size_t i = 0; i < look.textures.size(); ++i) g.textures.push_back(upload_texture(look.textures[i], texture_format(look, i)));
  return g;
}

void destroy(GpuLook& look) {
  glDeleteBuffers(1, &look.attributes);
  for (GLuint t : look.textures) glDeleteTextures(1, &t);
  look.textures.clear();
}

namespace {

void set_material(GLuint program, const GpuLook& look, const PbrMaterial& m) {
  glUniform4fv(glGetUniformLocation(program, "u_base_colour"), 1, m.base_colour.data());
  glUniform1f(glGetUniformLocation(program, "u_metallic"), m.metallic);
  glUniform1f(glGetUniformLocation(program, "u_roughness"), m.roughness);
  glUniform3fv(glGetUniformLocation(program, "u_emissive"), 1, m.emissive.data());
  glUniform1f(glGetUniformLocation(program, "u_normal_scale"), m.normal_scale);
  glUniform1f(glGetUniformLocation(program, "u_occlusion_strength"), m.occlusion_strength);
  glUniform1i(glGetUniformLocation(program, "u_alpha_mode"), static_cast<GLint>(m.alpha_mode));
  glUniform1f(glGetUniformLocation(program, "u_alpha_cutoff"), m.alpha_cutoff);
  struct Slot { int texture; const char* flag; GLenum unit; };
  for (const Slot& s : {Slot{m.base_colour_texture, "u_has_base", 1}, Slot{m.metallic_roughness_texture, "u_has_mr", 2},
                        Slot{m.normal_texture, "u_has_normal", 3}, Slot{m.occlusion_texture, "u_has_occlusion", 4},
                        Slot{m.emissive_texture, "u_has_emissive", 5}}) {
    const bool has = s.texture >= 0 && static_cast<std::size_t>(s.texture) < look.textures.size();
    glUniform1i(glGetUniformLocation(program, s.flag), has ? 1 : 0);
    if (!has) continue;
    glActiveTexture(GL_TEXTURE0 + s.unit);
    glBindTexture(GL_TEXTURE_2D, look.textures[static_cast<std::size_t>(s.texture)]);
  }
}

void set_lighting(GLuint program, const Lighting& light, const Environment& env) {
  const Vec3 up = light.up_camera.norm() > 0 ? light.up_camera.normalized() : Vec3(0, -1, 0);
  const Vec3 to_light = light.to_light_camera.norm() > 0 ? light.to_light_camera.normalized() : Vec3(0, -1, 0);
  // The environment has +Z up: the rotation that takes the camera's up there.
  const Eigen::Matrix3f world_from_camera =
      Eigen::Quaterniond::FromTwoVectors(up, Vec3::UnitZ()).toRotationMatrix().cast<float>();
  glUniformMatrix3fv(glGetUniformLocation(program, "u_world_from_camera"), 1, GL_FALSE, world_from_camera.data());
  set_vec3(program, "u_to_light", to_light);
  set_vec3(program, "u_light", light.light);
  set_vec3(program, "u_ambient", light.ambient);
  glUniform1f(glGetUniformLocation(program, "u_exposure"), static_cast<float>(light.exposure));
  glUniform3fv(glGetUniformLocation(program, "u_sh"), 9, env.sh[0].data());
  glUniform1f(glGetUniformLocation(program, "u_env_levels"), static_cast<float>(env.levels - 1));
  glActiveTexture(GL_TEXTURE6);
  glBindTexture(GL_TEXTURE_CUBE_MAP, env.cube);
  glUniform1i(glGetUniformLocation(program, "u_env"), 6);
  const char* samplers[] = {"u_base_tex", "u_mr_tex", "u_normal_tex", "u_occlusion_tex", "u_emissive_tex"};
  for (int i = 0; i < 5; ++i) glUniform1i(glGetUniformLocation(program, samplers[i]), i + 1);
}

}  // namespace

const LodLevel* level_for(const GpuMesh& m, double allowed_m) {
  if (!m.look || m.look->levels.empty()) return nullptr;
  return &m.look->levels[choose_lod(m.look->levels, allowed_m)];
}

double pixel_error_m(const Pass& p, const Instance& instance) {
  // The mesh's nearest possible point: its bounding sphere's (a box's corner would be
  // nearer than a round model ever comes, and draw it finer than it needs).
  const GpuMesh& m = p.gl.meshes[instance.mesh];
  const double z = (instance.T_camera_object * m.bounds.center().cast<double>()).z() - m.reach;
  return 0.75 * std::max(z, p.clip.near_m) / p.gl.intrinsics.fx;  // under a pixel: the coarser level looks the same
}

void draw_looks(const Pass& p, GLuint program, bool soft) {
  glUseProgram(program);
  set_matrix(program, "u_projection", p.projection);
  // Made on the first frame that draws a look: a scene of OBJ models never needs it.
  if (p.gl.environment.cube == 0) p.gl.environment = make_environment();
  set_lighting(program, p.frame.lighting, p.gl.environment);
  // Opaque and masked parts first; then the blended ones over them, depth-tested but
  // not writing depth (per part, not sorted: glTF leaves the order to the viewer).
  for (const bool blended : {false, true}) {
    if (blended) {
      glEnable(GL_BLEND);
      glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
      glDepthMask(GL_FALSE);
    }
    for (const Instance& instance : p.virtual_objects) {
      const GpuMesh& m = p.gl.meshes[instance.mesh];
      if (!m.look || (blended && !m.look->any_blend)) continue;
      set_matrix(program, "u_model_view", instance.T_camera_object.matrix());
      glBindVertexArray(m.vao);
      for (const PbrPart& part : level_for(m, pixel_error_m(p, instance))->parts) {
        const PbrMaterial& mat = m.look->materials[static_cast<std::size_t>(part.material)];
        if ((mat.alpha_mode == AlphaMode::blend) != blended) continue;
        set_material(program, *m.look, mat);
        if (mat.double_sided) glDisable(GL_CULL_FACE);
        else glEnable(GL_CULL_FACE);
        glCullFace(GL_BACK);
        glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(part.index_count), GL_UNSIGNED_INT,
                       reinterpret_cast<const void*>(static_cast<std::uintptr_t>(part.first_index) * sizeof(std::uint32_t)));
      }
    }
  }
  glDisable(GL_CULL_FACE);
  glDepthMask(GL_TRUE);
  if (!soft) glDisable(GL_BLEND);
  glActiveTexture(GL_TEXTURE0);
}

}  // namespace arkiosk::render::detail

namespace arkiosk::render {

Lighting room_lighting(const Mat3& R_camera_world) {
  Lighting l;
  l.up_camera = R_camera_world * Vec3::UnitZ();
  l.to_light_camera = R_camera_world * Vec3(-0.25, -0.45, 1.0).normalized();
  return l;
}

}  // namespace arkiosk::render

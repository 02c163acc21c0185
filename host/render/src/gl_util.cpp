#include "gl_util.hpp"

namespace arkiosk::render::detail {

void set_nearest_clamp(GLenum target) {
  glTexParameteri(target, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(target, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexParameteri(target, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(target, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

GLuint make_texture(GLint internal, ImageSize size, GLenum format, GLenum type) {
  GLuint t = 0;
  glGenTextures(1, &t);
  glBindTexture(GL_TEXTURE_2D, t);
  glTexImage2D(GL_TEXTURE_2D, 0, internal, size.width, size.height, 0, format, type, nullptr);
  set_nearest_clamp(GL_TEXTURE_2D);
  return t;
}

void upload(GLuint texture, ImageSize& held, ImageSize size, int row_pixels, GLint internal, GLenum format,
            GLenum type, const void* data) {
  glBindTexture(GL_TEXTURE_2D, texture);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, row_pixels == size.width ? 0 : row_pixels);
  if (held.width != size.width || held.height != size.height) {
    glTexImage2D(GL_TEXTURE_2D, 0, internal, size.width, size.height, 0, format, type, data);
    held = size;
  } else {
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, size.width, size.height, format, type, data);
  }
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
}

void upload_region(GLuint texture, ImageSize& held, ImageSize size, int x0, int y0, int x1, int y1, GLint internal,
                   GLenum format, GLenum type, const void* data) {
  glBindTexture(GL_TEXTURE_2D, texture);
  if (held.width != size.width || held.height != size.height) {
    glTexImage2D(GL_TEXTURE_2D, 0, internal, size.width, size.height, 0, format, type, nullptr);
    held = size;
  }
  if (x1 <= x0 || y1 <= y0) return;
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, size.width);
  glPixelStorei(GL_UNPACK_SKIP_PIXELS, x0);
  glPixelStorei(GL_UNPACK_SKIP_ROWS, y0);
  glTexSubImage2D(GL_TEXTURE_2D, 0, x0, y0, x1 - x0, y1 - y0, format, type, data);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  glPixelStorei(GL_UNPACK_SKIP_PIXELS, 0);
  glPixelStorei(GL_UNPACK_SKIP_ROWS, 0);
}

void set_matrix(GLuint program, const char* name, const Mat4& m) {
  const Eigen::Matrix4f f = m.cast<float>();  // column-major, as GL expects
  glUniformMatrix4fv(glGetUniformLocation(program, name), 1, GL_FALSE, f.data());
}

void set_vec3(GLuint program, const char* name, const Vec3& v) {
  glUniform3f(glGetUniformLocation(program, name), static_cast<float>(v.x()), static_cast<float>(v.y()),
              static_cast<float>(v.z()));
}

}  // namespace arkiosk::render::detail

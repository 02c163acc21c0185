#pragma once
// Small GL helpers the compositor's passes share.
#include <GLES3/gl3.h>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/transform.hpp"

namespace arkiosk::render::detail {

// A nearest-filtered, edge-clamped 2D texture; `internal` storage of `size`, no data.
GLuint make_texture(GLint internal, ImageSize size, GLenum format, GLenum type);
void set_nearest_clamp(GLenum target);

// Uploads rows of `row_pixels` stride into `texture`, (re)allocating it when the size changed.
void upload(GLuint texture, ImageSize& held, ImageSize size, int row_pixels, GLint internal, GLenum format,
            GLenum type, const void* data);

void set_matrix(GLuint program, const char* name, const Mat4& m);
void set_vec3(GLuint program, const char* name, const Vec3& v);

}  // namespace arkiosk::render::detail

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

// Uploads only the texels [x0, x1) x [y0, y1) (rows counted from the data's first row) of
// a tightly packed image into the same place of `texture`, allocating it at full size first
// when the size changed. What lies outside keeps older contents.
void upload_region(GLuint texture, ImageSize& held, ImageSize size, int x0, int y0, int x1, int y1, GLint internal,
                   GLenum format, GLenum type, const void* data);

void set_matrix(GLuint program, const char* name, const Mat4& m);
void set_vec3(GLuint program, const char* name, const Vec3& v);

}  // namespace arkiosk::render::detail

#include "gl_blit.hpp"

#include <GLES3/gl3.h>

#include <cstring>
#include <string>

#include "arkiosk/display/display.hpp"

namespace arkiosk::display::detail {
namespace {

// Puts back what present() touched, whatever path it leaves by.
struct SavedState {
  GLint read = 0, draw = 0;
  GLboolean scissor = GL_FALSE;
  GLboolean mask[4] = {GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE};
  GLfloat clear[4] = {0, 0, 0, 0};
  SavedState() {
    glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read);
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &draw);
    scissor = glIsEnabled(GL_SCISSOR_TEST);
    glGetBooleanv(GL_COLOR_WRITEMASK, mask);
    glGetFloatv(GL_COLOR_CLEAR_VALUE, clear);
  }
  ~SavedState() {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(read));
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(draw));
    if (scissor) glEnable(GL_SCISSOR_TEST);
    glColorMask(mask[0], mask[1], mask[2], mask[3]);
    glClearColor(clear[0], clear[1], clear[2], clear[3]);
  }
};

}  // namespace

Status blit_letterboxed(unsigned src, ImageSize src_size, unsigned dst, ImageSize dst_size) {
  if (src == 0 || !glIsFramebuffer(src)) {
    return fail(Errc::invalid_argument, "present: GL framebuffer " + std::to_string(src) +
                                            " is not a framebuffer object on the current context");
  }
  if (src_size.width <= 0 || src_size.height <= 0) {
    return fail(Errc::invalid_argument, "present: the frame size " + std::to_string(src_size.width) +
                                            "x" + std::to_string(src_size.height) + " is not positive");
  }
  while (glGetError() != GL_NO_ERROR) {
  }  // someone else's error must not be reported as ours
  SavedState saved;
  glBindFramebuffer(GL_READ_FRAMEBUFFER, src);
  if (glCheckFramebufferStatus(GL_READ_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    return fail(Errc::invalid_argument,
                "present: GL framebuffer " + std::to_string(src) + " is not complete");
  }
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, dst);
  glDisable(GL_SCISSOR_TEST);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glClearColor(0, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  const Rect r = fit_rect(src_size, dst_size);
  const int y = dst_size.height - (r.y + r.height);  // GL's rows run bottom-up
  const bool one_to_one = r.width == src_size.width && r.height == src_size.height;
  glBlitFramebuffer(0, 0, src_size.width, src_size.height, r.x, y, r.x + r.width, y + r.height,
                    GL_COLOR_BUFFER_BIT, one_to_one ? GL_NEAREST : GL_LINEAR);
  if (const GLenum e = glGetError(); e != GL_NO_ERROR) {
    return fail(Errc::device, "present: blitting framebuffer " + std::to_string(src) +
                                  " failed with GL error " + std::to_string(e));
  }
  return {};
}

void read_rgba_top_down(unsigned fbo, ImageSize size, std::vector<std::uint8_t>& out) {
  const std::size_t row = static_cast<std::size_t>(size.width) * 4;
  out.resize(row * static_cast<std::size_t>(size.height));
  GLint read = 0;
  glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadPixels(0, 0, size.width, size.height, GL_RGBA, GL_UNSIGNED_BYTE, out.data());
  glBindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(read));
  std::vector<std::uint8_t> tmp(row);
  for (int top = 0, bottom = size.height - 1; top < bottom; ++top, --bottom) {
    std::uint8_t* a = out.data() + row * static_cast<std::size_t>(top);
    std::uint8_t* b = out.data() + row * static_cast<std::size_t>(bottom);
    std::memcpy(tmp.data(), a, row);
    std::memcpy(a, b, row);
    std::memcpy(b, tmp.data(), row);
  }
}

}  // namespace arkiosk::display::detail

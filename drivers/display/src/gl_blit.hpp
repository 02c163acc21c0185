#pragma once
// The GL step all three displays share: the compositor's framebuffer into the output's,
// scaled to fit with black bars (glBlitFramebuffer, so no shader and no texture copy).
#include <cstdint>
#include <vector>

#include "arkiosk/core/camera.hpp"
#include "arkiosk/core/error.hpp"

namespace arkiosk::display::detail {

// Colour attachment 0 of `src` (an FBO, src_size) into `dst` (0: the surface's back
// buffer), letterboxed. Restores the bindings, scissor, colour mask and clear colour.
Status blit_letterboxed(unsigned src, ImageSize src_size, unsigned dst, ImageSize dst_size);

// The RGBA pixels of framebuffer `fbo` (0: the back buffer), row 0 at the top.
void read_rgba_top_down(unsigned fbo, ImageSize size, std::vector<std::uint8_t>& out);

}  // namespace arkiosk::display::detail

#version 300 es
// The 2-D overlay (text_overlay.hpp): positions in pixels of the target, row 0 at the
// top, as the image frame has them; colours premultiplied.
uniform vec2 u_target;  // the framebuffer's width and height in pixels
layout(location = 0) in vec2 a_pixel;
layout(location = 1) in vec2 a_uv;
layout(location = 2) in vec4 a_colour;
out vec2 v_uv;
out vec4 v_colour;
void main() {
  v_uv = a_uv;
  v_colour = a_colour;
  vec2 ndc = a_pixel / u_target * 2.0 - 1.0;
  gl_Position = vec4(ndc.x, -ndc.y, 0.0, 1.0);
}

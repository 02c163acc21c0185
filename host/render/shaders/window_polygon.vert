#version 300 es
// A polygon given in window coordinates (pixels, GL's origin at the bottom left): the
// outline a full-screen pass is limited to. v_window: the window coordinates, for a pass
// that reads a texture laid out as the window.
uniform vec2 u_viewport;
layout(location = 0) in vec2 a_window;
out vec2 v_window;
void main() {
  v_window = a_window;
  gl_Position = vec4(a_window / u_viewport * 2.0 - 1.0, 0.0, 1.0);
}

#version 300 es
// The depth-view debug output: the frame's depth buffer as grey, near bright, black where
// nothing was drawn. Window depth back to camera Z as core/depth.hpp does it.
precision highp float;
uniform highp sampler2D u_depth_buffer;
uniform vec2 u_clip;       // near, far (metres)
uniform float u_far_view;  // Z that maps to black
out vec4 o_colour;
void main() {
  float d = texelFetch(u_depth_buffer, ivec2(gl_FragCoord.xy), 0).r;
  if (d >= 1.0) {
    o_colour = vec4(0.0, 0.0, 0.0, 1.0);
    return;
  }
  float n = u_clip.x;
  float f = u_clip.y;
  float z = n * f / (f - d * (f - n));
  o_colour = vec4(vec3(clamp(1.0 - z / u_far_view, 0.0, 1.0)), 1.0);
}
